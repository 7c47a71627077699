#pragma once
/// \file
/// \brief Basins of attraction (`impactkit basins`, issue 19): a grid of NX x NY initial states
/// at t = 0 (the system's master initial state with two chosen coordinates set to the grid's
/// values), each run `transient_periods` forcing periods and then classified by the periodic
/// attractor its stroboscopic samples x_n = x(n T) reach. docs/periodic.md, "Basins".
///
/// The classification of one cell: after the transient, 2K stroboscopic samples (K =
/// max_period); the cell's period is the smallest k <= K with |x_{n+k} - x_n|_inf <= tolerance
/// max(1, |x_n|_inf) for every n < 2K - k. A cell without such k is "other" (chaotic,
/// quasi-periodic, not yet settled, or of a longer period). A cell with a period is compared
/// with the attractors:
///  - given orbits (`orbits`: periodic orbits x0 of period k, e.g. from `impactkit periodic`'s
///    summary.json): the orbit whose k section points x0, P(x0), ..., P^{k-1}(x0) and the cell's
///    cycle match point for point within `tolerance` (each point of either within tolerance of
///    one of the other); none: "other";
///  - no orbits: the cells are clustered after the run, in cell order (row-major, so independent
///    of the thread count): a cell joins the first attractor of the same period whose
///    representative point (the cycle's point with the smallest first coordinate, ties by the
///    next) is within `tolerance` of its own, or founds a new one.
/// cells.csv is written as cells finish (one whole line each, flushed); `resume` runs only the
/// missing cells; at the end cells.csv is rewritten in row-major order with the attractor ids,
/// and the map is drawn (basins.png / svg).

#include <Eigen/Core>
#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/system_description.hpp"

namespace impactkit::analysis {

class StudyDistributor;  // study_runner.hpp

/// A periodic orbit to classify by: its state at t = 0 mod T and its period multiple k.
struct KnownOrbit {
  std::string name;  ///< a label (the file it came from)
  Eigen::VectorXd x0;
  int period_multiple = 1;
};

/// Reads a summary.json of `impactkit periodic` (orbit.x0, orbit.period_multiple). Throws
/// laws::InputError at "basins.orbits" for a file that is not one.
[[nodiscard]] KnownOrbit readKnownOrbit(const std::filesystem::path& summary_json);

/// The orbits to classify by from a summary.json: of `impactkit periodic`, its orbit
/// (readKnownOrbit); of `impactkit continue` (with its branches.csv beside it), the stable
/// periodic orbits at the system's value of the continued parameter: each segment of a branch
/// that crosses the value (or a point at it) gives a guess, the linear interpolation of its
/// ends, refined by Newton shooting on `system` (findPeriodicOrbit, default options); the stable
/// ones are kept, each cycle once, named "branch B (period k)". Throws laws::InputError at
/// "basins.orbits" for another file, or when no stable orbit is there (the message says what
/// each branch has at the value: its range, unstable, or a failed shooting).
[[nodiscard]] std::vector<KnownOrbit> readKnownOrbits(const std::filesystem::path& summary_json,
                                                      const core::SystemDescription& system);

/// The default classification tolerance (relative, in the state).
inline constexpr double kBasinTolerance = 1e-5;

struct BasinOptions {
  std::string x_coordinate = "q0", y_coordinate = "u0";  ///< q<i> or u<i>, 0-based
  double x_lo = -1.0, x_hi = 1.0, y_lo = -1.0, y_hi = 1.0;
  int nx = 20, ny = 20;
  int transient_periods = 200;
  int max_period = 8;
  double tolerance = kBasinTolerance;
  std::vector<KnownOrbit> orbits;
  int threads = 0;  ///< 0: one per hardware thread; else 1..maxMonteCarloThreads()
  core::SimulationOptions simulation = [] {
    core::SimulationOptions o;
    o.integrator.kind = core::IntegratorKind::Exact;
    return o;
  }();
  double frequency_tolerance = 1e-9;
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

/// One classified cell.
struct BasinCell {
  int ix = 0, iy = 0;
  double x = 0.0, y = 0.0;
  bool ok = false;
  bool infeasible = false;  ///< the initial state penetrates a contact: not run ("other")
  std::string message;      ///< a failed run's
  int period = 0;           ///< 0: none found
  int attractor = -1;       ///< -1: other (or failed)
  Eigen::VectorXd representative;
};

struct BasinOutcome {
  int cells_done = 0, cells_total = 0, cells_failed = 0, cells_infeasible = 0;
  bool complete = false, interrupted = false;
  int attractors = 0;
  std::vector<int> cells_per_attractor;  ///< by attractor id, then "other" last
  std::vector<BasinCell> cells;          ///< row-major (complete runs)
};

[[nodiscard]] std::vector<std::string> basinFiles();

/// Runs (or continues) the grid into options.out: study.json, cells.csv, summary.json,
/// basins.png/svg. Throws laws::InputError ("basins.<member>", "monte_carlo.resume"),
/// core::IoError. A cell whose run fails is recorded (status failed), not thrown.
[[nodiscard]] BasinOutcome runBasins(const core::SystemDescription& system,
                                     const BasinOptions& options);

}  // namespace impactkit::analysis
