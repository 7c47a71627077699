// runToDirectory against the in-memory run it wraps (a second path to the same numbers): the
// files it writes hold the engine's samples, events and V (eq. 47) unchanged; a stopped run
// leaves whole lines and a summary that says so; a run removes what an earlier one left.
#define BOOST_TEST_MODULE analysis.run_directory
#include <boost/test/unit_test.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using namespace impactkit;
namespace fs = std::filesystem;

namespace {

// Samples are printed with 17 significant digits, so t and the states read back exactly; V is
// recomputed here from (e, v) by the same formula in another order of operations: a few ulps.
constexpr double kVRelative = 1e-14;

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    BOOST_FAIL("no column " + name);
    return -1;
  }
};

Table readCsv(const fs::path& path) {
  std::ifstream in(path);
  Table t;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (first) {
      t.header = cells;
      first = false;
    } else {
      t.rows.push_back(cells);
    }
  }
  return t;
}

analysis::RunRequest observeRequest(const core::LinearLagrangianSystem& system, const fs::path& dir,
                                    double t_end) {
  analysis::RunRequest rq;
  rq.mode = analysis::RunMode::Observe;
  rq.master = system.description().master;
  rq.slave = system.description().slave;
  rq.t_end = t_end;
  rq.out_dir = dir;
  rq.system_label = "double-mass";
  rq.figure = false;
  return rq;
}

}  // namespace

BOOST_AUTO_TEST_CASE(files_hold_the_runs_samples_events_and_V) {
  const core::LinearLagrangianSystem system(core::doubleMassExample());
  const fs::path dir = test::scratchPath("analysis_run_directory", "observe");
  const double t_end = 20.0;  // past the first impacts of both contacts
  const auto outcome = analysis::runToDirectory(system, observeRequest(system, dir, t_end));

  // The same observer in memory, with the engine's own samples.
  std::vector<core::Sample> samples;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) { samples.push_back(s); };
  const auto direct = core::simulateObserver(system, *system.description().master,
                                             *system.description().slave, t_end, {}, {}, hooks);

  const Table traj = readCsv(dir / "trajectory.csv");
  BOOST_TEST_REQUIRE(traj.rows.size() == samples.size());
  const int t_col = traj.column("t"), q_col = traj.column("q_m1"), qs_col = traj.column("q_s2");
  const int V_col = traj.column("V");
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    BOOST_TEST(std::stod(traj.rows[k][static_cast<std::size_t>(t_col)]) == s.t);
    BOOST_TEST(std::stod(traj.rows[k][static_cast<std::size_t>(q_col)]) == s.q_m(0));
    BOOST_TEST(std::stod(traj.rows[k][static_cast<std::size_t>(qs_col)]) == s.q_s(1));
    const double V = system.incrementalEnergy(s.e, s.v);
    BOOST_TEST(std::abs(std::stod(traj.rows[k][static_cast<std::size_t>(V_col)]) - V) <=
               kVRelative * V);
  }

  const Table events = readCsv(dir / "events.csv");
  BOOST_TEST_REQUIRE(events.rows.size() == direct.log.events().size());
  BOOST_TEST(events.rows.size() == outcome.result.log.events().size());
  const int et = events.column("t");
  for (std::size_t k = 0; k < events.rows.size(); ++k)
    BOOST_TEST(std::stod(events.rows[k][static_cast<std::size_t>(et)]) == direct.log.events()[k].t);

  std::ifstream in(dir / "summary.json");
  const auto summary = nlohmann::json::parse(in);
  BOOST_TEST(summary.at("status").get<std::string>() == "complete");
  BOOST_TEST(summary.at("t_end").get<double>() == t_end);
  BOOST_TEST(summary.at("events").get<std::size_t>() == direct.log.events().size());
  const auto& last = samples.back();
  const double V_end = system.incrementalEnergy(last.e, last.v);
  BOOST_TEST(std::abs(summary.at("V_end").get<double>() - V_end) <= kVRelative * V_end);
  BOOST_TEST(!fs::exists(dir / "figure.png"));
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(a_stopped_run_leaves_whole_lines_and_says_so) {
  const core::LinearLagrangianSystem system(core::doubleMassExample());
  const fs::path dir = test::scratchPath("analysis_run_directory", "stopped");
  fs::create_directories(dir);
  test::writeText(dir / "events.csv", "stale\n");  // of an earlier run: must not survive
  std::atomic<bool> stop{false};
  auto rq = observeRequest(system, dir, 50.0);
  rq.stop = &stop;
  int seen = 0;
  rq.progress = [&](double t, double) {
    if (t > 5.0 && ++seen == 1) stop = true;
  };
  double t_reached = -1;
  try {
    (void)analysis::runToDirectory(system, rq);
    BOOST_FAIL("the run was not stopped");
  } catch (const analysis::RunInterrupted& e) {
    t_reached = e.tReached();
  }
  BOOST_TEST(t_reached > 5.0);
  BOOST_TEST(t_reached < 50.0);
  const std::string text = test::readText(dir / "trajectory.csv");
  BOOST_TEST_REQUIRE(!text.empty());
  BOOST_TEST(text.back() == '\n');  // whole lines only
  const Table traj = readCsv(dir / "trajectory.csv");
  BOOST_TEST(std::stod(traj.rows.back()[0]) == t_reached);
  std::ifstream in(dir / "summary.json");
  const auto summary = nlohmann::json::parse(in);
  // events.csv: this run's events up to the stop, streamed in whole lines, nothing stale.
  const Table events = readCsv(dir / "events.csv");
  BOOST_TEST(events.rows.size() == summary.at("events_streamed").get<std::size_t>());
  BOOST_TEST(!events.rows.empty());  // the double mass has impacted before t = 5
  for (const auto& row : events.rows) BOOST_TEST(std::stod(row[0]) <= t_reached);
  BOOST_TEST(summary.at("status").get<std::string>() == "interrupted");
  BOOST_TEST(summary.at("t_reached").get<double>() == t_reached);
  fs::remove_all(dir);
}

// A run without a directory (the Python module's out=None) touches no file and returns the same
// numbers: its table is trajectory.csv's rows as doubles, its summary.json text the file's but
// for the wall clock, its log events.csv's.
BOOST_AUTO_TEST_CASE(a_run_in_memory_returns_what_the_directory_holds) {
  const core::LinearLagrangianSystem system(core::doubleMassExample());
  const fs::path dir = test::scratchPath("analysis_run_directory", "in_memory");
  const double t_end = 10.0;
  const auto on_disk = analysis::runToDirectory(system, observeRequest(system, dir, t_end));
  analysis::RunTable table;
  auto rq = observeRequest(system, fs::path(), t_end);
  rq.table = &table;
  const auto in_memory = analysis::runToDirectory(system, rq);

  const Table traj = readCsv(dir / "trajectory.csv");
  BOOST_TEST(table.columns == traj.header);
  BOOST_TEST_REQUIRE(table.rows() == traj.rows.size());
  const std::size_t n = table.columns.size();
  for (std::size_t k = 0; k < table.rows(); ++k) {
    const std::string kind = traj.rows[k][1];
    BOOST_TEST(table.values[k * n + 1] == (kind == "grid" ? 0.0 : kind == "pre" ? 1.0 : 2.0));
    for (std::size_t j = 0; j < n; ++j) {
      if (j == 1) continue;
      BOOST_TEST(table.values[k * n + j] == std::stod(traj.rows[k][j]), k << ", " << j);
    }
  }
  auto file = nlohmann::json::parse(test::readText(dir / "summary.json"));
  auto memory = nlohmann::json::parse(in_memory.summary_json);
  BOOST_TEST(nlohmann::json::parse(on_disk.summary_json) == file);
  for (auto* j : {&file, &memory}) {
    j->erase("wall_time_s");
    j->erase("simulated_seconds_per_wall_second");
  }
  BOOST_TEST(memory == file);
  BOOST_TEST(in_memory.result.log.toCsv() == test::readText(dir / "events.csv"));
}
