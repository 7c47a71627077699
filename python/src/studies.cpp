/// \file
/// \brief The studies of impactkit (certify, check, montecarlo, lyapunov, periodic, continuation,
/// robustness, bifurcation, basins, measure): added by their own change (docs/python.md).

#include "bindings.hpp"

namespace impactkit::python {

void bindStudies(py::module_& m) {
  (void)m;
}

}  // namespace impactkit::python
