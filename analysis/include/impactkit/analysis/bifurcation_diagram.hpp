#pragma once
/// \file
/// \brief The brute-force bifurcation diagram (`impactkit bifurcation`, issue 19): a parameter
/// p (analysis/system_parameter.hpp) swept over N values p_j = p0 + j (p1 - p0) / (N - 1); at
/// each value the master runs `transient_periods` forcing periods from the state the previous
/// value ended in (a chain), then `sample_periods` more, and the section points of those are
/// recorded: the stroboscopic samples x(k T) (poincare_map.hpp) or the impact points of one
/// contact (impact_map.hpp). docs/periodic.md, "The bifurcation diagram".
///
/// Chains: each direction (up = p0 to p1, down = p1 to p0) is split into `blocks` contiguous
/// blocks of the index range, and each block of each direction is one chain starting from the
/// system's master initial state. The chains are independent: threads run whole chains
/// (at most directions x blocks at a time), so the results do not depend on the thread count
/// (they do depend on `blocks`, which is part of the study). Every finished value is written at
/// once: its section points to samples.csv, then one line to values.jsonl with the state the
/// chain continues from (round-trip precision); `resume` continues each chain from its last
/// finished value and gives the same files as an uninterrupted run. At the end both files are
/// rewritten in canonical order (direction, index, sample): identical bytes for any thread
/// count and after any interruption.

#include <Eigen/Core>
#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "impactkit/analysis/system_parameter.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/model/system_description.hpp"

namespace impactkit::analysis {

class StudyDistributor;  // study_runner.hpp

enum class SectionKind { Stroboscopic, Impact };

/// The section the diagram samples: "strobe" (t = 0 mod T) or "impact[i]" (the impacts of
/// contact i; "impact" is contact 0).
struct SectionChoice {
  SectionKind kind = SectionKind::Stroboscopic;
  int contact = 0;
  [[nodiscard]] std::string name() const;
};
/// Parses "strobe" | "impact" | "impact[i]"; throws laws::InputError at `field` otherwise.
[[nodiscard]] SectionChoice parseSection(const std::string& text,
                                         const std::string& field = "bifurcation.section");

/// A coordinate of a section point: "q<i>" / "u<i>" (0-based), "phase" (t mod T) and, on an
/// impact section, "gamma" (the impact velocity gamma_i^-).
struct SectionCoordinate {
  enum Kind { Q, U, Phase, Gamma } kind = Q;
  int index = 0;
  [[nodiscard]] std::string name() const;
};
/// Parses a coordinate for a system of `dofs` degrees of freedom on `section`; throws
/// laws::InputError at `field` for an unknown name, an index >= dofs, or gamma on the strobe.
[[nodiscard]] SectionCoordinate parseSectionCoordinate(const std::string& text, int dofs,
                                                       const SectionChoice& section,
                                                       const std::string& field);

/// One recorded section point.
struct SectionSample {
  double t = 0.0;            ///< in the run of its value (from t = 0 at the value's start)
  double phase = 0.0;        ///< t mod T (0 on the stroboscopic section)
  Eigen::VectorXd x;         ///< (q, u) (before the jump on the impact section)
  double gamma_minus = 0.0;  ///< the impact velocity (impact section only)
  [[nodiscard]] double coordinate(const SectionCoordinate& c, int dofs) const;
};

/// The section points of a run of `periods` forcing periods from x0 (t = 0) whose instants lie
/// after `skip_periods` periods, and the state at the end (t = periods T). `stop` is polled at
/// every sample (a run stops with RunInterrupted-like analysis::SweepInterrupted). The master
/// runs with `simulation` (dt_output is replaced: T on the strobe, the horizon otherwise).
struct SectionRun {
  std::vector<SectionSample> samples;
  Eigen::VectorXd x_end;
  long events = 0;
};
[[nodiscard]] SectionRun runSection(const core::LinearLagrangianSystem& system,
                                    const Eigen::VectorXd& x0, int skip_periods, int periods,
                                    const SectionChoice& section,
                                    const core::SimulationOptions& simulation,
                                    double frequency_tolerance = 1e-9,
                                    const std::atomic<bool>* stop = nullptr);

/// Thrown by runSection when `stop` was set (the CLI's interrupt).
class SweepInterrupted : public laws::NumericalError {
 public:
  using laws::NumericalError::NumericalError;
};

/// The default relative tolerance under which two section points of one value count as the
/// same (values.jsonl's `distinct`: the period of a settled orbit).
inline constexpr double kDistinctTolerance = 1e-6;

struct BifurcationOptions {
  std::string parameter;  ///< a SystemParameter name ("omega", "gap[0]", ...)
  double from = 0.0, to = 0.0;
  int values = 0;  ///< N >= 1
  int transient_periods = 100;
  int sample_periods = 50;
  SectionChoice section;
  bool up = true, down = false;
  int blocks = 1;   ///< per direction, 1..values
  int threads = 0;  ///< 0: one per hardware thread; else 1..maxMonteCarloThreads()
  /// The master runs (the exact integrator by default: no output grid, one set of mode flows
  /// per value).
  core::SimulationOptions simulation = [] {
    core::SimulationOptions o;
    o.integrator.kind = core::IntegratorKind::Exact;
    return o;
  }();
  double frequency_tolerance = 1e-9;
  /// Two section points of a value with |x_a - x_b|_inf <= distinct_tolerance max(1, |x_a|_inf)
  /// (and, on the impact section, phases within distinct_tolerance T) are one.
  double distinct_tolerance = kDistinctTolerance;
  /// The figure's vertical axis ("" = q0 on the strobe, gamma on an impact section).
  std::string coordinate;
  /// A continuation's branches.csv to overlay (empty: none).
  std::filesystem::path overlay;
  std::filesystem::path out;
  bool resume = false;
  bool figure = true;
  std::string command_line;
  std::function<void(std::size_t done, std::size_t total)> on_progress;
  const std::atomic<bool>* stop = nullptr;
  /// Several processes share the study (study_runner.hpp; the CLI's MPI ranks), each calling
  /// with the same arguments; the root alone writes. nullptr: this process alone.
  StudyDistributor* distributor = nullptr;
};

struct BifurcationOutcome {
  int values_done = 0;  ///< (direction, value) pairs in values.jsonl
  int values_failed = 0;
  int values_total = 0;
  bool complete = false;
  bool interrupted = false;
};

/// Every file the diagram may write in its directory.
[[nodiscard]] std::vector<std::string> bifurcationFiles();

/// Runs (or, with `resume`, continues) the sweep into options.out: study.json (the
/// fingerprint), samples.csv and values.jsonl (as it goes), summary.json, diagram.png/svg (and
/// overlay.csv with `overlay`). Throws laws::InputError (field "bifurcation.<member>",
/// "continuation.parameter" for the parameter, "monte_carlo.resume" for another study's
/// directory), core::IoError on I/O failures. A value whose run fails is recorded (status
/// "failed", its message) and its chain continues from the state it started from.
[[nodiscard]] BifurcationOutcome runBifurcationDiagram(const core::SystemDescription& system,
                                                       const BifurcationOptions& options);

/// One point of a continuation branch (h23's branches.csv) and its section points at its
/// parameter value (k strobe points x, P(x), ..., P^{k-1}(x), or the impacts over k T).
struct OverlayPoint {
  int branch = 0, point = 0, period_multiple = 1;
  double parameter = 0.0;
  bool stable = false;
  std::vector<SectionSample> section;
};
/// Reads branches.csv (columns branch, point, parameter, period_multiple, stable, x_0..) and
/// computes each point's section points on `system` with `parameter` set. Throws
/// laws::InputError at "bifurcation.overlay" for a file that is not such a table.
[[nodiscard]] std::vector<OverlayPoint> overlayBranches(const std::filesystem::path& branches_csv,
                                                        const core::SystemDescription& system,
                                                        const SystemParameter& parameter,
                                                        const SectionChoice& section,
                                                        const core::SimulationOptions& simulation,
                                                        double frequency_tolerance = 1e-9);

}  // namespace impactkit::analysis
