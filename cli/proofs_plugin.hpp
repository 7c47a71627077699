#pragma once
// The certification plugin: `certify` and `check` run in impactkit-certify.so, a shared library
// next to the executable that links Ipopt (-> MUMPS, LAPACK, BLAS, gfortran), GLPK and the
// certification and checks libraries. The executable keeps every option (CLI11 definitions, so
// --help and cli/field_flags.cpp stay complete) and loads the plugin only when one of the two
// runs: no other subcommand maps those ~20 libraries at start-up (docs/benchmarks.md, "Start-up").
// Not part of any library's public API.

#include <cstdint>
#include <string>

#include "cli_support.hpp"
#include "impactkit/proofs_checks/check_suite.hpp"

namespace impactkit::cli {

/// The options of `impactkit certify`, parsed by the executable, run by the plugin.
struct CertifyOptions {
  SystemSource source;
  std::string law;
  std::string restitution;
  std::string domain = "switched";
  std::string closed;
  bool all_subsets = false;
  int samples = 100000;
  std::uint64_t seed = 1;
  bool margin = false;
  bool sweep = false;
  bool quiet = false;
  int sweep_resolution = 101;
  int margin_starts = 4;
  double monotonicity_tolerance = 1e-9;
  double full_dimension_tolerance = 1e-9;
  std::string out;
};

/// The options of `impactkit check`.
struct CheckOptions {
  SystemSource source;
  proofs_checks::CheckSuiteOptions suite;  // plain data: no function of the checks library runs
  std::string only;
  std::string out;
  bool quiet = false;
  bool force = false;  // --force: a --t-end beyond analysis::RunLimits
};

/// The plugin's file name, looked up in the directory of /proc/self/exe.
inline constexpr const char* kProofsPluginName = "impactkit-certify.so";

/// The plugin's entry points (extern "C", resolved with dlsym): each returns the exit code and
/// lets every exception through to main.cpp's handler (the plugin resolves the executable's
/// cli_support symbols, so BadInput and setPhase are the executable's own).
using CertifyEntry = int (*)(const CertifyOptions&);
using CheckEntry = int (*)(CheckOptions&);

/// Loads the plugin (once) and returns the address of `symbol`. Throws core::IoError (exit 4,
/// one line) when the file is missing or cannot be loaded.
[[nodiscard]] void* proofsPluginSymbol(const char* symbol);

}  // namespace impactkit::cli
