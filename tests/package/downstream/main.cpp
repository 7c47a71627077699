// A downstream program: one Poisson impact on the installed double-mass example, and a
// certification of its impact law (impactkit::certification through impactkit::proofs_checks).
// Exits 0 iff the single-contact closed form gamma+ = -eps gamma- holds and the certification's
// methods agree.
#include <impactkit/core/examples/examples.hpp>
#include <impactkit/core/model/linear_lagrangian_system.hpp>
#include <impactkit/laws/impact_law.hpp>
#include <impactkit/proofs_checks/certification.hpp>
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
  using namespace impactkit::proofs_checks;
  const CertificationProblem problem(system.M(), system.W(), system.impactLaw(),
                                     CertificationDomain::Switched,
                                     CertificationProblem::allNonemptySubsets(system.contacts()));
  CertificationOptions options;
  options.sampled.samples = 200;
  const auto c = certify(problem, options);
  std::cout << "L_S = " << c.exact.L_S << ", methods " << (c.agree ? "agree" : "disagree") << "\n";
  return std::abs(out.gamma_plus(0) - 0.8) < 1e-12 && c.agree ? 0 : 1;
}
