#include "error_report.hpp"

#include <exception>
#include <filesystem>
#include <ios>
#include <new>
#include <stdexcept>

#include "cli_support.hpp"
#include "field_flags.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::cli {

namespace {

/// An InputError's message as the user sees it: the field named by the command's flag when the
/// table maps it, else as the library named it.
std::string inputMessage(const std::string& command, const laws::InputError& e) {
  const std::string flag = flagForField(command, e.field());
  std::string what = flag.empty() ? std::string(e.what()) : flag + ": " + e.message();
  // The run limits are a default the user may lift (RunOptions and accuracy's --force).
  if (dynamic_cast<const analysis::RunTooLarge*>(&e) != nullptr) what += "; --force runs it anyway";
  return what;
}

ErrorReport report(int code, const char* kind, const std::string& message) {
  return {code, std::string("impactkit: ") + kind + ": " + oneLine(message)};
}

}  // namespace

ErrorReport describeCurrentException(const std::string& command) {
  try {
    throw;
  } catch (const laws::InputError& e) {
    return report(kBadInput, "error", inputMessage(command, e));
  } catch (const std::invalid_argument& e) {
    return report(kBadInput, "error", e.what());
  } catch (const laws::NumericalError& e) {
    return report(kNumericalFailure, "numerical failure", e.what());
  } catch (const core::IoError& e) {
    return report(kIoFailure, "I/O error", e.what());
  } catch (const analysis::GnuplotError& e) {
    // The figure renderer is the environment: every data file is complete when it runs.
    return report(kIoFailure, "figure failure", e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    return report(kIoFailure, "I/O error", e.what());
  } catch (const std::ios_base::failure& e) {
    return report(kIoFailure, "I/O error", e.what());
  } catch (const std::bad_alloc&) {
    return {kOutOfMemory, "impactkit: out of memory: " + command + ", " + phase()};
  } catch (const std::exception& e) {
    return report(kNumericalFailure, "failure", e.what());
  } catch (...) {
    return {kNumericalFailure, "impactkit: failure: unknown exception"};
  }
}

}  // namespace impactkit::cli
