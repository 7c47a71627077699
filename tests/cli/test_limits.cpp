#define BOOST_TEST_MODULE cli.limits
#include <boost/test/unit_test.hpp>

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
