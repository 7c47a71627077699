#include "impactkit/analysis/continuation.hpp"

#include <fmt/format.h>
#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A located sign change of prod (mu_i mu_j - 1) is a Neimark-Sacker point when a complex pair
// has |mu| within this of 1 (located to |ds| <= 1e-10, |mu| is within ~1e-9 of 1 there; a real
// pair with mu_i mu_j = 1, a neutral saddle, has no such complex pair).
constexpr double kNeimarkSackerModulusTolerance = 1e-6;
// Impact grazing from the impacting side (locateImpactGrazing): the valid-side orbits are shot
// at measures each kGrazingApproachFactor times the last, down
// to kGrazingFloorFactor times the shooting's own grazing refusal (grazing_velocity_tolerance;
// below it the orbit is refused as grazing); a shot that fails or reduces the measure by less
// than the factor kGrazingMinReduction (nodes too close make the extrapolation ill-conditioned)
// aims halfway back, at most kGrazingMaxFailures times. The extrapolated grazing is accepted
// when its error estimate is at most kGrazingAcceptFactor location_tolerance (1e-8 by default).
constexpr double kGrazingApproachFactor = 0.25;
constexpr double kGrazingFloorFactor = 5.0;
constexpr double kGrazingMinReduction = 0.8;
constexpr int kGrazingMaxFailures = 8;
constexpr double kGrazingAcceptFactor = 100.0;
// Grazing as a regular root (locateGrazingAsRoot): the grazing contact's stop is moved out of
// reach by kFreeShiftFactor max(1, gap scale) (the orbit's gaps stay within +- the gap scale, so
// the moved stop is never reached; its round-off, ~1e-16 kFreeShiftFactor max(1, gap scale),
// is far below the location tolerance). The gap minimum's time is refined by the secant on
// gamma_i(t) = 0 from the smallest grid sample until |dt| <= kMinimumTimeTolerance kT (at most
// kMinimumIterations runs). The bracket is searched for in at most kBracketSteps steps.
// The impacting side agrees when the impact velocity's linear extrapolation to 0 lands within
// kSideAgreement times the distance of its last orbit from the root (the extrapolation's error
// is second order in that distance) plus kGrazingAcceptFactor location_tolerance.
constexpr double kFreeShiftFactor = 10.0;
constexpr double kMinimumTimeTolerance = 1e-14;
constexpr int kMinimumIterations = 30;
constexpr int kBracketSteps = 60;
constexpr double kSideAgreement = 0.1;
// A new impact on an impacting contact (locateNewImpactGrazing): the orbits are described with at
// least this many samples per forcing period.
constexpr int kRootSamplesPerPeriod = 4000;

void positive(double v, const char* field) {
  if (!std::isfinite(v) || !(v > 0.0))
    throw laws::InputError(std::string("continuation.") + field, "must be a finite number > 0");
}

// The system at one parameter value with its map over k periods (the map keeps a reference to
// the system: both live here).
struct MapAt {
  std::unique_ptr<core::LinearLagrangianSystem> system;
  std::unique_ptr<StroboscopicMap> map;
};

using Signature = std::vector<std::pair<int, int>>;  // (contact, kind) of each event

// A valid-side orbit near an impact grazing: its grazing measure m (an impact's |gamma-| /
// velocity scale), y = (x, p) and norm. Along the branch these are smooth functions of m through
// m = 0 (the orbit as a boundary-value problem in its impact times and states is smooth at
// grazing; only the map's derivatives blow up, like 1 / m), which is what the extrapolation uses.
struct GrazeSample {
  double m = 0.0;
  Eigen::VectorXd y;
  double norm = 0.0;
};

// The Lagrange polynomial through the last `count` samples' (y, norm) as functions of m,
// evaluated at m.
std::pair<Eigen::VectorXd, double> extrapolateInMeasure(const std::vector<GrazeSample>& s,
                                                        std::size_t count, double m) {
  const std::size_t first = s.size() - count;
  Eigen::VectorXd y = Eigen::VectorXd::Zero(s.back().y.size());
  double norm = 0.0;
  for (std::size_t i = first; i < s.size(); ++i) {
    double w = 1.0;
    for (std::size_t j = first; j < s.size(); ++j)
      if (j != i) w *= (m - s[j].m) / (s[i].m - s[j].m);
    y += w * s[i].y;
    norm += w * s[i].norm;
  }
  return {y, norm};
}

// j when `b` is `a` with its events j and j + 1, impacts of different contacts, swapped; else
// -1.
int swappedPair(const Signature& a, const Signature& b) {
  if (a.size() != b.size()) return -1;
  const int impact = static_cast<int>(core::EventKind::Impact);
  for (std::size_t j = 0; j + 1 < a.size(); ++j) {
    if (a[j] == b[j]) continue;
    const bool swapped = a[j] == b[j + 1] && a[j + 1] == b[j] && a[j].first != a[j + 1].first &&
                         a[j].second == impact && a[j + 1].second == impact &&
                         std::equal(a.begin() + static_cast<std::ptrdiff_t>(j) + 2, a.end(),
                                    b.begin() + static_cast<std::ptrdiff_t>(j) + 2);
    return swapped ? static_cast<int>(j) : -1;
  }
  return -1;
}

// The RMS norm over the period (trapezoid over the samples, events included); |x0| without
// samples.
double rmsNorm(const std::vector<OrbitSample>& S, const Eigen::VectorXd& x0) {
  double integral = 0.0;
  for (std::size_t i = 1; i < S.size(); ++i)
    integral += 0.5 * (S[i].t - S[i - 1].t) * (S[i].x.squaredNorm() + S[i - 1].x.squaredNorm());
  const double span = S.empty() ? 0.0 : S.back().t - S.front().t;
  return span > 0.0 ? std::sqrt(integral / span) : x0.norm();
}

// The orbit with one contact's impact removed (locateGrazingAsRoot): the periodic orbit of the
// system whose contact i has its stop moved out of reach, and the minimum over the period of
// contact i's own gap along it. Near a grazing of contact i this orbit is smooth in the
// parameter on both sides (it is a flight orbit for contact i), and its minimum gap is 0 exactly
// at the grazing orbit.
struct FreeOrbit {
  PeriodicOrbit orbit;  // samples' gaps: contact i's own (not the moved stop's)
  double gap = 0.0;     // min over the period of contact i's gap
  double t = 0.0;       // where, in (0, kT]
};

// Thrown out of the root finder when an evaluation fails.
struct RootFailure {
  std::string why;
};

// A converged point of the branch with everything the test functions need.
struct Solved {
  Eigen::VectorXd y;        // (x, p)
  Eigen::MatrixXd Phi;      // DP_k at y
  Eigen::VectorXd dGdp;     // at y
  Eigen::VectorXd tangent;  // unit null vector of J, oriented as the reference
  int iterations = 0;
  unsigned flags = core::kTangentDifferentiable;
  PeriodicOrbit orbit;  // described (events, gaps, samples)
  Signature signature;
  double grazing = kInf;
  bool grazing_is_impact = false;  // the grazing measure is an impact's |gamma-| / scale
  int grazing_contact = -1;        // the contact the grazing measure belongs to
  double norm = 0.0;
  double psi_pd = 0.0, psi_lp = 0.0, psi_ns = 0.0, det_minus = 0.0;
  [[nodiscard]] bool differentiable() const { return flags == core::kTangentDifferentiable; }
};

class Continuer {
 public:
  Continuer(const core::SystemDescription& base, const ContinuationOptions& o)
      : base_(base), o_(o), lo_(std::min(o.from, o.to)), hi_(std::max(o.from, o.to)) {}

  ContinuationResult run(const Eigen::VectorXd& guess);

 private:
  MapAt mapAt(double p, int k) const {
    MapAt m;
    m.system = std::make_unique<core::LinearLagrangianSystem>(
        systemAtParameter(o_.parameter, base_, p, true));
    PoincareMapOptions mo = o_.orbit.map;
    mo.period_multiple = k;
    m.map = std::make_unique<StroboscopicMap>(*m.system, mo);
    return m;
  }
  // Near grazing (grazing measure m -> 0) the map's p-derivatives grow like 1/m and 1/m^3:
  // the central difference's step shrinks like m^2 to keep its relative error small, down to
  // a floor above round-off.
  double fdStep(double p) const {
    const double m2 = std::min(1.0, fd_measure_ * fd_measure_);
    return std::max(o_.parameter_step * m2, 1e-13) * std::max(1.0, std::abs(p));
  }
  bool inRange(double p) const {
    try {
      checkSystemParameterValue(o_.parameter, p);
      return true;
    } catch (const laws::InputError&) {
      return false;
    }
  }

  Eigen::VectorXd dGdp(const Eigen::VectorXd& x, double p, int k) const {
    const double d = fdStep(p);
    double pp = p + d, pm = p - d;
    // One-sided at the edge of the physical range (e = 1, ...).
    if (!inRange(pp)) pp = p;
    if (!inRange(pm)) pm = p;
    const MapAt a = mapAt(pp, k), b = mapAt(pm, k);
    return ((*a.map)(x) - (*b.map)(x)) / (pp - pm);
  }

  // Newton on [G(y); t^T (y - y_pred)] = 0. nullopt on failure (reason in `why`).
  std::optional<Solved> correct(const Eigen::VectorXd& y_pred, const Eigen::VectorXd& t, int k,
                                std::string& why) const;
  void finish(Solved& s, const Eigen::VectorXd& t_ref, int k) const;
  ContinuationPoint makePoint(const Solved& s, int branch, int index, int k, double arclength,
                              ContinuationEvent e, std::string detail) const;
  bool emit(ContinuationBranch& b, ContinuationPoint p, ContinuationResult& r) const;
  void continueBranch(ContinuationBranch& branch, Solved start, ContinuationResult& result,
                      std::deque<std::pair<int, int>>& switches);
  struct ImpactGrazing;
  std::optional<ImpactGrazing> locateImpactGrazing(const std::vector<GrazeSample>& recent,
                                                   const Solved& last, int k) const;
  std::optional<Solved> shootAt(double p, const Eigen::VectorXd& x, int k,
                                const Eigen::VectorXd& t_ref) const;
  FreeOrbit freeOrbitAt(double p, const Eigen::VectorXd& guess, int k, int contact,
                        double shift) const;
  std::optional<ImpactGrazing> locateGrazingAsRoot(const Solved& last,
                                                   const std::vector<GrazeSample>& recent, int k,
                                                   std::string& why) const;
  std::optional<ImpactGrazing> locateNewImpactGrazing(const Solved& last, int k,
                                                      std::string& why) const;

  const core::SystemDescription& base_;
  const ContinuationOptions& o_;
  double lo_, hi_;
  mutable double fd_measure_ = 1.0;  // the grazing measure of the point a step starts from
};

std::optional<Solved> Continuer::correct(const Eigen::VectorXd& y_pred, const Eigen::VectorXd& t,
                                         int k, std::string& why) const {
  const Eigen::Index n = y_pred.size() - 1;
  Eigen::VectorXd y = y_pred;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  try {
    for (int it = 1; it <= o_.max_corrector_iterations; ++it) {
      const double p = y(n);
      if (!inRange(p)) {
        why = fmt::format("the corrector left the parameter's range (p = {:.10g})", p);
        return std::nullopt;
      }
      const MapAt m = mapAt(p, k);
      const core::FundamentalMatrixResult r = m.map->evaluate(y.head(n));
      if (!r.x1.allFinite() || !r.Phi.allFinite()) {
        why = "the map is not finite";
        return std::nullopt;
      }
      Eigen::MatrixXd A(n + 1, n + 1);
      A.topLeftCorner(n, n) = r.Phi - I;
      A.topRightCorner(n, 1) = dGdp(y.head(n), p, k);
      A.bottomRows(1) = t.transpose();
      Eigen::VectorXd rhs(n + 1);
      rhs.head(n) = -(r.x1 - y.head(n));
      rhs(n) = -t.dot(y - y_pred);
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
      if (!lu.isInvertible()) {
        why = "the bordered matrix [DP_k - I, dG/dp; t^T] is singular";
        return std::nullopt;
      }
      const Eigen::VectorXd dy = lu.solve(rhs);
      y += dy;
      if (!y.allFinite()) {
        why = "the corrector diverged";
        return std::nullopt;
      }
      if (dy.lpNorm<Eigen::Infinity>() <=
          o_.corrector_tolerance * std::max(1.0, y.lpNorm<Eigen::Infinity>())) {
        if (!inRange(y(n))) {
          why = fmt::format("the corrector left the parameter's range (p = {:.10g})", y(n));
          return std::nullopt;
        }
        Solved s;
        s.y = y;
        s.iterations = it;
        return s;
      }
    }
    why =
        fmt::format("the corrector did not converge in {} iterations", o_.max_corrector_iterations);
  } catch (const laws::NumericalError& e) {
    why = std::string("a run failed: ") + e.what();
  } catch (const laws::InputError& e) {
    why = std::string("the system is not usable there: ") + e.what();
  }
  return std::nullopt;
}

// The monodromy, dG/dp, tangent, orbit description and test functions at a converged point.
void Continuer::finish(Solved& s, const Eigen::VectorXd& t_ref, int k) const {
  const Eigen::Index n = s.y.size() - 1;
  const double p = s.y(n);
  const MapAt m = mapAt(p, k);
  const core::FundamentalMatrixResult r = m.map->evaluate(s.y.head(n));
  s.Phi = r.Phi;
  s.flags = r.flags;
  s.dGdp = dGdp(s.y.head(n), p, k);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd A(n + 1, n + 1);
  A.topLeftCorner(n, n) = s.Phi - I;
  A.topRightCorner(n, 1) = s.dGdp;
  A.bottomRows(1) = t_ref.transpose();
  Eigen::VectorXd e = Eigen::VectorXd::Zero(n + 1);
  e(n) = 1.0;
  s.tangent = Eigen::FullPivLU<Eigen::MatrixXd>(A).solve(e);
  s.tangent.normalize();
  if (s.tangent.dot(t_ref) < 0.0) s.tangent = -s.tangent;
  s.psi_lp = s.tangent(n);
  s.psi_pd = (s.Phi + I).fullPivLu().determinant();
  s.det_minus = (s.Phi - I).fullPivLu().determinant();
  s.orbit = PeriodicOrbit{};
  s.orbit.x0 = s.y.head(n);
  s.orbit.forcing_period = m.map->forcingPeriod();
  s.orbit.period_multiple = k;
  s.orbit.period = m.map->mapTime();
  s.orbit.monodromy = s.Phi;
  describeOrbit(*m.map, o_.orbit, s.orbit);
  s.orbit.multipliers = floquetMultipliers(s.Phi, o_.orbit.real_tolerance);
  s.orbit.stable = std::all_of(s.orbit.multipliers.begin(), s.orbit.multipliers.end(),
                               [](const auto& mu) { return mu.modulus < 1.0; });
  s.signature.clear();
  s.grazing = kInf;
  for (const auto& ev : s.orbit.events) {
    s.signature.emplace_back(ev.contact, static_cast<int>(ev.kind));
    if (ev.kind == core::EventKind::Impact && s.orbit.velocity_scale > 0.0 &&
        std::abs(ev.gamma_minus) / s.orbit.velocity_scale < s.grazing) {
      s.grazing = std::abs(ev.gamma_minus) / s.orbit.velocity_scale;
      s.grazing_is_impact = true;
      s.grazing_contact = ev.contact;
    }
  }
  for (Eigen::Index i = 0; i < s.orbit.min_flight_gap.size(); ++i)
    if (std::isfinite(s.orbit.min_flight_gap(i)) && s.orbit.gap_scale > 0.0 &&
        s.orbit.min_flight_gap(i) / s.orbit.gap_scale < s.grazing) {
      s.grazing = s.orbit.min_flight_gap(i) / s.orbit.gap_scale;
      s.grazing_is_impact = false;
      s.grazing_contact = static_cast<int>(i);
    }
  // Neimark-Sacker: prod_{i<j} (mu_i mu_j - 1) (real: the factors come in conjugate pairs).
  std::complex<double> ns = 1.0;
  const auto& mu = s.orbit.multipliers;
  for (std::size_t i = 0; i < mu.size(); ++i)
    for (std::size_t j = i + 1; j < mu.size(); ++j) ns *= mu[i].mu * mu[j].mu - 1.0;
  s.psi_ns = ns.real();
  s.norm = rmsNorm(s.orbit.samples, s.y.head(n));
}

ContinuationPoint Continuer::makePoint(const Solved& s, int branch, int index, int k,
                                       double arclength, ContinuationEvent e,
                                       std::string detail) const {
  const Eigen::Index n = s.y.size() - 1;
  ContinuationPoint pt;
  pt.branch = branch;
  pt.index = index;
  pt.parameter = s.y(n);
  pt.period_multiple = k;
  pt.x = s.y.head(n);
  pt.norm = s.norm;
  pt.stable = s.orbit.stable;
  pt.multipliers = s.orbit.multipliers;
  pt.event = e;
  pt.detail = std::move(detail);
  pt.arclength = arclength;
  pt.tangent = s.tangent;
  pt.impacts = 0;
  for (int c : s.orbit.impacts_per_contact) pt.impacts += c;
  pt.grazing_measure = s.grazing;
  pt.corrector_iterations = s.iterations;
  return pt;
}

bool Continuer::emit(ContinuationBranch& b, ContinuationPoint p, ContinuationResult& r) const {
  p.index = static_cast<int>(b.points.size());
  b.points.push_back(std::move(p));
  if (o_.on_point && !o_.on_point(b.points.back())) {
    r.interrupted = true;
    return false;
  }
  return true;
}

// The grazing point of an impacting branch located from its valid side: the orbits shot on the
// way (regular points of the branch) and the grazing orbit, extrapolated to measure 0.
struct Continuer::ImpactGrazing {
  std::vector<Solved> approach;
  Solved point;  // y and norm extrapolated; multipliers, events: the last orbit shot
  std::string detail;
};

// Newton shooting at fixed p (findPeriodicOrbit: the exact monodromy, so quadratic
// convergence to 1e-12 in the state) described as a branch point. Near an impact grazing the
// impact velocity is ill-conditioned in the state (an error eps of x moves it by ~eps / v), so
// the grazing is located from orbits converged this tightly, not from the corrector's points
// (|dy| <= corrector_tolerance with the central-difference column: their measures are seen
// scattered by ~1e-6 at m ~ 1e-5).
std::optional<Solved> Continuer::shootAt(double p, const Eigen::VectorXd& x, int k,
                                         const Eigen::VectorXd& t_ref) const {
  const Eigen::Index n = x.size();
  try {
    const MapAt m = mapAt(p, k);
    const PeriodicOrbit orbit = findPeriodicOrbit(*m.map, x, o_.orbit);
    Solved s;
    s.y.resize(n + 1);
    s.y << orbit.x0, p;
    s.iterations = static_cast<int>(orbit.history.size());
    fd_measure_ = 1.0;
    finish(s, t_ref, k);
    return s;
  } catch (const laws::NumericalError&) {
    return std::nullopt;
  } catch (const laws::InputError&) {
    return std::nullopt;
  }
}

// The grazing of an impacting branch from its valid side. The oldest and the newest of the
// branch's last points (`recent`) are shot again at their own p (shootAt: accurate measures m);
// then orbits are shot at the parameters the extrapolation in m through the shot ones predicts
// for m / 4, m / 16, ... (m the last shot's), down to kGrazingFloorFactor times
// grazing_velocity_tolerance (Newton's basin shrinks like m, the prediction error like m^3).
// Then (x, p) are extrapolated to m = 0 by the quadratic through the last three shot orbits:
// nodes in the ratio 1 : 4 : 16 keep its weights at 1.42, -0.44, 0.02 (no amplification of the
// shots' errors), and its truncation error is ~|p'''| m_1 m_2 m_3 / 6. The linear extrapolation
// through the last two differs from it by ~|p''| m_2 m_3 / 2, more than the quadratic's own
// error: that difference is the stated error estimate. nullopt if fewer than three orbits were
// shot or the grazing parameter lies outside the range.
std::optional<Continuer::ImpactGrazing> Continuer::locateImpactGrazing(
    const std::vector<GrazeSample>& recent, const Solved& last, int k) const {
  const Eigen::Index n = last.y.size() - 1;
  if (recent.size() < 2) return std::nullopt;
  ImpactGrazing g;
  std::vector<GrazeSample> s;
  Eigen::VectorXd t_prev = last.tangent;
  const double floor = kGrazingFloorFactor * o_.orbit.grazing_velocity_tolerance;
  // The first nodes: the oldest and the newest of the branch's recent points, shot again at
  // their own p (the branch's points are accurate in (x, p) but not in m: their measures
  // scatter); the predictions extrapolate the shot nodes only.
  auto usable = [&](const std::optional<Solved>& r) {
    return r && r->signature == last.signature && r->grazing_is_impact && r->differentiable();
  };
  auto add = [&](Solved r) {
    s.push_back({r.grazing, r.y, r.norm});
    t_prev = r.tangent;
    g.approach.push_back(std::move(r));
  };
  for (const GrazeSample* q : {&recent.front(), &recent.back()}) {
    auto r = shootAt(q->y(n), q->y.head(n), k, t_prev);
    if (usable(r) && (s.empty() || r->grazing < s.back().m)) add(std::move(*r));
  }
  if (s.size() < 2) return std::nullopt;
  auto predict = [&](double m) {
    return extrapolateInMeasure(s, std::min<std::size_t>(3, s.size()), m).first;
  };
  const double stop_at = floor / kGrazingMinReduction;
  double target = s.back().m * kGrazingApproachFactor;
  int failures = 0;
  while (failures < kGrazingMaxFailures && s.back().m > stop_at) {
    target = std::max(target, floor);
    const Eigen::VectorXd y = predict(target);
    auto r = inRange(y(n)) ? shootAt(y(n), y.head(n), k, t_prev) : std::nullopt;
    if (!usable(r) || !(r->grazing <= kGrazingMinReduction * s.back().m)) {
      target = 0.5 * (target + s.back().m);  // aim closer to the last orbit shot
      ++failures;
      continue;
    }
    add(std::move(*r));
    target = s.back().m * kGrazingApproachFactor;
  }
  if (s.size() == 2) {  // a node between the two (interpolated: an accurate prediction)
    const double m_mid = std::sqrt(s[0].m * s[1].m);
    const Eigen::VectorXd y = predict(m_mid);
    auto r = inRange(y(n)) ? shootAt(y(n), y.head(n), k, t_prev) : std::nullopt;
    if (usable(r) && r->grazing < s[0].m && r->grazing > s[1].m) {
      s.insert(s.begin() + 1, {r->grazing, r->y, r->norm});
      g.approach.insert(g.approach.begin() + 1, std::move(*r));
    }
  }
  if (s.size() < 3) return std::nullopt;
  const auto quad = extrapolateInMeasure(s, 3, 0.0);
  const auto lin = extrapolateInMeasure(s, 2, 0.0);
  const Eigen::VectorXd& y0 = quad.first;
  if (!inRange(y0(n)) || y0(n) > hi_ || y0(n) < lo_) return std::nullopt;
  // Not claimed as located when the error estimate exceeds kGrazingAcceptFactor
  // location_tolerance max(1, |p|) (nodes too close in m: the caller ends the branch at its last
  // point, as without this location).
  if (std::abs(y0(n) - lin.first(n)) >
      kGrazingAcceptFactor * o_.location_tolerance * std::max(1.0, std::abs(y0(n))))
    return std::nullopt;
  g.point = g.approach.back();
  const double m_last = g.point.grazing;
  g.point.y = y0;
  g.point.norm = quad.second;
  g.point.grazing = 0.0;
  g.detail = fmt::format(
      "grazing: an impact velocity reaches 0; (x, p) extrapolated to grazing measure 0 by the "
      "quadratic in the measure through the last three orbits shot on the impacting side "
      "(measures {:.3g}, {:.3g}, {:.3g}; the corrector cannot converge at the grazing orbit "
      "itself), estimated error |p_quadratic - p_linear| = {:.2g}; multipliers and events are "
      "those of the last orbit (measure {:.3g})",
      s[s.size() - 3].m, s[s.size() - 2].m, s.back().m, std::abs(y0(n) - lin.first(n)), m_last);
  return g;
}

// The orbit without contact i's impacts at p (FreeOrbit), shot from `guess`; throws RootFailure.
// With shift = 0 the contact is kept: the orbit is the branch's own (its impacts on contact i
// kept) and the minimum is its smallest interior flight minimum on contact i, the shooting's
// flight-grazing refusal off (a penetrating flight is still refused: its minimum is < 0).
FreeOrbit Continuer::freeOrbitAt(double p, const Eigen::VectorXd& guess, int k, int i,
                                 double shift) const {
  try {
    PeriodicOrbitOptions oo = o_.orbit;
    const bool kept = shift == 0.0;
    if (kept) {
      oo.grazing_gap_tolerance = std::numeric_limits<double>::min();
      // The shooting's penetration test reads the sampled flight minima (parabolas through grid
      // samples): finer samples keep their error (~h^3 times the gap's third derivative) below
      // the gaps resolved here.
      oo.samples_per_period = std::max(oo.samples_per_period, kRootSamplesPerPeriod);
    }
    core::SystemDescription d = withSystemParameter(o_.parameter, base_, p);
    d.master.reset();
    d.slave.reset();
    d.g_r(i) += shift;
    const core::LinearLagrangianSystem sys(std::move(d));
    PoincareMapOptions mo = o_.orbit.map;
    mo.period_multiple = k;
    const StroboscopicMap map(sys, mo);
    FreeOrbit f;
    f.orbit = findPeriodicOrbit(map, guess, oo);
    const auto iu = static_cast<std::size_t>(i);
    if (!kept && (f.orbit.impacts_per_contact[iu] != 0 || !(f.orbit.min_gap(i) > 0.0)))
      throw RootFailure{fmt::format("contact {} moved by {:.3g} is still reached", i, shift)};
    auto& S = f.orbit.samples;
    f.orbit.gap_scale = 0.0;
    for (auto& sample : S) {
      sample.g(i) -= shift;
      f.orbit.gap_scale = std::max(f.orbit.gap_scale, sample.g.cwiseAbs().maxCoeff());
    }
    // The smallest minimum: each local minimum of three grid samples estimated by the parabola
    // through them (two flights' minima can be ordered otherwise than their samples); without
    // the contact any sample counts (the minimum may lie at the period's ends).
    std::size_t best = S.size();
    double best_value = kInf;
    for (std::size_t j = 0; j < S.size(); ++j) {
      const bool interior = j > 0 && j + 1 < S.size() && S[j - 1].kind == 0 && S[j].kind == 0 &&
                            S[j + 1].kind == 0 && S[j].g(i) < S[j - 1].g(i) &&
                            S[j].g(i) <= S[j + 1].g(i);
      if (!kept && !interior) {
        if (S[j].g(i) < best_value) {
          best = j;
          best_value = S[j].g(i);
        }
        continue;
      }
      if (!interior) continue;
      const double a = S[j - 1].g(i), b = S[j].g(i), c = S[j + 1].g(i), curv = a - 2.0 * b + c;
      const double value = curv > 0.0 ? b - 0.125 * (a - c) * (a - c) / curv : b;
      if (value < best_value) {
        best = j;
        best_value = value;
      }
    }
    if (best == S.size())
      throw RootFailure{fmt::format("contact {} has no flight minimum at p = {:.12g}", i, p)};
    // The minimum: the secant on gamma_i(t) = 0 from the smallest sample, each gamma_i(t) from a
    // run of the master from x0 to t (wrapped into (0, kT]: the orbit is periodic).
    const double kT = map.mapTime();
    const int dofs = sys.dofs();
    core::SimulationOptions so = mo.tangent.simulation;
    const Eigen::VectorXd& x0 = f.orbit.x0;
    auto wrap = [kT](double t) {
      t = std::fmod(t, kT);
      return t <= 0.0 ? t + kT : t;
    };
    auto gapAndRate = [&](double t, double& gap) {
      const double tw = wrap(t);
      so.dt_output = tw;
      const core::SimulationResult r =
          core::simulateMaster(sys, core::InitialState{x0.head(dofs), x0.tail(dofs)}, tw, so);
      gap = sys.gap(r.final_state.q_m, tw)(i) - shift;
      return sys.constraintVelocity(r.final_state.u_m, tw)(i);
    };
    double g0 = 0.0, g1 = 0.0;
    double t0 = S[best].t, t1 = t0 + 0.25 * map.forcingPeriod() / o_.orbit.samples_per_period;
    double r0 = gapAndRate(t0, g0), r1 = gapAndRate(t1, g1);
    bool converged = false;
    for (int it = 0; it < kMinimumIterations && r1 != r0; ++it) {
      const double t2 = t1 - r1 * (t1 - t0) / (r1 - r0);
      t0 = t1;
      r0 = r1;
      g0 = g1;
      t1 = t2;
      r1 = gapAndRate(t1, g1);
      if (std::abs(t1 - t0) <= kMinimumTimeTolerance * kT || r1 == 0.0) {
        converged = true;
        break;
      }
    }
    if (!converged || !std::isfinite(g1) || g1 > S[best].g(i) + 1e-9 * f.orbit.gap_scale)
      throw RootFailure{fmt::format("the minimum of contact {}'s gap was not refined", i)};
    f.gap = g1;
    f.t = wrap(t1);
    if (!kept) {
      f.orbit.min_gap(i) = f.gap;
      f.orbit.min_gap_time(i) = f.t;
    }
    f.orbit.min_flight_gap(i) = f.gap;
    return f;
  } catch (const laws::NumericalError& e) {
    throw RootFailure{fmt::format("the orbit without contact {}: {}", i, e.what())};
  } catch (const laws::InputError& e) {
    throw RootFailure{fmt::format("the system is not usable at p = {:.12g}: {}", p, e.what())};
  }
}

// The grazing of contact i (an impact velocity or a flight's minimum gap reaching 0) located as
// a regular root: the orbit with contact i's impact removed (FreeOrbit: for a contact with one
// impact per period, or none, the contact moved out of reach) is smooth in p through the
// grazing, and its minimum gap on contact i, G(p), is a smooth function with a simple root at
// the grazing orbit (the grazing orbit is the limit of both the impacting and the free orbits).
// The root is bracketed from the branch's last point along the branch's direction (secant steps
// with overshoot) and found by TOMS 748 to |dp| <= location_tolerance; the endpoint on the
// branch's side is the graze point (so never a penetrating orbit). From the impacting side the
// result is checked: the branch's orbits are where G < 0 (the free orbit penetrates there), and
// the impact velocity of the impacting orbits shot at the last and an earlier point of the
// branch extrapolates linearly to 0 near the root (kSideAgreement). nullopt (reason in `why`)
// when the contact's events are not one impact or none, the root is not in range, an
// evaluation fails or the sides disagree.
std::optional<Continuer::ImpactGrazing> Continuer::locateGrazingAsRoot(
    const Solved& last, const std::vector<GrazeSample>& recent, int k, std::string& why) const {
  const Eigen::Index n = last.y.size() - 1;
  const int i = last.grazing_contact;
  if (i < 0) return std::nullopt;
  const bool impact = last.grazing_is_impact;
  int impacts = 0, others = 0;
  Signature expected;
  for (const auto& ev : last.orbit.events) {
    if (ev.contact != i)
      expected.emplace_back(ev.contact, static_cast<int>(ev.kind));
    else if (ev.kind == core::EventKind::Impact)
      ++impacts;
    else
      ++others;
  }
  if (!impact && impacts > 0 && others == 0) return locateNewImpactGrazing(last, k, why);
  if (others > 0 || impacts != (impact ? 1 : 0)) {
    why =
        fmt::format("contact {} has {} impacts and {} other events per period", i, impacts, others);
    return std::nullopt;
  }
  const double shift = kFreeShiftFactor * std::max(1.0, last.orbit.gap_scale);
  std::vector<std::pair<double, FreeOrbit>> evals;
  auto G = [&](double p) {
    Eigen::VectorXd x = last.y.head(n);
    double dist = std::abs(p - last.y(n));
    for (const auto& e : evals)
      if (std::abs(e.first - p) < dist) {
        dist = std::abs(e.first - p);
        x = e.second.orbit.x0;
      }
    FreeOrbit f = freeOrbitAt(p, x, k, i, shift);
    Signature sig;
    for (const auto& ev : f.orbit.events) sig.emplace_back(ev.contact, static_cast<int>(ev.kind));
    if (sig != expected)
      throw RootFailure{fmt::format(
          "the orbit without contact {} at p = {:.12g} has another event sequence", i, p)};
    const double g = f.gap;
    evals.emplace_back(p, std::move(f));
    return g;
  };
  const double dir = last.tangent(n) >= 0.0 ? 1.0 : -1.0;
  try {
    double pa = last.y(n), ga = G(pa);
    // The branch's side: impacting orbits where the free orbit penetrates (G < 0), free orbits
    // where it does not.
    if ((impact && !(ga < 0.0)) || (!impact && !(ga > 0.0))) {
      why = fmt::format(
          "the orbit without contact {}'s impact has the minimum gap {:.3g} at the branch's last "
          "point (an impacting branch needs < 0, a free one > 0)",
          i, ga);
      return std::nullopt;
    }
    const double side = ga;  // the sign of the branch's side
    const double bound = dir > 0.0 ? hi_ : lo_;
    double pb = pa + dir * 1e-6 * std::max(1.0, std::abs(pa)), gb = 0.0;
    bool bracketed = false;
    for (int it = 0; it < kBracketSteps; ++it) {
      if ((pb - bound) * dir > 0.0) pb = bound;
      gb = G(pb);
      if ((gb > 0.0) != (side > 0.0) || gb == 0.0) {
        bracketed = true;
        break;
      }
      if (pb == bound) break;
      // The secant's root, overshot by half, at most 10 times the last step; else double it.
      const double ps = pb - gb * (pb - pa) / (gb - ga);
      double next = pb + dir * 2.0 * std::abs(pb - pa);
      if (std::isfinite(ps) && (ps - pb) * dir > 0.0)
        next = pb + dir * std::min(1.5 * std::abs(ps - pb), 10.0 * std::abs(pb - pa));
      pa = pb;
      ga = gb;
      pb = next;
    }
    if (!bracketed) {
      why = fmt::format("no root of contact {}'s minimum gap before p = {:.12g}", i, pb);
      return std::nullopt;
    }
    double lo = std::min(pa, pb), hi = std::max(pa, pb);
    double glo = lo == pa ? ga : gb, ghi = lo == pa ? gb : ga;
    if (gb != 0.0) {
      boost::uintmax_t iterations = static_cast<boost::uintmax_t>(o_.max_location_iterations);
      const double tol = o_.location_tolerance;
      const auto r = boost::math::tools::toms748_solve(
          G, lo, hi, glo, ghi, [tol](double a, double b) { return std::abs(b - a) <= tol; },
          iterations);
      lo = r.first;
      hi = r.second;
    }
    // The endpoint on the branch's side (or an exact root).
    const FreeOrbit* at = nullptr;
    double pg = 0.0;
    for (const auto& e : evals)
      if ((e.first == lo || e.first == hi) &&
          (e.second.gap == 0.0 || (e.second.gap > 0.0) == (side > 0.0)) &&
          (!at || std::abs(e.second.gap) < std::abs(at->gap))) {
        at = &e.second;
        pg = e.first;
      }
    if (!at || hi - lo > o_.location_tolerance) {
      why = fmt::format("contact {}'s minimum gap not located in [{:.12g}, {:.12g}]", i, lo, hi);
      return std::nullopt;
    }
    if (!inRange(pg) || pg > hi_ || pg < lo_) return std::nullopt;
    ImpactGrazing g;
    // From the impacting side: the impact velocity of orbits shot at the branch's last point and
    // an earlier one extrapolates to 0 at the root.
    std::string sides = "";
    if (impact) {
      std::optional<Solved> s1 = shootAt(last.y(n), last.y.head(n), k, last.tangent);
      std::optional<Solved> s0;
      if (!recent.empty() && recent.front().y(n) != last.y(n))
        s0 = shootAt(recent.front().y(n), recent.front().y.head(n), k, last.tangent);
      auto usable = [&](const std::optional<Solved>& r) {
        return r && r->signature == last.signature && r->grazing_is_impact &&
               r->grazing_contact == i;
      };
      if (usable(s0) && usable(s1) && s0->grazing != s1->grazing) {
        const double p0 = s0->y(n), p1 = s1->y(n);
        const double p_lin = p1 - s1->grazing * (p1 - p0) / (s1->grazing - s0->grazing);
        const double allowed = kSideAgreement * std::abs(p1 - pg) + kGrazingAcceptFactor *
                                                                        o_.location_tolerance *
                                                                        std::max(1.0, std::abs(pg));
        sides = fmt::format(
            "; from the impacting side the impact velocity (measures {:.3g} at p = {:.12g}, "
            "{:.3g} at p = {:.12g}) extrapolates linearly to 0 at p = {:.12g} ({:.2g} from the "
            "root)",
            s0->grazing, p0, s1->grazing, p1, p_lin, std::abs(p_lin - pg));
        if (!(std::abs(p_lin - pg) <= allowed)) {
          why = "the sides disagree" + sides;
          return std::nullopt;
        }
      } else {
        sides =
            "; the impacting side's velocity extrapolation could not be made (shooting "
            "failed there)";
      }
    }
    Solved& s = g.point;
    s = last;
    s.y << at->orbit.x0, pg;
    s.Phi = at->orbit.monodromy;
    s.flags = core::kTangentDifferentiable;
    s.orbit = at->orbit;
    if (impact) s.orbit.impacts_per_contact[static_cast<std::size_t>(i)] = 1;
    s.grazing = s.orbit.gap_scale > 0.0 ? std::abs(at->gap) / s.orbit.gap_scale : 0.0;
    s.grazing_contact = i;
    s.grazing_is_impact = impact;
    s.norm = rmsNorm(s.orbit.samples, at->orbit.x0);
    s.iterations = static_cast<int>(at->orbit.history.size());
    g.detail = fmt::format(
        "grazing: contact {}'s {} reaches 0 at t = {:.10g} of the period; located as a regular "
        "root: the orbit without contact {}'s impacts (its stop moved out of reach, smooth in p "
        "through the grazing) has its minimum gap on contact {} equal to 0 there (TOMS 748, "
        "|dp| <= {:.1g}; gap {:.2g} at the point, on the branch's side){}; multipliers: {}",
        i, impact ? "impact velocity" : "flight's minimum gap", at->t, i, i, o_.location_tolerance,
        at->gap, sides,
        impact ? "those of the orbit without the grazing impact (the free side's limit; on the "
                 "impacting side the monodromy grows like 1 / impact velocity)"
               : "the free orbit's");
    return g;
  } catch (const RootFailure& e) {
    why = e.why;
  } catch (const std::exception& e) {  // Boost.Math's evaluation errors
    why = std::string("the root finder failed: ") + e.what();
  }
  return std::nullopt;
}

// A new impact appearing on a contact that already impacts (a flight of contact i, between its
// impacts, reaching the stop): the orbit without the new impact is the branch's own, smooth in p
// up to the grazing, but past it the run sees the new impact, so its flight minimum G(p) can be
// evaluated on the branch's side only. A one-sided root search: secant steps from the last two
// orbits of the branch's sequence (G > 0), alternately overshooting and undershooting the secant's
// root by 5 % of its distance (at least location_tolerance / 2), each candidate shot from the
// nearest such orbit; a candidate whose orbit has another event sequence, a penetrating flight or
// fails is beyond the grazing and bounds it. Located when the last orbit of the branch's sequence
// and the nearest point beyond are at most location_tolerance apart; the graze point is that
// orbit (the branch's side).
std::optional<Continuer::ImpactGrazing> Continuer::locateNewImpactGrazing(const Solved& last, int k,
                                                                          std::string& why) const {
  const Eigen::Index n = last.y.size() - 1;
  const int i = last.grazing_contact;
  const double dir = last.tangent(n) >= 0.0 ? 1.0 : -1.0;
  const double bound = dir > 0.0 ? hi_ : lo_;
  const double tol = o_.location_tolerance;
  std::vector<std::pair<double, FreeOrbit>> good;
  auto shoot = [&](double p, const Eigen::VectorXd& guess) -> std::optional<FreeOrbit> {
    try {
      FreeOrbit f = freeOrbitAt(p, guess, k, i, 0.0);
      Signature sig;
      for (const auto& ev : f.orbit.events) sig.emplace_back(ev.contact, static_cast<int>(ev.kind));
      if (sig == last.signature && f.gap > 0.0) return f;
    } catch (const RootFailure&) {
    }
    return std::nullopt;
  };
  auto first = shoot(last.y(n), last.y.head(n));
  if (!first) {
    why = fmt::format(
        "the branch's last orbit (a new impact of contact {}) could not be shot again", i);
    return std::nullopt;
  }
  good.emplace_back(last.y(n), std::move(*first));
  double beyond = std::numeric_limits<double>::quiet_NaN();
  bool overshoot = true;
  for (int it = 0; it < o_.max_location_iterations; ++it) {
    const double p1 = good.back().first, g1 = good.back().second.gap;
    if (std::isfinite(beyond) && std::abs(beyond - p1) <= tol) break;
    double c = p1 + dir * 1e-6 * std::max(1.0, std::abs(p1));
    if (good.size() >= 2) {
      const double p0 = good[good.size() - 2].first, g0 = good[good.size() - 2].second.gap;
      const double root = p1 - g1 * (p1 - p0) / (g1 - g0);
      if (std::isfinite(root) && (root - p1) * dir > 0.0) {
        const double d = std::max(0.5 * tol, 0.05 * std::abs(root - p1));
        c = root + (overshoot ? dir : -dir) * d;
      } else {
        c = p1 + dir * 2.0 * std::abs(p1 - p0);
      }
    }
    if (std::isfinite(beyond) && !((c - p1) * dir > 0.0 && (beyond - c) * dir > 0.0))
      c = 0.5 * (p1 + beyond);
    if ((c - bound) * dir > 0.0) c = bound;
    if (c == p1) break;
    if (auto f = shoot(c, good.back().second.orbit.x0)) {
      good.emplace_back(c, std::move(*f));
      overshoot = true;
    } else {
      beyond = c;
      overshoot = false;
    }
  }
  const double pg = good.back().first;
  if (!std::isfinite(beyond) || std::abs(beyond - pg) > tol) {
    why = fmt::format(
        "the new impact of contact {} not located (last orbit without it at p = {:.12g}, flight "
        "gap {:.3g}{})",
        i, pg, good.back().second.gap,
        std::isfinite(beyond) ? fmt::format(", beyond at p = {:.12g}", beyond) : std::string());
    return std::nullopt;
  }
  const FreeOrbit& at = good.back().second;
  ImpactGrazing g;
  Solved& s = g.point;
  s = last;
  s.y << at.orbit.x0, pg;
  s.Phi = at.orbit.monodromy;
  s.flags = core::kTangentDifferentiable;
  s.orbit = at.orbit;
  s.grazing = s.orbit.gap_scale > 0.0 ? at.gap / s.orbit.gap_scale : 0.0;
  s.grazing_contact = i;
  s.grazing_is_impact = false;
  s.norm = rmsNorm(s.orbit.samples, at.orbit.x0);
  s.iterations = static_cast<int>(at.orbit.history.size());
  g.detail = fmt::format(
      "grazing: a flight of contact {} (with {} impacts per period) reaches the stop at t "
      "= {:.10g} of the period: a new impact appears; located from the branch's side as the "
      "root of the flight's minimum gap (one-sided secant steps, {} orbits shot: |dp| <= {:.1g} "
      "to the nearest p with the new impact or no orbit of the branch's sequence, {:.12g}; "
      "flight gap {:.3g} at the point); multipliers: the branch's orbit there",
      i, s.orbit.impacts_per_contact[static_cast<std::size_t>(i)], at.t, good.size(), tol, beyond,
      at.gap);
  return g;
}

// A located special point inside one step.
struct Located {
  double s = 0.0;
  ContinuationEvent event = ContinuationEvent::None;
  Solved point;
  std::string detail;
};

void Continuer::continueBranch(ContinuationBranch& branch, Solved cur, ContinuationResult& result,
                               std::deque<std::pair<int, int>>& switches) {
  const int k = branch.period_multiple;
  const Eigen::Index n = cur.y.size() - 1;
  double h = o_.initial_step, arclength = 0.0;
  int regular = 1;
  auto stop = [&](const Solved& s, ContinuationEvent e, std::string detail, std::string reason) {
    branch.stop_reason = std::move(reason);
    (void)emit(branch, makePoint(s, branch.id, 0, k, arclength, e, std::move(detail)), result);
  };
  // The last eight orbits of the branch with cur's event sequence and an impact's grazing
  // measure (for locateImpactGrazing).
  std::vector<GrazeSample> recent;
  Signature recent_signature;
  auto remember = [&](const Solved& s) {
    const bool usable = s.grazing_is_impact && std::isfinite(s.grazing) && s.grazing > 0.0;
    if (!usable || recent.empty() || s.signature != recent_signature) recent.clear();
    if (usable) {
      recent.push_back({s.grazing, s.y, s.norm});
      recent_signature = s.signature;
    }
    if (recent.size() > 8) recent.erase(recent.begin());
  };
  // Ends the branch at an impact grazing located from the valid side (the approach orbits are
  // regular points); false if it could not be located (the caller falls back).
  auto stopAtImpactGrazing = [&](const Solved& last) {
    auto g = locateImpactGrazing(recent, last, k);
    if (!g) return false;
    Eigen::VectorXd y_prev = last.y;
    for (auto& a : g->approach) {
      arclength += (a.y - y_prev).norm();
      y_prev = a.y;
      if (!emit(branch, makePoint(a, branch.id, 0, k, arclength, ContinuationEvent::None, ""),
                result))
        return true;
    }
    arclength += (g->point.y - y_prev).norm();
    stop(g->point, ContinuationEvent::Grazing, g->detail,
         fmt::format("grazing at p = {:.12g} (an impact velocity reaches 0)", g->point.y(n)));
    return true;
  };
  // Ends the branch at a grazing located as a regular root (locateGrazingAsRoot), else, for an
  // impact, from the impacting side (stopAtImpactGrazing); false if neither could (why the root
  // could not in root_why).
  std::string root_why;
  auto stopAtGrazing = [&](const Solved& last) {
    root_why.clear();
    if (auto g = locateGrazingAsRoot(last, recent, k, root_why)) {
      arclength += (g->point.y - last.y).norm();
      stop(g->point, ContinuationEvent::Grazing, g->detail,
           fmt::format("grazing at p = {:.12g} (contact {}'s {} reaches 0)", g->point.y(n),
                       g->point.grazing_contact,
                       g->point.grazing_is_impact ? "impact velocity" : "minimum gap"));
      return true;
    }
    return last.grazing_is_impact && stopAtImpactGrazing(last);
  };
  auto rootNote = [&] {
    return root_why.empty() ? std::string() : "; not located as a regular root: " + root_why;
  };
  remember(cur);
  if (!emit(branch, makePoint(cur, branch.id, 0, k, 0.0, ContinuationEvent::Start, "start"),
            result))
    return;
  while (true) {
    if (regular >= o_.max_points) {
      const std::string reason = fmt::format("max_points ({}) reached", o_.max_points);
      stop(cur, ContinuationEvent::End, reason, reason);
      return;
    }
    const Eigen::VectorXd t = cur.tangent;
    fd_measure_ = cur.grazing;
    std::string why;
    std::optional<Solved> next = correct(cur.y + h * t, t, k, why);
    if (next) {
      finish(*next, t, k);
      const double dist = (next->y - cur.y).norm();
      if (dist > 2.0 * h)
        why = fmt::format("the corrected point is {:.3g} from the last (step {:.3g})", dist, h);
      else if (next->tangent.dot(t) < o_.min_tangent_cosine)
        why = fmt::format("the tangent turned by {:.3g} rad", std::acos(next->tangent.dot(t)));
      else if (next->grazing < 0.0)
        why = fmt::format(
            "the orbit penetrates a stop (a flight's minimum gap {:.3g} of the gap scale below 0: "
            "an impact the run did not see)",
            -next->grazing);
      else if (!next->differentiable() && !(next->flags & core::kTangentGrazing))
        why = "the map is not differentiable there (" + core::tangentFlagNames(next->flags) + ")";
      if (!why.empty()) next.reset();
    }
    if (!next) {
      h *= o_.shrink;
      if (h < o_.min_step) {
        if (cur.grazing <= o_.grazing_measure_stop) {
          if (stopAtGrazing(cur)) return;
          // Near grazing the map's derivatives grow like 1 / (impact velocity): the corrector
          // cannot reach the grazing orbit itself. The branch ends here as a grazing point; the
          // grazing parameter is estimated by the linear extrapolation of the measure.
          std::string est;
          if (branch.points.size() >= 2) {
            const auto& prev = branch.points[branch.points.size() - 2];
            const double dm = cur.grazing - prev.grazing_measure;
            if (dm < 0.0 && std::isfinite(prev.grazing_measure))
              est = fmt::format("; the measure extrapolates linearly to 0 at p = {:.12g}",
                                cur.y(n) - cur.grazing * (cur.y(n) - prev.parameter) / dm);
          }
          const std::string detail = fmt::format(
              "grazing: the corrector cannot continue past p = {:.12g}, where the grazing "
              "measure is {:.3g} <= grazing_measure_stop ({}){}{}",
              cur.y(n), cur.grazing, why, est, rootNote());
          stop(cur, ContinuationEvent::Grazing, detail,
               fmt::format("grazing at p = {:.12g} (measure {:.3g})", cur.y(n), cur.grazing));
          return;
        }
        // The end row repeats the last point with the reason.
        stop(cur, ContinuationEvent::End, why,
             fmt::format("the step fell below min_step = {:.3g} at p = {:.12g}: {}", o_.min_step,
                         cur.y(n), why));
        return;
      }
      continue;
    }
    const double step_s = t.dot(next->y - cur.y);
    // A trial point at arclength s of this step (corrector on t^T (y - y_j) = s).
    auto trial = [&](double s) -> std::optional<Solved> {
      std::string w;
      auto r = correct(cur.y + s * t, t, k, w);
      if (r) finish(*r, t, k);
      return r;
    };
    std::vector<Located> found;
    // Event-sequence changes first: a changed event sequence or a grazing flag.
    const bool changes = next->signature != cur.signature || (next->flags & core::kTangentGrazing);
    double s_end = step_s;
    std::optional<Solved> end_point;
    // At simultaneous impacts the branch goes on from the first orbit of the new sequence.
    std::optional<std::pair<double, Solved>> resume;
    if (changes) {
      double a = 0.0, b = step_s;
      Solved best = cur;
      std::optional<Solved> after;  // the orbit of the new sequence nearest the change
      double s_after = step_s;
      for (int it = 0; it < o_.max_location_iterations && b - a > o_.location_tolerance; ++it) {
        const double mid = 0.5 * (a + b);
        fd_measure_ = best.grazing;
        auto m = trial(mid);
        if (m && m->signature == cur.signature && !(m->flags & core::kTangentGrazing)) {
          a = mid;
          best = std::move(*m);
        } else {
          b = mid;
          if (m && m->differentiable()) {
            after = std::move(m);
            s_after = mid;
          }
        }
      }
      s_end = a;
      end_point = best;
      // A grazing has an event (impact or flight minimum) of measure ~0 at the change, or a
      // grazing flag; otherwise the sequence changes without grazing: two impacts of different
      // contacts that swap order are simultaneous there (SI); anything else is an event-
      // sequence change (seq).
      const bool grazing = (next->flags & core::kTangentGrazing) ||
                           best.grazing <= o_.grazing_measure_stop ||
                           (after && after->grazing <= o_.grazing_measure_stop);
      const int swap = after ? swappedPair(best.signature, after->signature) : -1;
      if (grazing) {
        found.push_back(
            {a, ContinuationEvent::Grazing, best,
             fmt::format(
                 "the event sequence changes ({} -> {} events, flags {}) between s = {:.3g} "
                 "and {:.3g} of the step; grazing measure {:.3g} at the last orbit of the "
                 "same sequence",
                 cur.signature.size(), next->signature.size(), core::tangentFlagNames(next->flags),
                 a, b, best.grazing)});
      } else if (swap >= 0) {
        const auto& e0 = best.orbit.events[static_cast<std::size_t>(swap)];
        const auto& e1 = best.orbit.events[static_cast<std::size_t>(swap) + 1];
        found.push_back(
            {a, ContinuationEvent::SimultaneousImpacts, best,
             fmt::format(
                 "simultaneous impacts, not a grazing: the impacts of contacts {} and {} at t = "
                 "{:.10g} of the period ({:.2g} s apart, velocities {:.3g} and {:.3g}) swap "
                 "order between s = {:.3g} and {:.3g} of the step (grazing measure {:.3g}); the "
                 "map is continuous there but its derivative jumps (the saltation matrices' "
                 "products in the two orders differ): largest |mu| {:.6g} before, {:.6g} after "
                 "({} -> {}); the branch goes on",
                 e0.contact, e1.contact, e0.t, e1.t - e0.t, e0.gamma_minus, e1.gamma_minus, a,
                 s_after, best.grazing, best.orbit.multipliers.front().modulus,
                 after->orbit.multipliers.front().modulus,
                 best.orbit.stable ? "stable" : "unstable",
                 after->orbit.stable ? "stable" : "unstable")});
        resume.emplace(s_after, std::move(*after));
      } else {
        found.push_back(
            {a, ContinuationEvent::SequenceChange, best,
             fmt::format("the event sequence changes without grazing ({} -> {} events, flags "
                         "{}) between s = {:.3g} and {:.3g} of the step; grazing measure {:.3g} "
                         "at the last orbit of the same sequence",
                         cur.signature.size(), next->signature.size(),
                         core::tangentFlagNames(next->flags), a, b, best.grazing)});
      }
    }
    // The parameter bound.
    const double p_new = end_point ? end_point->y(n) : next->y(n);
    const bool beyond = p_new > hi_ || p_new < lo_;
    Solved& far = end_point ? *end_point : *next;
    // Smooth test functions on [0, s_end].
    struct Test {
      ContinuationEvent e;
      double (*psi)(const Solved&);
    };
    const Test tests[] = {
        {ContinuationEvent::PeriodDoubling, [](const Solved& s) { return s.psi_pd; }},
        {ContinuationEvent::Fold, [](const Solved& s) { return s.psi_lp; }},
        {ContinuationEvent::NeimarkSacker, [](const Solved& s) { return s.psi_ns; }},
    };
    const double bound = p_new > hi_ ? hi_ : lo_;
    auto locate = [&](auto psi, ContinuationEvent e) {
      double a = 0.0, b = s_end, fa = psi(cur), fb = psi(far);
      Solved best = far;
      int side = 0;
      bool ok = false;
      for (int it = 0; it < o_.max_location_iterations; ++it) {
        double s = (a * fb - b * fa) / (fb - fa);
        if (!(s > a && s < b)) s = 0.5 * (a + b);
        auto m = trial(s);
        if (!m) {  // fall back to bisection
          s = 0.5 * (a + b);
          m = trial(s);
          if (!m) break;
        }
        const double f = psi(*m);
        best = std::move(*m);
        if (f == 0.0 || b - a <= o_.location_tolerance) {
          ok = true;
          break;
        }
        if ((f > 0.0) == (fa > 0.0)) {
          a = s;
          fa = f;
          if (side == -1) fb *= 0.5;
          side = -1;
        } else {
          b = s;
          fb = f;
          if (side == 1) fa *= 0.5;
          side = 1;
        }
        if (b - a <= o_.location_tolerance) {
          ok = true;
          break;
        }
      }
      const double s_loc = t.dot(best.y - cur.y);
      std::string detail;
      switch (e) {
        case ContinuationEvent::PeriodDoubling:
          detail = "a real multiplier through -1 (det(DP_k + I) changes sign)";
          break;
        case ContinuationEvent::Fold:
          detail = fmt::format(
              "the branch turns (dp/ds changes sign); det(DP_k - I) {} sign in the step",
              (cur.det_minus > 0.0) != (far.det_minus > 0.0) ? "changes" : "keeps");
          break;
        case ContinuationEvent::NeimarkSacker:
          detail = "a complex pair through |mu| = 1 (prod (mu_i mu_j - 1) changes sign)";
          break;
        default:
          detail = "the parameter bound";
      }
      detail += ok ? fmt::format("; located to |ds| <= {:.1g}", o_.location_tolerance)
                   : "; NOT located to location_tolerance (a corrector failed or the iterations "
                     "ran out)";
      return Located{s_loc, e, std::move(best), std::move(detail)};
    };
    for (const auto& test : tests) {
      const double f0 = test.psi(cur), f1 = test.psi(far);
      if (!((f0 > 0.0 && f1 < 0.0) || (f0 < 0.0 && f1 > 0.0))) continue;
      Located l = locate(test.psi, test.e);
      if (test.e == ContinuationEvent::NeimarkSacker) {
        // Only a complex pair on the unit circle: not a neutral saddle.
        bool complex_pair = false;
        for (const auto& mu : l.point.orbit.multipliers)
          if (!mu.real && std::abs(mu.modulus - 1.0) < kNeimarkSackerModulusTolerance)
            complex_pair = true;
        if (!complex_pair) continue;
      }
      if (beyond && (l.point.y(n) > hi_ || l.point.y(n) < lo_)) continue;
      found.push_back(std::move(l));
    }
    std::optional<Located> at_bound;
    if (beyond) {
      auto psi = [bound, n](const Solved& s) { return s.y(n) - bound; };
      at_bound = locate(psi, ContinuationEvent::End);
      at_bound->detail = fmt::format("the parameter bound p = {:.12g}", bound);
    }
    std::sort(found.begin(), found.end(),
              [](const Located& a, const Located& b) { return a.s < b.s; });
    // Emit the special points inside the step (before the bound), then the step's end.
    bool resumed = false;
    for (auto& l : found) {
      if (at_bound && l.s > at_bound->s) continue;
      if (l.event == ContinuationEvent::Grazing && l.point.signature == cur.signature) {
        // The sequence changes within the step: the last orbit of the old sequence is still
        // O(location_tolerance) from grazing; locate the grazing itself from it.
        remember(l.point);
        arclength += l.s;
        if (stopAtGrazing(l.point)) return;
        arclength -= l.s;
        l.detail += rootNote();
      }
      const double al = arclength + l.s;
      ContinuationPoint pt = makePoint(l.point, branch.id, 0, k, al, l.event, l.detail);
      if (!emit(branch, pt, result)) return;
      if (l.event == ContinuationEvent::Grazing) {
        branch.stop_reason = fmt::format("grazing at p = {:.12g}", l.point.y(n));
        return;
      }
      if (l.event == ContinuationEvent::SequenceChange) {
        branch.stop_reason =
            fmt::format("the event sequence changes (not a grazing) at p = {:.12g}", l.point.y(n));
        return;
      }
      if (l.event == ContinuationEvent::SimultaneousImpacts && !at_bound) {
        // The new sequence's piece from its first orbit (the rest of the step is dropped).
        arclength += resume->first;
        cur = std::move(resume->second);
        remember(cur);
        ++regular;
        if (!emit(branch, makePoint(cur, branch.id, 0, k, arclength, ContinuationEvent::None, ""),
                  result))
          return;
        resumed = true;
        break;
      }
      if (l.event == ContinuationEvent::PeriodDoubling && o_.switch_branches)
        switches.emplace_back(branch.id, branch.points.back().index);
    }
    if (resumed) continue;
    if (at_bound) {
      arclength += at_bound->s;
      stop(at_bound->point, ContinuationEvent::End, at_bound->detail,
           fmt::format("reached the bound p = {:.12g}", bound));
      return;
    }
    arclength += step_s;
    cur = std::move(*next);
    remember(cur);
    ++regular;
    if (!emit(branch, makePoint(cur, branch.id, 0, k, arclength, ContinuationEvent::None, ""),
              result))
      return;
    if (cur.iterations <= o_.fast_iterations) h = std::min(h * o_.growth, o_.max_step);
  }
}

ContinuationResult Continuer::run(const Eigen::VectorXd& guess) {
  ContinuationResult result;
  const int k0 = o_.orbit.map.period_multiple;
  const MapAt m0 = mapAt(o_.from, k0);
  const PeriodicOrbit first = findPeriodicOrbit(*m0.map, guess, o_.orbit);
  const Eigen::Index n = first.x0.size();
  Solved start;
  start.y.resize(n + 1);
  start.y << first.x0, o_.from;
  Eigen::VectorXd t_ref = Eigen::VectorXd::Zero(n + 1);
  t_ref(n) = o_.to >= o_.from ? 1.0 : -1.0;
  finish(start, t_ref, k0);
  std::deque<std::pair<int, int>> switches;
  ContinuationBranch b0;
  b0.id = 0;
  b0.period_multiple = k0;
  result.branches.push_back(std::move(b0));
  continueBranch(result.branches.back(), std::move(start), result, switches);
  while (!result.interrupted && !switches.empty()) {
    const auto [parent_id, point_index] = switches.front();
    switches.pop_front();
    const ContinuationPoint pd = result.branches[static_cast<std::size_t>(parent_id)]
                                     .points[static_cast<std::size_t>(point_index)];
    const int k = 2 * pd.period_multiple;
    if (k > o_.max_period_multiple || static_cast<int>(result.branches.size()) >= o_.max_branches)
      continue;
    ContinuationBranch b;
    b.id = static_cast<int>(result.branches.size());
    b.period_multiple = k;
    b.parent = parent_id;
    b.parent_point = point_index;
    // The eigenvector of the real multiplier nearest -1.
    const MapAt m = mapAt(pd.parameter, pd.period_multiple);
    const Eigen::MatrixXd Phi = m.map->evaluate(pd.x).Phi;
    const Eigen::EigenSolver<Eigen::MatrixXd> es(Phi, true);
    Eigen::Index best = 0;
    for (Eigen::Index i = 1; i < es.eigenvalues().size(); ++i)
      if (std::abs(es.eigenvalues()(i) + 1.0) < std::abs(es.eigenvalues()(best) + 1.0)) best = i;
    Eigen::VectorXd v = es.eigenvectors().col(best).real();
    v.normalize();
    Eigen::VectorXd t0 = Eigen::VectorXd::Zero(n + 1);
    t0.head(n) = v;
    Eigen::VectorXd y0(n + 1);
    y0 << pd.x, pd.parameter;
    std::string why;
    std::optional<Solved> s = correct(y0 + o_.switch_eps * t0, t0, k, why);
    if (!s) {
      b.stop_reason = "branch switching failed: " + why;
      result.branches.push_back(std::move(b));
      continue;
    }
    finish(*s, t0, k);
    result.branches.push_back(std::move(b));
    continueBranch(result.branches.back(), std::move(*s), result, switches);
  }
  return result;
}

}  // namespace

std::string eventLabel(ContinuationEvent e) {
  switch (e) {
    case ContinuationEvent::None:
      return "";
    case ContinuationEvent::Start:
      return "start";
    case ContinuationEvent::End:
      return "end";
    case ContinuationEvent::PeriodDoubling:
      return "PD";
    case ContinuationEvent::Fold:
      return "LP";
    case ContinuationEvent::NeimarkSacker:
      return "NS";
    case ContinuationEvent::Grazing:
      return "graze";
    case ContinuationEvent::SimultaneousImpacts:
      return "SI";
    case ContinuationEvent::SequenceChange:
      return "seq";
  }
  return "";
}

std::vector<ContinuationPoint> ContinuationResult::specialPoints() const {
  std::vector<ContinuationPoint> out;
  for (const auto& b : branches)
    for (const auto& p : b.points)
      if (p.event == ContinuationEvent::PeriodDoubling || p.event == ContinuationEvent::Fold ||
          p.event == ContinuationEvent::NeimarkSacker || p.event == ContinuationEvent::Grazing ||
          p.event == ContinuationEvent::SimultaneousImpacts ||
          p.event == ContinuationEvent::SequenceChange)
        out.push_back(p);
  return out;
}

void validateContinuationOptions(const ContinuationOptions& o) {
  validatePeriodicOrbitOptions(o.orbit);
  for (const auto& [value, field] :
       {std::pair{o.from, "continuation.from"}, std::pair{o.to, "continuation.to"}}) {
    try {
      checkSystemParameterValue(o.parameter, value);
    } catch (const laws::InputError& e) {
      throw laws::InputError(field, e.message());
    }
  }
  if (o.to == o.from) throw laws::InputError("continuation.to", "must differ from `from`");
  positive(o.initial_step, "initial_step");
  positive(o.min_step, "min_step");
  positive(o.max_step, "max_step");
  if (!(o.min_step <= o.initial_step && o.initial_step <= o.max_step))
    throw laws::InputError(
        "continuation.min_step, continuation.initial_step, continuation.max_step",
        "must satisfy min_step <= initial_step <= max_step");
  if (!std::isfinite(o.growth) || !(o.growth >= 1.0))
    throw laws::InputError("continuation.growth", "must be a finite number >= 1");
  if (!std::isfinite(o.shrink) || !(o.shrink > 0.0 && o.shrink < 1.0))
    throw laws::InputError("continuation.shrink", "must be in (0, 1)");
  if (o.fast_iterations < 1) throw laws::InputError("continuation.fast_iterations", "must be >= 1");
  if (o.max_corrector_iterations < 1)
    throw laws::InputError("continuation.max_corrector_iterations", "must be >= 1");
  positive(o.corrector_tolerance, "corrector_tolerance");
  if (!std::isfinite(o.min_tangent_cosine) ||
      !(o.min_tangent_cosine > 0.0 && o.min_tangent_cosine < 1.0))
    throw laws::InputError("continuation.min_tangent_cosine", "must be in (0, 1)");
  positive(o.parameter_step, "parameter_step");
  positive(o.location_tolerance, "location_tolerance");
  if (o.max_location_iterations < 1)
    throw laws::InputError("continuation.max_location_iterations", "must be >= 1");
  if (o.max_points < 2) throw laws::InputError("continuation.max_points", "must be >= 2");
  positive(o.switch_eps, "switch_eps");
  positive(o.grazing_measure_stop, "grazing_measure_stop");
  if (o.max_period_multiple < o.orbit.map.period_multiple)
    throw laws::InputError("continuation.max_period_multiple",
                           "must be >= the first branch's period multiple");
  if (o.max_branches < 1) throw laws::InputError("continuation.max_branches", "must be >= 1");
}

ContinuationResult continuePeriodicOrbit(const core::SystemDescription& system,
                                         const Eigen::VectorXd& guess,
                                         const ContinuationOptions& options) {
  validateContinuationOptions(options);
  checkSystemParameter(options.parameter, system);
  if (guess.size() != 2 * system.dofs() || !guess.allFinite())
    throw laws::InputError("continuation.x0",
                           fmt::format("must have {} finite entries (q, u)", 2 * system.dofs()));
  Continuer c(system, options);
  return c.run(guess);
}

}  // namespace impactkit::analysis
