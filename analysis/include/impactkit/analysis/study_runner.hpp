#pragma once
/// \file
/// \brief The one runner of the ensemble studies (montecarlo, robustness, bifurcation, basins):
/// units of work identified by an index, run by a pool of worker threads, possibly spread over
/// several processes (ranks) by a StudyDistributor; every finished record appended to the
/// study's results file as one whole, flushed line as it arrives; the study's fingerprint
/// (study.json) that `resume` checks; resume from a partial results file (a line cut mid-write is
/// dropped and its unit run again); the ordered rewrite at the end. The studies keep what is
/// theirs: what a unit computes, what a line holds, the aggregate and the report.
///
/// Results never depend on the number of threads or ranks: a unit depends only on its index
/// (and the study's options), and each study computes its results from its records sorted by
/// their key, never from their order of arrival.

#include <any>
#include <atomic>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace impactkit::analysis {

/// Spreads one study over several processes (ranks), e.g. MPI ranks: the CLI implements it with
/// MPI (cli/mpi_plugin, opened by cli/study_mpi.cpp), so the library itself knows nothing of
/// MPI. The units still to do are listed identically on every rank; rank r runs those at
/// positions r, r + R, r + 2R, ..., each with its own worker threads; the root (rank 0) alone
/// reads and writes the study's files (for resume it broadcasts what is done), appends every
/// finished record as it arrives and writes the summary, report and figures. Every method is
/// called from the thread that called the study, never from a worker thread (so an MPI library
/// initialised with MPI_THREAD_FUNNELED suffices).
class StudyDistributor {
 public:
  virtual ~StudyDistributor() = default;
  [[nodiscard]] virtual int rank() const = 0;
  [[nodiscard]] virtual int ranks() const = 0;
  /// Collective (every rank calls it): returns the root's `text` on every rank.
  [[nodiscard]] virtual std::string broadcast(const std::string& text) = 0;
  /// Not the root: hands one message (a finished record) to the root.
  virtual void send(const std::string& line) = 0;
  /// Not the root: this rank has sent its last message.
  virtual void finish() = 0;
  /// The root: a message another rank has sent, if one has arrived; never blocks.
  [[nodiscard]] virtual std::optional<std::string> receive() = 0;
  /// The root: every other rank has called finish() and each of their messages was received.
  [[nodiscard]] virtual bool othersFinished() const = 0;
};

/// One finished piece of a unit's work: `line` is appended to the results file (one line,
/// without its newline); `side`, whole lines each ending in a newline, to the side file before
/// it (bifurcation's samples.csv). `payload` is the study's own parsed form of the record, set
/// by the unit that made it and empty for a record that came from another rank.
struct StudyRecord {
  std::string line;
  std::string side;
  std::any payload;
};

/// What a study gives the runner. Called on every rank unless marked "root".
class StudyUnits {
 public:
  virtual ~StudyUnits() = default;
  /// Root, resume: one line of the results file (without its newline; the header, if any, is
  /// not passed). `where` is "path:number" for messages. true: finished work, kept; false: not a
  /// line of this study, dropped. A throw (laws::InputError) on the last line drops it as one cut
  /// mid-write (its unit runs again); on any other line it stands.
  virtual bool resumeLine(const std::string& line, const std::string& where) = 0;
  /// Root, resume: one row of the side file after its header; false drops it.
  virtual bool keepSideRow(const std::string& /*row*/) { return true; }
  /// Root, after resume: what the other ranks need of the finished work (default: nothing).
  [[nodiscard]] virtual std::string resumeState() const { return {}; }
  /// Not the root: the root's resumeState().
  virtual void adoptResumeState(const std::string& /*state*/) {}
  /// The units still to do, in a list that is the same on every rank, for `workers` threads
  /// over every rank; pendingRecords() is then the number of records they will make.
  [[nodiscard]] virtual std::size_t plan(int workers) = 0;
  [[nodiscard]] virtual std::size_t pendingRecords() const = 0;
  /// The units (positions in the plan) that this rank runs, before its workers start.
  virtual void assign(const std::vector<std::size_t>& /*mine*/) {}
  /// A worker thread: runs unit `unit` (a position in the plan), handing each finished record
  /// to `emit` as it finishes (emit returns false once the run is failing: the unit may return
  /// at once). false: it stopped (the stop flag) before its end.
  virtual bool run(std::size_t unit, const std::function<bool(StudyRecord)>& emit) = 0;
  /// Root, serialised with every other call of it: one finished record, from this rank (with its
  /// payload, which the study may move from) or another. false: already there (not written
  /// again).
  virtual bool accept(StudyRecord& record) = 0;
};

/// The largest worker thread count of a study: 4 x the hardware threads (at least 4).
[[nodiscard]] int maxStudyThreads();

struct StudyRunnerOptions {
  std::filesystem::path out;
  std::string results;      ///< file name in `out` of the results, one line per record
  std::string header;       ///< its first line (with newline); empty: none
  std::string side;         ///< optional second append-only file (empty: none)
  std::string side_header;  ///< its first line (with newline)
  std::string fingerprint_file = "study.json";
  nlohmann::ordered_json fingerprint;  ///< what resume compares (the study's options)
  std::vector<std::string> files;      ///< every file the study may write (cleared on start)
  bool resume = false;
  std::string out_field;  ///< e.g. "monte_carlo.out": the field of "results exists"
  std::string exists_hint =
      " exists (use --resume to continue it, or another directory)";  ///< after the path
  int threads = 0;                                                    ///< 0: maxStudyThreads() / 4
  const std::atomic<bool>* stop = nullptr;
  std::function<void(std::size_t done, std::size_t total)> on_progress;
  StudyDistributor* distributor = nullptr;
};

/// The runner's options that every study's options hold under the same names (out, resume,
/// threads, stop, on_progress, distributor); the study adds its files and fingerprint.
template <class StudyOptions>
[[nodiscard]] StudyRunnerOptions studyRunnerOptions(const StudyOptions& o) {
  StudyRunnerOptions r;
  r.out = o.out;
  r.resume = o.resume;
  r.threads = o.threads;
  r.stop = o.stop;
  r.on_progress = o.on_progress;
  r.distributor = o.distributor;
  return r;
}

/// What a run of the runner did (on every rank; `written` counts the root's appended records).
struct StudyRunStats {
  std::size_t written = 0;
  bool interrupted = false;  ///< the stop flag ended it with units left
  int threads = 1;           ///< worker threads per rank (the resolved option)
  int ranks = 1;
  bool root = true;
  double wall_time_s = 0.0;
};

/// The runner of one study. Construct, call run(units) once, then finish().
class StudyRunner {
 public:
  explicit StudyRunner(StudyRunnerOptions options);
  ~StudyRunner();
  StudyRunner(const StudyRunner&) = delete;
  StudyRunner& operator=(const StudyRunner&) = delete;

  /// Starts (root: refuses an existing results file without resume, checks the fingerprint,
  /// clears the directory, writes study.json, reads what is done; a failure there is thrown on
  /// every rank), runs the units still to do and appends their records. A unit's exception or an
  /// I/O failure stops the workers; without a distributor it is thrown here, with one it is
  /// thrown by finish() on every rank.
  StudyRunStats run(StudyUnits& units);

  /// The end, collective: the root runs `root_work` (the aggregate, summary, figures; its return
  /// value reaches every rank) unless the run failed; a failure of either is thrown on every rank
  /// (laws::InputError, core::IoError or std::runtime_error, with the root's message).
  nlohmann::json finish(const std::function<nlohmann::json()>& root_work);

  /// Root: rewrites the results file as header + `lines` (each given without newline), atomically.
  void rewriteResults(const std::vector<std::string>& lines) const;
  /// Root: rewrites the side file as its header + `text`, atomically.
  void rewriteSide(const std::string& text) const;
  [[nodiscard]] std::filesystem::path resultsPath() const;
  [[nodiscard]] std::filesystem::path sidePath() const;

 private:
  void resumeResults(StudyUnits& units) const;
  struct State;
  StudyRunnerOptions o_;
  std::unique_ptr<State> state_;
};

}  // namespace impactkit::analysis
