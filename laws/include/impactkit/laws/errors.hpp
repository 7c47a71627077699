#pragma once
/// \file
/// \brief The two error types every library throws (docs/architecture.md, "Errors"): InputError
/// for input that cannot be used (an option, a system file, an event log), carrying the path of
/// the offending field, and NumericalError for a computation that fails on valid input (an LCP,
/// CVODE, a run that cannot continue). laws is the bottom module, so every module derives its
/// own error types from these two (core::ValidationError, core::SystemFileError,
/// core::EventLogError, analysis::RunTooLarge; laws::LcpError, core::SimulationError,
/// core::IntegratorError, analysis::RunFailed) and a caller can catch the two bases.
/// I/O and environment failures are core::IoError (impactkit/core/io/io_error.hpp).

#include <stdexcept>
#include <string>
#include <utility>

namespace impactkit::laws {

/// Bad input. field() is a structured path into the options or data the library was given:
/// "integrator.rtol" (core::SimulationOptions), "monte_carlo.trials" (analysis::MonteCarloOptions),
/// "accuracy.times" (analysis::AccuracyRequest), "K", "slave.q0" (a SystemDescription), or several
/// such paths joined by ", " when the options are wrong only together ("t_end, dt_output"); empty
/// when the input has no such path (a file named in the message). message() is the problem
/// without the path; what() is "<field>: <message>" (just the message when field is empty).
/// Front ends name their own flags by mapping field() (cli/field_flags.cpp), never by parsing
/// what().
class InputError : public std::invalid_argument {
 public:
  InputError(std::string field, std::string message)
      : std::invalid_argument(field.empty() ? message : field + ": " + message),
        field_(std::move(field)),
        message_(std::move(message)) {}
  explicit InputError(std::string message) : InputError(std::string(), std::move(message)) {}

  [[nodiscard]] const std::string& field() const noexcept { return field_; }
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 private:
  std::string field_;
  std::string message_;
};

/// A numerical failure on valid input: a solver that fails, a run that cannot continue, a
/// non-finite result. The message names what failed and, for a run, the simulated time.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace impactkit::laws
