#pragma once
/// \file
/// \brief Check of the energy identity (eq. 15) T+ - T- = gamma_bar^T Lambda and of
/// dissipativity (Remark 2) T+ <= T- for gamma- <= 0, on sampled impacts.

#include <cstdint>

#include "impactkit/laws/impact_law.hpp"

namespace impactkit::proofs_checks {

struct EnergyIdentityResult {
  int samples = 0;
  /// Largest |T+ - T- - gamma_bar^T Lambda| / max(T-, T+) over the samples.
  double max_relative_residual = 0.0;
  /// Largest (T+ - T-) / T- over the samples with gamma- <= 0 (dissipativity: <= 0).
  double max_relative_energy_gain_geometric = -1.0;
};

/// Samples `samples` pre-impact constraint velocities gamma- (uniform in [-1, 1]^m, and a copy
/// with every entry made non-positive for the dissipativity part) from a seeded generator,
/// applies the law on `closed`, and measures eq. 15 and Remark 2.
[[nodiscard]] EnergyIdentityResult checkEnergyIdentity(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                                       const laws::ImpactLaw& law,
                                                       const laws::ContactSet& closed, int samples,
                                                       std::uint64_t seed);

}  // namespace impactkit::proofs_checks
