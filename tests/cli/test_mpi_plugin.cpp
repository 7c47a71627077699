// MPI in a plugin (cli/mpi_plugin.hpp, issue 16's start-up): the executable links no MPI library
// and opens impactkit-mpi.so only in a process an MPI launcher started (OMPI_COMM_WORLD_SIZE,
// PMIX_RANK, PMI_SIZE). What the process loads is read from the dynamic loader itself
// (LD_DEBUG=files lists every object it maps, dlopened ones included), so the test fails
// whenever OpenMPI is mapped by a process that is not a rank (as it was before the plugin).
// Built in both trees; the MPI-ON tree (IMPACTKIT_TEST_WITH_MPI) adds the positive control
// under mpirun and the missing, broken and foreign plugin cases.

#define BOOST_TEST_MODULE cli.mpi_plugin
#include <boost/test/unit_test.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli/cli_runner.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

namespace fs = std::filesystem;

namespace {

// No launcher variables from the environment the tests run in: this process is not a rank.
const std::string kNotARank = "env -u OMPI_COMM_WORLD_SIZE -u PMIX_RANK -u PMI_SIZE ";

struct Run {
  int exit_code = -1;
  std::string err;
};

/// `prefix 'exe' args`, stdout to /dev/null, stderr returned.
Run run(const std::string& prefix, const std::string& exe, const std::string& args,
        const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string command =
      prefix + "'" + exe + "' " + args + " >/dev/null 2>'" + err.string() + "'";
  const int status = std::system(command.c_str());
  Run r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  r.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

std::string study(const fs::path& out) {
  return "montecarlo --example double-mass --trials 2 --t-end 1 --integrator exact --no-figure "
         "--quiet --out '" +
         out.string() + "'";
}

bool mapsMpi(const std::string& ld_debug) {
  return ld_debug.find("libmpi") != std::string::npos ||
         ld_debug.find("libopen-pal") != std::string::npos ||
         ld_debug.find("impactkit-mpi.so") != std::string::npos;
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_process_that_is_not_a_rank_maps_no_mpi_library) {
  const auto dir = impactkit::test::scratchDirectory("mpi_plugin_maps");
  for (const std::string& args : {std::string("--help"), study(dir / "mc"),
                                  std::string("simulate --example double-mass --t-end 1 "
                                              "--no-figure --quiet --out '") +
                                      (dir / "sim").string() + "'"}) {
    const Run r = run(kNotARank + "LD_DEBUG=files ", IMPACTKIT_CLI, args, dir);
    BOOST_TEST(r.exit_code == 0, args << "\n" << r.err.substr(0, 2000));
    // The loader's log is there (the check can see a library): the toolkit's own core.
    BOOST_TEST(r.err.find("libimpactkit_core") != std::string::npos, args);
    BOOST_TEST(!mapsMpi(r.err), args << ": an MPI library is mapped");
  }
  fs::remove_all(dir);
}

#if IMPACTKIT_TEST_WITH_MPI
namespace {

// mpirun as in test_montecarlo_mpi.cpp; `timeout` turns a hang into a failure.
std::string mpirun(int ranks) {
  std::string c = std::string("timeout 300 '") + IMPACTKIT_MPIEXEC + "' --oversubscribe";
  if (::geteuid() == 0) c += " --allow-run-as-root";
  return c + " -n " + std::to_string(ranks) + " ";
}

/// A copy of the executable alone in `dir` (its plugins are looked up beside /proc/self/exe).
std::string lonelyCopy(const fs::path& dir) {
  const auto exe = dir / "impactkit";
  fs::copy_file(IMPACTKIT_CLI, exe, fs::copy_options::overwrite_existing);
  return exe.string();
}

}  // namespace

// The positive control: a rank does load the plugin and OpenMPI (so the check above can fail).
BOOST_AUTO_TEST_CASE(a_rank_loads_the_plugin_and_openmpi) {
  const auto dir = impactkit::test::scratchDirectory("mpi_plugin_rank");
  const Run r = run("LD_DEBUG=files " + mpirun(1), IMPACTKIT_CLI, study(dir / "mc"), dir);
  BOOST_TEST(r.exit_code == 0, r.err.substr(0, 2000));
  BOOST_TEST(r.err.find("impactkit-mpi.so") != std::string::npos);
  BOOST_TEST(r.err.find("libmpi.so") != std::string::npos);
  BOOST_TEST(fs::exists(dir / "mc" / "summary.json"));
  fs::remove_all(dir);
}

// Under a launcher, no plugin beside the executable (or a file that is not one, or a shared
// object without its entries): one line, exit 4 (an environment failure), before any MPI call,
// so no rank waits for another. The launcher is faked by its variable (no MPI call happens).
BOOST_AUTO_TEST_CASE(a_missing_broken_or_foreign_plugin_is_one_line_exit_4) {
  const auto dir = impactkit::test::scratchDirectory("mpi_plugin_missing");
  const std::string exe = lonelyCopy(dir);
  const std::string rank = kNotARank + "OMPI_COMM_WORLD_SIZE=2 ";
  const fs::path plugin = dir / "impactkit-mpi.so";
  struct Case {
    std::string name, fragment;
  };
  for (const Case& c :
       {Case{"missing", "cannot load the MPI plugin"}, Case{"broken", "cannot load the MPI plugin"},
        Case{"foreign", "has no entry impactkit_mpi_open_v1"}}) {
    fs::remove(plugin);
    if (c.name == "broken") std::ofstream(plugin) << "not an ELF file\n";
    if (c.name == "foreign")
      fs::copy_file(fs::path(IMPACTKIT_CLI).parent_path() / "impactkit-certify.so", plugin);
    const Run r = run(rank, exe, study(dir / "mc"), dir);
    BOOST_TEST(r.exit_code == 4, c.name << ": " << r.err);
    BOOST_TEST(impactkit::test::lineCount(r.err) == 1, c.name << ": " << r.err);
    BOOST_TEST(r.err.find(c.fragment) != std::string::npos, c.name << ": " << r.err);
    BOOST_TEST(r.err.find("impactkit-mpi.so") != std::string::npos, c.name << ": " << r.err);
    BOOST_TEST(!fs::exists(dir / "mc" / "summary.json"), c.name << ": nothing written");
  }
  // Not a rank: the same lonely executable runs the study without any plugin.
  fs::remove(plugin);
  const Run alone = run(kNotARank, exe, study(dir / "mc"), dir);
  BOOST_TEST(alone.exit_code == 0, alone.err);
  fs::remove_all(dir);
}
#else
// Without MPI built in, several ranks are refused (each would run the whole study).
BOOST_AUTO_TEST_CASE(several_ranks_without_mpi_built_in_are_refused) {
  const auto dir = impactkit::test::scratchDirectory("mpi_plugin_off");
  const Run r = run(kNotARank + "OMPI_COMM_WORLD_SIZE=2 ", IMPACTKIT_CLI, study(dir / "mc"), dir);
  BOOST_TEST(r.exit_code == 2, r.err);
  BOOST_TEST(r.err.find("built without MPI") != std::string::npos, r.err);
  fs::remove_all(dir);
}
#endif
