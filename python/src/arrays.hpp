#pragma once
/// \file
/// \brief What the bindings share beyond errors: the Python System's handle, numpy <-> Eigen
/// conversions that refuse unsafe input naming the keyword, and the keyword-option reader that
/// refuses unknown options (defined in system.cpp, the one TU that instantiates them).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::python {

/// impactkit.System: a validated, factorised system (shared: a result keeps its system alive,
/// and the read-only arrays view its matrices) and its label in summaries ("double-mass", the
/// file's path, "System(...)").
struct SystemHandle {
  std::shared_ptr<const core::LinearLagrangianSystem> system;
  std::string label;
};

/// obj as a float64 matrix (2-d; a list of rows works). Refuses, naming `field`: complex,
/// object, string, boolean and other non-numeric dtypes (integers and floats of at most 64 bits
/// convert exactly or by widening), a wrong number of dimensions, non-finite entries.
[[nodiscard]] Eigen::MatrixXd matrixArg(py::handle obj, const std::string& field);
/// obj as a float64 vector (1-d; a Python number or a 0-d array is a vector of one), refused as
/// matrixArg does; `size` >= 0 also checks the length ("field: 3 entries, expected 2").
[[nodiscard]] Eigen::VectorXd vectorArg(py::handle obj, const std::string& field, int size = -1);

/// A read-only numpy view of `x` (no copy) kept alive by `owner`.
[[nodiscard]] py::array readOnlyView(const Eigen::MatrixXd& x, py::handle owner);
[[nodiscard]] py::array readOnlyView(const Eigen::VectorXd& x, py::handle owner);
/// A new numpy array holding a copy of x.
[[nodiscard]] py::array toArray(const Eigen::VectorXd& x);

/// The keyword options of one call: typed reads with defaults, and finish(), which refuses
/// every keyword not read ("unknown option 'x' (known: ...)"). A value of the wrong type is an
/// InputError naming the keyword.
class KeywordOptions {
 public:
  KeywordOptions(std::string function, const py::kwargs& kwargs);
  [[nodiscard]] bool has(const std::string& name);        ///< given and not None (marks it known)
  [[nodiscard]] py::object raw(const std::string& name);  ///< None when absent
  [[nodiscard]] double number(const std::string& name, double fallback);
  [[nodiscard]] int integer(const std::string& name, int fallback);
  [[nodiscard]] bool flag(const std::string& name, bool fallback);
  [[nodiscard]] std::string text(const std::string& name, const std::string& fallback);
  [[nodiscard]] std::optional<int> optionalInteger(const std::string& name);
  /// Throws InputError for the first keyword no read asked for.
  void finish() const;

 private:
  std::string function_;
  py::dict kwargs_;
  std::set<std::string> known_;
};

/// The system argument of a run or study: an impactkit.System (InputError "system" otherwise).
[[nodiscard]] const SystemHandle& systemArg(py::handle obj);

}  // namespace impactkit::python
