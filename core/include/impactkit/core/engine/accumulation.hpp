#pragma once
/// \file
/// \brief Accumulation points of impacts (Zeno): the per-contact tracking of impact sequences
/// with shrinking velocities, the extrapolated accumulation time, and the report of each
/// accumulation the simulation passes through (docs/simulation.md, "Zeno strategy").
///
/// A single contact under a constant pulling acceleration a and restitution e bounces with
/// velocities v_k = e^k v_0 and flight times dt_k = 2 v_k / a: the intervals shrink
/// geometrically with ratio e and the impacts accumulate at t_inf = t_k + dt_k e / (1 - e).

#include <vector>

namespace impactkit::core {

/// One accumulation point the run passed through.
struct AccumulationRecord {
  double t_cut = 0.0;    ///< time of the last resolved impact, made inelastic (the cut)
  double t_limit = 0.0;  ///< extrapolated accumulation time (t_cut when not extrapolable)
  int contact = 0;
  int impacts = 0;           ///< impacts of the shrinking sequence, the cut included
  double gamma_minus = 0.0;  ///< pre-impact constraint velocity of the cut impact
  /// Kinetic energy the cut removes, T(gamma+ by the impact law) - T(gamma+ inelastic) with the
  /// constraint-space kinetic energy T(gamma) = 1/2 gamma^T G^-1 gamma (relative to the possibly
  /// moving constraints): the energy the unresolved rest of the sequence would have dissipated.
  double discarded_energy = 0.0;
};

/// Tracks, per contact, the current run of impacts with decreasing |gamma-|.
class ImpactSequenceTracker {
 public:
  explicit ImpactSequenceTracker(int contacts = 0);
  /// Records an impact of `contact` at t with pre-impact speed |gamma-| = speed.
  void recordImpact(int contact, double t, double speed);
  /// Ends the contact's sequence (persistent contact, or a cut).
  void reset(int contact);
  /// Impacts in the contact's current shrinking sequence.
  [[nodiscard]] int length(int contact) const;
  /// t_inf extrapolated from the last two intervals (ratio r = dt_k / dt_{k-1} < 1:
  /// t_inf = t_k + dt_k r / (1 - r)); returns t_last when fewer than three impacts or r >= 1.
  [[nodiscard]] double extrapolatedLimit(int contact) const;

 private:
  struct Sequence {
    std::vector<double> times;  // the last three impact times at most
    double last_speed = 0.0;
    int length = 0;
  };
  std::vector<Sequence> seq_;
};

}  // namespace impactkit::core
