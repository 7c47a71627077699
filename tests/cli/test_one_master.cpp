// One master, whatever runs beside it (issue 14): `observe` integrates the same master as
// `simulate` for the same system, integrator and tolerances. events.csv is byte-identical, and
// every row of simulate's trajectory.csv is a row of observe's with the same master columns
// (t, kind, q_m*, u_m*, g_m*), for the three integrators.

#define BOOST_TEST_MODULE cli.one_master
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"
#include "cli/output_checks.hpp"

namespace fs = std::filesystem;
using namespace impactkit::test;

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string f;
  while (std::getline(in, f, ',')) fields.push_back(f);
  return fields;
}

/// trajectory.csv as its header and rows (fields as written: compared as text, byte for byte).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

Table readTable(const fs::path& path) {
  Table t;
  std::stringstream in(readText(path));
  std::string line;
  if (std::getline(in, line)) t.header = split(line);
  while (std::getline(in, line)) t.rows.push_back(split(line));
  return t;
}

/// Runs simulate and observe with the same arguments (both must end with `exit_code`) and
/// compares the master's outputs.
void sameMaster(const std::string& args, const std::string& name, int exit_code = 0) {
  const auto dir = scratchDirectory("one_master_" + name);
  for (const char* command : {"simulate", "observe"}) {
    const auto r = runCli(std::string(command) + " " + args + " --no-figure --quiet --out '" +
                          (dir / command).string() + "'");
    BOOST_TEST_REQUIRE(r.exit_code == exit_code,
                       command << " " << args << ": exit " << r.exit_code << ": " << r.err);
  }
  const std::string events_simulate = readText(dir / "simulate" / "events.csv");
  const std::string events_observe = readText(dir / "observe" / "events.csv");
  BOOST_TEST_REQUIRE(lineCount(events_simulate) > 2, name << ": the master has events");
  BOOST_TEST((events_simulate == events_observe), name << ": events.csv differs ("
                                                       << lineCount(events_simulate) << " vs "
                                                       << lineCount(events_observe) << " lines)");

  const Table s = readTable(dir / "simulate" / "trajectory.csv");
  const Table o = readTable(dir / "observe" / "trajectory.csv");
  std::map<std::string, std::size_t> column_of;
  for (std::size_t k = 0; k < o.header.size(); ++k) column_of[o.header[k]] = k;
  std::vector<std::pair<std::size_t, std::size_t>> columns;  // (in simulate, in observe)
  for (std::size_t k = 0; k < s.header.size(); ++k) {
    BOOST_TEST_REQUIRE(column_of.contains(s.header[k]), name << ": observe lacks " << s.header[k]);
    columns.emplace_back(k, column_of[s.header[k]]);
  }
  BOOST_TEST_REQUIRE(s.rows.size() == o.rows.size(), name << ": trajectory.csv rows");
  std::size_t differing = 0, first = 0;
  for (std::size_t r = 0; r < s.rows.size(); ++r) {
    bool same = true;
    for (const auto& [ks, ko] : columns) same = same && s.rows[r][ks] == o.rows[r][ko];
    if (!same && differing++ == 0) first = r;
  }
  BOOST_TEST(differing == 0u, name << ": " << differing << " rows with other master values, first "
                                   << (differing ? s.rows[first][0] : std::string("-")));
  fs::remove_all(dir);
}

}  // namespace

BOOST_AUTO_TEST_CASE(double_mass_cvode) {
  sameMaster("--example double-mass --t-end 200 --integrator cvode", "double_mass_cvode");
}

BOOST_AUTO_TEST_CASE(double_mass_cvode_other_tolerances) {
  sameMaster("--example double-mass --t-end 100 --rtol 1e-8 --atol 1e-10", "double_mass_rtol");
}

BOOST_AUTO_TEST_CASE(double_mass_exact) {
  sameMaster("--example double-mass --t-end 200 --integrator exact", "double_mass_exact");
}

BOOST_AUTO_TEST_CASE(double_mass_timestep) {
  sameMaster("--example double-mass --t-end 200 --integrator timestep", "double_mass_timestep");
}

BOOST_AUTO_TEST_CASE(beam_all_integrators) {
  for (const char* integrator : {"cvode", "exact", "timestep"}) {
    sameMaster(std::string("--example beam --t-end 100 --integrator ") + integrator,
               std::string("beam_") + integrator);
  }
}

BOOST_AUTO_TEST_CASE(system_file_with_two_coupled_contacts) {
  // The 3-DOF chain of tests/core/fixtures.hpp (coupledThreeDof: G not diagonal) as --system.
  const auto dir = scratchDirectory("one_master_system");
  const auto file = dir / "three-dof.yaml";
  {
    std::ofstream out(file);
    out << "name: three-dof\n"
           "M: [[1, 0, 0], [0, 1.5, 0], [0, 0, 1]]\n"
           "C: [[0.08, -0.03, 0], [-0.03, 0.08, -0.03], [0, -0.03, 0.05]]\n"
           "K: [[2, -1, 0], [-1, 2, -1], [0, -1, 1]]\n"
           "W: [[1, 0], [0.6, 1], [0, 0.4]]\n"
           "g_r: [0.3, 0.3]\n"
           "forcing: [{type: harmonic, amplitude: [0, 0, 1.2], omega: 1.1, phase: 0}]\n"
           "impact_law: {type: poisson, restitution: [0.7, 0.7]}\n"
           "master: {q0: [0.1, 0, -0.2], u0: [-0.5, 0, 0.3]}\n"
           "slave: {q0: [0.4, -0.3, 0.5], u0: [0.2, 0.6, -0.4]}\n";
  }
  for (const char* integrator : {"cvode", "exact", "timestep"}) {
    sameMaster("--system '" + file.string() + "' --t-end 200 --integrator " + integrator,
               std::string("system_") + integrator);
  }
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(a_master_that_fails_leaves_the_same_partial_output) {
  // The event cap stops the master at t = 14.73 s (exit 3, numerical failure): observe keeps the
  // master's events and samples up to the failure, as simulate does.
  for (const char* integrator : {"cvode", "exact", "timestep"}) {
    sameMaster(std::string("--example double-mass --t-end 200 --max-events-per-second 3 "
                           "--integrator ") +
                   integrator,
               std::string("failing_") + integrator, 3);
  }
}
