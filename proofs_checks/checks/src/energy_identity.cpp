#include "impactkit/proofs_checks/energy_identity.hpp"

#include <algorithm>
#include <random>

#include "impactkit/laws/impact_map.hpp"

namespace impactkit::proofs_checks {

EnergyIdentityResult checkEnergyIdentity(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                         const laws::ImpactLaw& law, const laws::ContactSet& closed,
                                         int samples, std::uint64_t seed) {
  const laws::ConstraintVelocityMap S(G, law, closed);
  const auto m = G.rows();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  EnergyIdentityResult r;
  r.samples = samples;
  laws::ImpactOutcome out;
  laws::ImpactWorkspace ws;
  Eigen::VectorXd gamma(m);
  for (int s = 0; s < samples; ++s) {
    for (int pass = 0; pass < 2; ++pass) {
      for (Eigen::Index i = 0; i < m; ++i) {
        gamma(i) = uniform(rng);
        if (pass == 1) gamma(i) = -std::abs(gamma(i));
      }
      S.apply(gamma, out, ws);
      const double T_minus = laws::constraintKineticEnergy(S.delassusFactor(), gamma);
      const double T_plus = laws::constraintKineticEnergy(S.delassusFactor(), out.gamma_plus);
      const auto dual = laws::dualPoint(gamma, out);
      const double scale = std::max({T_minus, T_plus, 1e-300});
      r.max_relative_residual =
          std::max(r.max_relative_residual,
                   std::abs(T_plus - T_minus - dual.gamma_bar.dot(dual.Lambda)) / scale);
      if (pass == 1) {
        r.max_relative_energy_gain_geometric =
            std::max(r.max_relative_energy_gain_geometric, (T_plus - T_minus) / scale);
      }
    }
  }
  return r;
}

}  // namespace impactkit::proofs_checks
