#pragma once
/// \file
/// \brief Validation of a SystemDescription; every failure names the offending field.

#include <stdexcept>
#include <string>

#include "impactkit/core/model/system_description.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

/// A system that violates the assumptions of Section 3 / 6. what() starts with the field name,
/// e.g. "K: not positive definite"; field() is the SystemDescription path ("K", "slave.q0").
class ValidationError : public laws::InputError {
 public:
  ValidationError(std::string field, std::string message)
      : laws::InputError(std::move(field), std::move(message)) {}
};

struct ValidationOptions {
  /// |A - A^T|_max <= symmetry_tolerance * |A|_max counts as symmetric (round-off in files and
  /// in assembled matrices such as the beam's quadratures).
  double symmetry_tolerance = 1e-10;
  /// W is rank-deficient if its smallest singular value is below rank_tolerance * its largest.
  double rank_tolerance = 1e-10;
  /// The master's initial gaps may be negative by at most this much (absolute, in gap units).
  double initial_gap_tolerance = 1e-12;
  /// The largest number of degrees of freedom f (and so of contacts, m <= f). Every run
  /// factorises dense f x f matrices and its matrix exponentials cost O(f^3) per mode change;
  /// docs/system-file.md has the measured load and first-step times.
  int max_dofs = 500;
  /// Every nonzero entry of M, C, K and W must have magnitude in [min_entry, max_entry]: a
  /// subnormal or tiny entry (M = 1e-320) loses its precision and its inverse overflows; a huge
  /// one overflows in the products of the run (K q, W^T M^-1 W, the energies).
  double min_entry = 1e-100;
  double max_entry = 1e100;
  /// The 2-norm condition numbers of M, K and the Delassus matrix G = W^T M^-1 W (the impact
  /// laws' LCP matrix) must not exceed this: beyond it the LCPs, the mode flows and the modal
  /// decompositions lose every significant digit.
  double max_condition = 1e12;
};

/// Checks dimensions, finiteness, symmetry and definiteness of M and K, definiteness of the
/// symmetric part of C (unless allow_undamped), full column rank of W, the restitution
/// coefficients, the forcing and gap-offset dimensions, the size and scale limits of
/// ValidationOptions (f, entry magnitudes, condition numbers), and that the master's initial state
/// satisfies the geometric constraints g(q0, 0) >= 0. Throws ValidationError.
void validate(const SystemDescription& system, const ValidationOptions& options = {});

}  // namespace impactkit::core
