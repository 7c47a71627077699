// A downstream program: one Poisson impact on the installed double-mass example. Exits 0 iff the
// single-contact closed form gamma+ = -eps gamma- holds.
#include <impactkit/core/examples.hpp>
#include <impactkit/core/linear_lagrangian_system.hpp>
#include <impactkit/laws/impact_law.hpp>
#include <impactkit/version.hpp>

#include <cmath>
#include <iostream>

int main() {
  const impactkit::core::LinearLagrangianSystem system(impactkit::core::doubleMassExample());
  const Eigen::Vector2d gamma_minus(-1.0, 0.5);
  const auto out = impactkit::laws::applyImpactLaw(system.impactLaw(), system.delassus(),
                                                   gamma_minus, impactkit::laws::ContactSet{0});
  std::cout << "impactkit " << impactkit::kVersion << " gamma+ = " << out.gamma_plus.transpose()
            << "\n";
  return std::abs(out.gamma_plus(0) - 0.8) < 1e-12 ? 0 : 1;
}
