/// \file
/// \brief The Python extension module _impactkit (docs/python.md), re-exported by the package
/// impactkit (python/impactkit/__init__.py).

#include "bindings.hpp"
#include "impactkit/version.hpp"

PYBIND11_MODULE(_impactkit, m) {
  namespace ip = impactkit::python;
  m.doc() =
      "impactkit: linear Lagrangian systems with impacts and the collision-time observer "
      "(the C++ extension; import the package impactkit)";
  m.attr("__version__") = impactkit::kVersion;
  ip::bindErrors(m);
  ip::bindSystem(m);
  ip::bindRuns(m);
  ip::bindStudies(m);
  ip::bindContinuationStudies(m);
}
