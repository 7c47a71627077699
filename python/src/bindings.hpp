#pragma once
/// \file
/// \brief The pieces of the Python module _impactkit (docs/python.md): each bind* function adds
/// one part of the API to the module, and the helpers every part shares: numpy <-> Eigen
/// conversions that refuse unsafe input by naming the keyword, and the error translation that
/// turns a library's field path into the keyword the Python user typed.

#include <pybind11/pybind11.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace impactkit::python {

namespace py = pybind11;

/// The exception types impactkit.InputError (ValueError, with .field), impactkit.NumericalError
/// (RuntimeError) and impactkit.IoError (OSError), and the translator of every C++ exception
/// into one of them (errors.cpp).
void bindErrors(py::module_& m);
/// impactkit.System: from_file, example, the constructor from matrices, properties, to_yaml
/// (system.cpp).
void bindSystem(py::module_& m);
/// impactkit.impact, simulate, observe and their result types (runs.cpp).
void bindRuns(py::module_& m);
/// The studies (certify, check, montecarlo, ...; studies.cpp).
void bindStudies(py::module_& m);
/// impactkit.continuation (alias continue_) and impactkit.measure (studies_continuation.cpp).
void bindContinuationStudies(py::module_& m);

/// A library's field path as the keyword the user of `function` typed: the option the CLI's
/// table (cli/field_flags.cpp) names it by for the command of the same name, in snake_case
/// ("slave.q0" in observe -> "slave_q0", "integrator.rtol" -> "rtol"); a path without a row
/// keeps its name ("K"). Several paths joined by ", " map part by part.
[[nodiscard]] std::string keywordForField(std::string_view function, std::string_view field);

/// Bad input found by the bindings themselves, naming the keyword (field) directly: raised in
/// Python as impactkit.InputError with .field = field.
class KeywordError : public std::invalid_argument {
 public:
  KeywordError(std::string field, const std::string& message)
      : std::invalid_argument(field + ": " + message), field_(std::move(field)) {}
  /// A message that does not start with the field (a file before it: "sys.yaml: K: ...").
  [[nodiscard]] static KeywordError withText(std::string field, const std::string& text) {
    KeywordError e(std::move(field), "");
    static_cast<std::invalid_argument&>(e) = std::invalid_argument(text);
    return e;
  }
  [[nodiscard]] const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// Runs `body` and rethrows every laws::InputError it throws as a KeywordError naming the
/// keyword of `function` (keywordForField), so that the translator reports the Python name.
template <class Body>
decltype(auto) withKeywords(std::string_view function, Body&& body);

/// The translation step of withKeywords (errors.cpp): call inside a catch block.
[[noreturn]] void rethrowWithKeywords(std::string_view function);

template <class Body>
decltype(auto) withKeywords(std::string_view function, Body&& body) {
  try {
    return body();
  } catch (...) {
    rethrowWithKeywords(function);
  }
}

}  // namespace impactkit::python
