#define BOOST_TEST_MODULE cli.limits
#include <boost/test/unit_test.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "cli/cli_runner.hpp"

// Limits of the CLI that docs/errors.md cannot state as a fast one-line row: running out of
// memory (exit 5, one line naming the command and the phase).

namespace {

/// A chain of f unit masses with two contacts, every matrix written in full.
void writeChain(const std::filesystem::path& path, int f) {
  std::ofstream out(path);
  auto matrix = [&](const char* key, const char* diag, const char* off) {
    out << key << ": [";
    for (int i = 0; i < f; ++i) {
      out << (i ? ", [" : "[");
      for (int j = 0; j < f; ++j)
        out << (j ? ", " : "") << (i == j ? diag : (i - j == 1 || j - i == 1 ? off : "0"));
      out << "]";
    }
    out << "]\n";
  };
  matrix("M", "1", "0");
  matrix("C", "0.02", "-0.01");
  matrix("K", "2", "-1");
  out << "W: [";
  for (int i = 0; i < f; ++i)
    out << (i ? ", " : "") << (i == 0 ? "[1, 0]" : i == f - 1 ? "[0, 1]" : "[0, 0]");
  out << "]\ng_r: [0.1, 0.1]\nimpact_law: {type: poisson, restitution: [0.8, 0.8]}\n";
}

}  // namespace

// The CLI under test is built like this test: with AddressSanitizer in the sanitized tree. GCC
// says so with __SANITIZE_ADDRESS__, clang (the sanitized tree's compiler) with __has_feature.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define IMPACTKIT_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define IMPACTKIT_TEST_SANITIZED 1
#endif
#endif

BOOST_AUTO_TEST_CASE(out_of_memory_is_one_line_with_its_own_exit_code) {
#if defined(IMPACTKIT_TEST_SANITIZED)
  BOOST_TEST_MESSAGE("skipped: a sanitizer's shadow memory does not run under ulimit -v");
#else
  const auto dir = std::filesystem::temp_directory_path() / "impactkit_cli_limits";
  std::filesystem::create_directories(dir);
  const auto file = dir / "chain300.yaml";
  writeChain(file, 300);  // loading it takes ~140 MB (docs/system-file.md)
  // 100 MB of address space: enough to start, not to load the system.
  const std::string command = "ulimit -v 100000; '" + std::string(IMPACTKIT_CLI) +
                              "' impact --system '" + file.string() + "' --gamma-minus -1,-1 2>'" +
                              (dir / "err.txt").string() + "'";
  const int status = std::system(command.c_str());
  std::ifstream in(dir / "err.txt");
  const std::string err((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  BOOST_TEST(WIFEXITED(status));
  BOOST_TEST(WEXITSTATUS(status) == 5, "exit " << WEXITSTATUS(status) << ", stderr " << err);
  BOOST_TEST(err == "impactkit: out of memory: impact, loading the system\n", err);
  // Without the address-space limit the same file loads.
  const auto ok =
      impactkit::test::runCli("impact --system '" + file.string() + "' --gamma-minus -1,-1");
  BOOST_TEST(ok.exit_code == 0, ok.err);
  std::filesystem::remove_all(dir);
#endif
}

// Issue 14: the system-file size limit and the f <= 500 limit are defaults a user may move
// (--max-file-size MiB, --max-dofs F, docs/system-file.md); each refusal says which option.
BOOST_AUTO_TEST_CASE(max_file_size_and_max_dofs_move_the_load_limits) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("impactkit_cli_limits_options_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "chain6.yaml";
  writeChain(file, 6);
  const auto bytes = std::filesystem::file_size(file);
  const std::string system = "impact --system '" + file.string() + "' --gamma-minus -1,-1";
  // Defaults: 32 MiB, f <= 500: accepted.
  BOOST_TEST(impactkit::test::runCli(system).exit_code == 0);
  // 0.0001 MiB = 104 bytes, below the file: refused before parsing, naming the option.
  const auto small = impactkit::test::runCli(system + " --max-file-size 0.0001");
  BOOST_TEST(small.exit_code == 2, small.err);
  BOOST_TEST(small.err.find(std::to_string(bytes) + " bytes, above the limit of 104 bytes") !=
                 std::string::npos,
             small.err);
  BOOST_TEST(small.err.find("--max-file-size raises it") != std::string::npos, small.err);
  BOOST_TEST(impactkit::test::runCli(system + " --max-file-size 1").exit_code == 0);
  // f = 6 against --max-dofs 5 and 6.
  const auto few = impactkit::test::runCli(system + " --max-dofs 5");
  BOOST_TEST(few.exit_code == 2, few.err);
  BOOST_TEST(few.err.find("M: 6 degrees of freedom, above the limit of 5 (--max-dofs raises it") !=
                 std::string::npos,
             few.err);
  BOOST_TEST(impactkit::test::runCli(system + " --max-dofs 6").exit_code == 0);
  // Out of range.
  BOOST_TEST(impactkit::test::runCli(system + " --max-dofs 0").exit_code == 2);
  BOOST_TEST(impactkit::test::runCli(system + " --max-file-size 0").exit_code == 2);
  std::filesystem::remove_all(dir);
}

// certify and check run in impactkit-certify.so beside the executable (cli/proofs_plugin.hpp):
// an executable without it says so in one line, exit 4 (an environment failure); the other
// subcommands do not need it.
BOOST_AUTO_TEST_CASE(a_missing_certification_plugin_is_one_line_exit_4) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("impactkit_cli_limits_plugin_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto exe = dir / "impactkit";
  std::filesystem::copy_file(IMPACTKIT_CLI, exe, std::filesystem::copy_options::overwrite_existing);
  const std::string err = (dir / "err.txt").string();
  auto run = [&](const std::string& args) {
    const int status =
        std::system(("'" + exe.string() + "' " + args + " >/dev/null 2>'" + err + "'").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  auto stderrText = [&] {
    std::ifstream in(err);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  for (const std::string& command :
       {"certify --example double-mass --out '" + (dir / "c").string() + "'",
        "check --example double-mass --t-end 1 --out '" + (dir / "k").string() + "'"}) {
    BOOST_TEST(run(command) == 4, command);
    const std::string e = stderrText();
    BOOST_TEST(impactkit::test::lineCount(e) == 1, e);
    BOOST_TEST(e.find("cannot load the certification plugin") != std::string::npos, e);
    BOOST_TEST(e.find("impactkit-certify.so") != std::string::npos, e);
  }
  BOOST_TEST(run("impact --example double-mass --gamma-minus -1,-1") == 0, stderrText());
  BOOST_TEST(run("certify --help") == 0, "the options stay in the executable");
  std::filesystem::remove_all(dir);
}
