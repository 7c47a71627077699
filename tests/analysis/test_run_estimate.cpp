#define BOOST_TEST_MODULE analysis.run_estimate
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;

namespace {
/// Columns of the header and number of grid lines of a written trajectory.csv.
std::pair<int, int> columnsAndGridLines(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  const int columns = 1 + static_cast<int>(std::count(line.begin(), line.end(), ','));
  int grid = 0;
  while (std::getline(in, line)) {
    if (line.find(",grid,") != std::string::npos) ++grid;
  }
  return {columns, grid};
}
}  // namespace

BOOST_AUTO_TEST_CASE(estimate_matches_a_written_trajectory) {
  const core::LinearLagrangianSystem system(core::doubleMassExample());
  const auto dir = std::filesystem::temp_directory_path() / "impactkit_test_run_estimate";
  std::filesystem::remove_all(dir);
  for (const auto mode : {analysis::RunMode::Simulate, analysis::RunMode::Observe}) {
    analysis::RunRequest rq;
    rq.mode = mode;
    rq.master = system.description().master;
    rq.slave = system.description().slave;
    rq.t_end = 2.0;
    rq.options.dt_output = 0.01;
    rq.out_dir = dir;
    rq.figure = false;
    (void)analysis::runToDirectory(system, rq);
    const bool observe = mode == analysis::RunMode::Observe;
    const auto e = analysis::estimateRun(system, rq.t_end, rq.options, true, observe);
    const auto [columns, grid] = columnsAndGridLines(dir / "trajectory.csv");
    BOOST_TEST(e.columns == columns);
    BOOST_TEST(std::abs(e.grid_samples - grid) <= 1.0, e.grid_samples << " vs " << grid);
    BOOST_TEST(e.output_bytes == e.grid_samples * e.columns * analysis::kBytesPerCsvValue);
  }
  std::filesystem::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(steps_and_limits) {
  const core::LinearLagrangianSystem system(core::doubleMassExample());
  core::SimulationOptions o;
  // Automatic max_step: 1/8 of the shortest period; for the double mass that is the forcing's
  // (omega = 3 > the natural frequencies sqrt(eig(K, M)) = 0.437, 1.144).
  const double h = 2.0 * std::numbers::pi / 3.0 / 8.0;
  auto e = analysis::estimateRun(system, 1000.0, o, true, false);
  BOOST_TEST(std::abs(e.step - h) <= 1e-12 * h);
  BOOST_TEST(std::abs(e.steps - 1000.0 / h) <= 1e-9 * e.steps);
  o.integrator.kind = core::IntegratorKind::TimeStep;
  o.integrator.time_stepping.step = 1e-4;
  o.dt_output = 100.0;  // a small grid: only the steps exceed their limit
  e = analysis::estimateRun(system, 1e5, o, true, false);
  BOOST_TEST(std::abs(e.steps - 1e9) <= 1.0);
  try {
    analysis::checkRunLimits(e, o);
    BOOST_ERROR("expected RunTooLarge");
  } catch (const analysis::RunTooLarge& x) {
    const std::string what = x.what();
    BOOST_TEST(
        what.rfind("t_end, integrator.time_stepping.step: the run needs at least 1e+09", 0) == 0,
        what);
  }
  // The limits are inclusive and checked against the estimate.
  o = core::SimulationOptions{};
  e = analysis::estimateRun(system, 100.0, o, true, true);
  analysis::RunLimits limits;
  limits.max_output_bytes = e.output_bytes;
  BOOST_CHECK_NO_THROW(analysis::checkRunLimits(e, o, limits));
  limits.max_output_bytes = 0.99 * e.output_bytes;
  BOOST_CHECK_THROW(analysis::checkRunLimits(e, o, limits), analysis::RunTooLarge);
  // --t-end 1e300 is refused, not run until killed.
  BOOST_CHECK_THROW(
      analysis::checkRunLimits(analysis::estimateRun(system, 1e300, o, true, true), o),
      analysis::RunTooLarge);
}
