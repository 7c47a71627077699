#pragma once
// The one place where exceptions become exit codes and error lines (docs/errors.md): main.cpp
// calls describeCurrentException in its catch-all handler.

#include <string>

namespace impactkit::cli {

struct ErrorReport {
  int exit_code = 0;
  std::string line;  ///< one line for stderr, without the newline
};

/// The exception being handled (call it inside a catch handler only) as its stderr line and
/// exit code, for subcommand `command` (its flags name the fields of a laws::InputError, by
/// cli/field_flags.cpp):
///   laws::InputError, other std::invalid_argument     2  "impactkit: error: ..."
///   laws::NumericalError (RunFailed, LcpError, ...)   3  "impactkit: numerical failure: ..."
///   core::IoError, filesystem_error, ios failure      4  "impactkit: I/O error: ..."
///   analysis::GnuplotError                            4  "impactkit: figure failure: ..."
///   std::bad_alloc                                    5  "impactkit: out of memory: ..."
///   any other std::exception                          3  "impactkit: failure: ..."
[[nodiscard]] ErrorReport describeCurrentException(const std::string& command);

}  // namespace impactkit::cli
