/// \file
/// \brief Tests of the generalized Newton (eq. 12) and Poisson (eqs. 13-14) impact laws against
/// single-contact closed forms, hand-derived coupled cases, the energy identity (15), Remark 2
/// (dissipativity), kinematic consistency (Section 4.2) and the law's own complementarity
/// conditions checked directly; plus every validation error. The closed-form path of small
/// closed sets against the general LCP kernels and against the laws composed from solveLcp.
#define BOOST_TEST_MODULE laws.impact_law
#include <boost/test/unit_test.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "impactkit/laws/impact_law.hpp"
#include "impactkit/laws/impact_map.hpp"
#include "matrix_compare.hpp"
#include "random_matrices.hpp"

namespace laws = impactkit::laws;
namespace tt = boost::test_tools;

namespace {

using impactkit::test::randomSpd;

// Round-off allowance, relative to the size of the quantities compared. The random Delassus
// matrices have eigenvalues in [0.5, m + 0.5] (condition number < 20), so a few hundred ulps.
constexpr double kRoundOff = 1e-12;

Eigen::VectorXd uniform(int m, double lo, double hi, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::VectorXd v(m);
  for (int i = 0; i < m; ++i) v(i) = u(rng);
  return v;
}

// A random closed set: each contact closed with probability 3/4.
laws::ContactSet randomClosedSet(int m, std::mt19937& rng) {
  std::bernoulli_distribution closed(0.75);
  std::vector<bool> mask(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) mask[static_cast<std::size_t>(i)] = closed(rng);
  return laws::ContactSet::fromMask(mask);
}

laws::ImpactOutcome impact(laws::ImpactLawKind kind, const Eigen::MatrixXd& G,
                           const Eigen::VectorXd& e, const Eigen::VectorXd& gamma_minus,
                           const laws::ContactSet& closed) {
  return laws::applyImpactLaw(laws::ImpactLaw{kind, e}, G, gamma_minus, closed);
}

double infNorm(const Eigen::VectorXd& v) {
  return v.size() ? v.lpNorm<Eigen::Infinity>() : 0.0;
}

// Runs f, which must throw std::invalid_argument whose message contains `fragment`.
template <class F>
void expectInvalid(F&& f, const std::string& fragment) {
  bool thrown = false;
  try {
    f();
  } catch (const std::invalid_argument& e) {
    thrown = true;
    BOOST_TEST(std::string(e.what()).find(fragment) != std::string::npos,
               "message '" << e.what() << "' should contain '" << fragment << "'");
  }
  BOOST_TEST(thrown, "expected std::invalid_argument containing '" << fragment << "'");
}

const auto kNewton = laws::ImpactLawKind::Newton;
const auto kPoisson = laws::ImpactLawKind::Poisson;

}  // namespace

BOOST_AUTO_TEST_SUITE(single_contact)

// One closed contact with Delassus scalar G > 0. Newton (eq. 12) is the scalar LCP
// 0 <= Lambda ⊥ G Lambda + (1 + e) gamma- >= 0:
//   gamma- < 0:  Lambda = -(1 + e) gamma- / G, gamma+ = -e gamma-;
//   gamma- >= 0: Lambda = 0, gamma+ = gamma- (the contact separates or is grazed).
// Poisson: compression (eq. 13) 0 <= L^C ⊥ G L^C + gamma- >= 0 gives L^C = max(0, -gamma-) / G,
// gamma^C = max(0, gamma-); expansion (eq. 14) has vector gamma^C + G e L^C >= 0, so its LCP
// variable is 0: L^E = e L^C and gamma+ = gamma^C + e G L^C, i.e. the same as Newton.
BOOST_AUTO_TEST_CASE(closed_forms_on_both_signs) {
  const laws::ContactSet J{0};
  for (double G : {0.25, 1.0, 3.0}) {
    for (double e : {0.0, 0.3, 1.0}) {
      for (double gm : {-2.0, -0.5, 0.0, 0.5, 2.0}) {
        const Eigen::MatrixXd Gm = Eigen::MatrixXd::Constant(1, 1, G);
        const Eigen::VectorXd ev = Eigen::VectorXd::Constant(1, e);
        const Eigen::VectorXd gv = Eigen::VectorXd::Constant(1, gm);
        const double Lambda = gm < 0.0 ? -(1.0 + e) * gm / G : 0.0;
        const double gamma_plus = gm < 0.0 ? -e * gm : gm;

        const auto n = impact(kNewton, Gm, ev, gv, J);
        BOOST_TEST(n.Lambda(0) == Lambda, tt::tolerance(kRoundOff));
        BOOST_TEST(std::abs(n.gamma_plus(0) - gamma_plus) <= kRoundOff * std::abs(gm));
        BOOST_TEST(n.Lambda_C.size() == 0);  // Newton has no phases

        const auto p = impact(kPoisson, Gm, ev, gv, J);
        const double LC = std::max(0.0, -gm) / G;
        BOOST_TEST(p.Lambda_C(0) == LC, tt::tolerance(kRoundOff));
        BOOST_TEST(std::abs(p.gamma_C(0) - std::max(0.0, gm)) <= kRoundOff * std::abs(gm));
        BOOST_TEST(p.Lambda_E(0) == e * LC, tt::tolerance(kRoundOff));
        BOOST_TEST(p.Lambda(0) == Lambda, tt::tolerance(kRoundOff));
        BOOST_TEST(std::abs(p.gamma_plus(0) - gamma_plus) <= kRoundOff * std::abs(gm));
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(open_single_contact_is_free) {
  const Eigen::MatrixXd G = Eigen::MatrixXd::Constant(1, 1, 2.0);
  const Eigen::VectorXd e = Eigen::VectorXd::Constant(1, 0.5);
  const Eigen::VectorXd gm = Eigen::VectorXd::Constant(1, -1.0);
  for (auto kind : {kNewton, kPoisson}) {
    const auto out = impact(kind, G, e, gm, laws::ContactSet{});
    BOOST_TEST(out.Lambda(0) == 0.0);
    BOOST_TEST(out.gamma_plus(0) == -1.0);
  }
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_CASE(diagonal_G_reduces_to_independent_contacts) {
  // G diagonal: gamma+_i = gamma-_i + G_ii Lambda_i, the LCPs decouple into the scalar closed
  // forms above, for both laws and either sign of gamma-_i, and the laws agree.
  std::mt19937 rng(101);
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 1 + trial % 8;
    const Eigen::VectorXd d = uniform(m, 0.2, 5.0, rng);
    const Eigen::MatrixXd G = d.asDiagonal();
    const Eigen::VectorXd e = uniform(m, 0.0, 1.0, rng);
    const Eigen::VectorXd gm = uniform(m, -1.0, 1.0, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    const auto n = impact(kNewton, G, e, gm, J);
    const auto p = impact(kPoisson, G, e, gm, J);
    for (int i = 0; i < m; ++i) {
      const bool hits = J.contains(i) && gm(i) < 0.0;
      const double Lambda = hits ? -(1.0 + e(i)) * gm(i) / d(i) : 0.0;
      const double gamma_plus = hits ? -e(i) * gm(i) : gm(i);
      BOOST_TEST(n.Lambda(i) == Lambda, tt::tolerance(kRoundOff));
      // gamma+ = gamma- + G_ii Lambda_i cancels: compare at the scale of gamma-.
      const double tol = kRoundOff * std::max(1.0, std::abs(gm(i)));
      BOOST_TEST(std::abs(n.gamma_plus(i) - gamma_plus) <= tol);
      BOOST_TEST(p.Lambda(i) == Lambda, tt::tolerance(kRoundOff));
      BOOST_TEST(std::abs(p.gamma_plus(i) - gamma_plus) <= tol);
    }
  }
}

BOOST_AUTO_TEST_CASE(newton_and_poisson_agree_for_one_contact) {
  // Independent of the closed forms: the two laws computed by their own LCPs, random data.
  std::mt19937 rng(102);
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::MatrixXd G = uniform(1, 0.1, 10.0, rng);
    const Eigen::VectorXd e = uniform(1, 0.0, 1.0, rng);
    const Eigen::VectorXd gm = uniform(1, -3.0, 3.0, rng);
    const auto n = impact(kNewton, G, e, gm, laws::ContactSet{0});
    const auto p = impact(kPoisson, G, e, gm, laws::ContactSet{0});
    BOOST_TEST(n.Lambda(0) == p.Lambda(0), tt::tolerance(kRoundOff));
    BOOST_TEST(std::abs(n.gamma_plus(0) - p.gamma_plus(0)) <= kRoundOff * std::abs(gm(0)));
  }
}

BOOST_AUTO_TEST_CASE(newton_and_poisson_differ_on_a_coupled_case) {
  // Hand derivation. G = [[1, 1/2], [1/2, 1]] (det 3/4, G^-1 = 4/3 [[1, -1/2], [-1/2, 1]]),
  // gamma- = (-1, -1), E = diag(1/2, 0), both contacts closed.
  // Newton: LCP (G, (I + E) gamma-) = (G, (-3/2, -1)). Active set {0, 1}:
  //   Lambda = G^-1 (3/2, 1) = 4/3 (3/2 - 1/2, -3/4 + 1) = (4/3, 1/3) > 0, so it is the solution;
  //   xi = 0 gives gamma+ = -E gamma- = (1/2, 0).
  // Poisson compression: LCP (G, gamma-) = (G, (-1, -1)). Active set {0, 1}:
  //   Lambda^C = G^-1 (1, 1) = 4/3 (1/2, 1/2) = (2/3, 2/3) > 0, gamma^C = 0.
  // Expansion: vector gamma^C + G E Lambda^C = G (1/3, 0) = (1/3, 1/6) >= 0, so its LCP variable
  //   is 0: Lambda^E = E Lambda^C = (1/3, 0), gamma+ = (1/3, 1/6), Lambda = (1, 2/3).
  // The laws differ because E and G^-1 do not commute: Newton gives -G^-1 (I + E) gamma-,
  // Poisson -(I + E) G^-1 gamma-.
  Eigen::MatrixXd G(2, 2);
  G << 1, 0.5, 0.5, 1;
  const Eigen::Vector2d e(0.5, 0.0);
  const Eigen::Vector2d gm(-1, -1);
  const auto J = laws::ContactSet::all(2);
  const auto n = impact(kNewton, G, e, gm, J);
  IMPACTKIT_EXPECT_APPROX(n.Lambda, Eigen::Vector2d(4.0 / 3, 1.0 / 3), kRoundOff);
  BOOST_TEST(n.gamma_plus(0) == 0.5, tt::tolerance(kRoundOff));
  BOOST_TEST(std::abs(n.gamma_plus(1)) <= kRoundOff);
  const auto p = impact(kPoisson, G, e, gm, J);
  IMPACTKIT_EXPECT_APPROX(p.Lambda_C, Eigen::Vector2d(2.0 / 3, 2.0 / 3), kRoundOff);
  BOOST_TEST(infNorm(p.gamma_C) <= kRoundOff);
  BOOST_TEST(p.Lambda_E(0) == 1.0 / 3, tt::tolerance(kRoundOff));
  BOOST_TEST(std::abs(p.Lambda_E(1)) <= kRoundOff);
  IMPACTKIT_EXPECT_APPROX(p.Lambda, Eigen::Vector2d(1.0, 2.0 / 3), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(p.gamma_plus, Eigen::Vector2d(1.0 / 3, 1.0 / 6), kRoundOff);
}

BOOST_AUTO_TEST_CASE(newton_is_incompatible_with_switched_constraints) {
  // Section 4.1: with gamma-_i > 0 on a closed (switched-on) contact, Newton can give
  // gamma+_i < 0, Poisson cannot. Hand derivation. G = [[1, -1/2], [-1/2, 1]] (det 3/4,
  // G^-1 = 4/3 [[1, 1/2], [1/2, 1]]), gamma- = (-1, 1/5), E = diag(1/2, 1/2), both closed.
  // Newton: LCP (G, (-3/2, 3/10)). Active set {0}: Lambda_0 = 3/2, w_1 = 3/10 - 3/4 < 0, no;
  //   {1}: Lambda_1 = -3/10 < 0, no; {0, 1}: Lambda = G^-1 (3/2, -3/10) = 4/3 (27/20, 9/20)
  //   = (9/5, 3/5) > 0: the solution. xi = 0 gives gamma+ = -E gamma- = (1/2, -1/10):
  //   contact 1 approached with gamma-_1 = 1/5 > 0 and leaves with gamma+_1 = -1/10 < 0.
  // Poisson compression: LCP (G, (-1, 1/5)); {0, 1}: Lambda^C = G^-1 (1, -1/5) = 4/3 (9/10, 3/10)
  //   = (6/5, 2/5) > 0, gamma^C = 0. Expansion vector G E Lambda^C = G (3/5, 1/5) = (1/2, -1/10);
  //   LCP in z: {1}: z_1 = 1/10, w_0 = 1/2 - 1/20 = 9/20 >= 0: the solution. Lambda^E =
  //   (3/5, 1/5 + 1/10) = (3/5, 3/10), Lambda = (9/5, 7/10), gamma+ = (9/20, 0) >= 0.
  Eigen::MatrixXd G(2, 2);
  G << 1, -0.5, -0.5, 1;
  const Eigen::Vector2d e(0.5, 0.5);
  const Eigen::Vector2d gm(-1, 0.2);
  const auto J = laws::ContactSet::all(2);
  const auto n = impact(kNewton, G, e, gm, J);
  IMPACTKIT_EXPECT_APPROX(n.Lambda, Eigen::Vector2d(1.8, 0.6), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(n.gamma_plus, Eigen::Vector2d(0.5, -0.1), kRoundOff);
  BOOST_TEST(gm(1) > 0.0);
  BOOST_TEST(n.gamma_plus(1) < 0.0);  // kinematically inconsistent
  const auto p = impact(kPoisson, G, e, gm, J);
  IMPACTKIT_EXPECT_APPROX(p.Lambda_C, Eigen::Vector2d(1.2, 0.4), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(p.Lambda_E, Eigen::Vector2d(0.6, 0.3), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(p.Lambda, Eigen::Vector2d(1.8, 0.7), kRoundOff);
  BOOST_TEST(p.gamma_plus(0) == 0.45, tt::tolerance(kRoundOff));
  BOOST_TEST(std::abs(p.gamma_plus(1)) <= kRoundOff);
}

BOOST_AUTO_TEST_CASE(energy_identity_eq15) {
  // T+ - T- = gamma_bar^T Lambda (eq. 15) with T = 1/2 gamma^T G^-1 gamma: exact algebra given
  // gamma+ = gamma- + G Lambda, so it holds to round-off for any law, sign and closed set.
  std::mt19937 rng(103);
  double worst = 0.0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int m = 1 + trial % 8;
    const Eigen::MatrixXd G = randomSpd(m, rng);
    const Eigen::LLT<Eigen::MatrixXd> llt(G);
    const Eigen::VectorXd e = uniform(m, 0.0, 1.0, rng);
    const Eigen::VectorXd gm = uniform(m, -1.0, 1.0, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    for (auto kind : {kNewton, kPoisson}) {
      const auto out = impact(kind, G, e, gm, J);
      const auto dual = laws::dualPoint(gm, out);
      const double Tm = laws::constraintKineticEnergy(llt, gm);
      const double Tp = laws::constraintKineticEnergy(llt, out.gamma_plus);
      const double scale = std::max({Tm, Tp, 1e-300});
      const double err = std::abs((Tp - Tm) - dual.gamma_bar.dot(dual.Lambda)) / scale;
      worst = std::max(worst, err);
      BOOST_TEST(err <= kRoundOff);
    }
  }
  BOOST_TEST_MESSAGE("energy identity: worst relative error " << worst);
}

BOOST_AUTO_TEST_CASE(dissipativity_remark2) {
  // Remark 2: for e_i in [0, 1] and gamma-_J <= 0 both laws dissipate, T+ <= T-.
  // Newton (direct argument): Lambda_i > 0 forces xi_i = 0, so gamma_bar_i = (1 - e_i) gamma-_i / 2
  // <= 0, and T+ - T- = gamma_bar^T Lambda <= 0. Poisson: T+ - T- = -1/2 L^C'(G - E G E) L^C
  // - 1/2 z' G z (z the expansion LCP variable), checked here numerically on coupled cases with
  // per-contact coefficients (uniform and distinct). Open contacts' gamma- may have either sign.
  std::mt19937 rng(104);
  for (int trial = 0; trial < 3000; ++trial) {
    const int m = 2 + trial % 6;
    const Eigen::MatrixXd G = randomSpd(m, rng);
    const Eigen::LLT<Eigen::MatrixXd> llt(G);
    const Eigen::VectorXd e = trial % 2 ? uniform(m, 0.0, 1.0, rng)
                                        : Eigen::VectorXd::Constant(m, uniform(1, 0, 1, rng)(0));
    Eigen::VectorXd gm = uniform(m, -1.0, 1.0, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    for (int j : J) gm(j) = -std::abs(gm(j));
    const double Tm = laws::constraintKineticEnergy(llt, gm);
    for (auto kind : {kNewton, kPoisson}) {
      const auto out = impact(kind, G, e, gm, J);
      const double Tp = laws::constraintKineticEnergy(llt, out.gamma_plus);
      BOOST_TEST(Tp <= Tm * (1.0 + kRoundOff),
                 laws::toString(kind) << " trial " << trial << ": T+ = " << Tp << " > T- = " << Tm);
    }
  }
}

BOOST_AUTO_TEST_CASE(newton_satisfies_eq12_directly) {
  // The outcome checked against eq. 12 itself (not the solver's report): Lambda_J >= 0,
  // xi_J = gamma+_J + E gamma-_J >= 0, Lambda_J xi_J = 0, Lambda = 0 off J; and for gamma-_J <= 0
  // kinematic consistency gamma+_J >= -E gamma-_J >= 0 (Section 4.1).
  std::mt19937 rng(105);
  for (int trial = 0; trial < 2000; ++trial) {
    const int m = 1 + trial % 8;
    const Eigen::MatrixXd G = randomSpd(m, rng);
    const Eigen::VectorXd e = uniform(m, 0.0, 1.0, rng);
    Eigen::VectorXd gm = uniform(m, -1.0, 1.0, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    const bool approaching = trial % 2 == 0;
    if (approaching) gm = -gm.cwiseAbs();
    const auto out = impact(kNewton, G, e, gm, J);
    BOOST_TEST((out.gamma_plus - gm - G * out.Lambda).lpNorm<Eigen::Infinity>() <= kRoundOff);
    const double tol = kRoundOff * std::max(1.0, infNorm(out.Lambda));
    for (int i = 0; i < m; ++i) {
      if (!J.contains(i)) {
        BOOST_TEST(out.Lambda(i) == 0.0);
        continue;
      }
      const double xi = out.gamma_plus(i) + e(i) * gm(i);
      BOOST_TEST(out.Lambda(i) >= 0.0);
      BOOST_TEST(xi >= -tol);
      BOOST_TEST(std::abs(out.Lambda(i) * xi) <= tol);
      if (approaching) BOOST_TEST(out.gamma_plus(i) >= -tol);
    }
  }
}

BOOST_AUTO_TEST_CASE(poisson_satisfies_eqs13_14_and_is_kinematically_consistent) {
  // Eqs. 13-14 checked directly, and Section 4.2: gamma+_J >= 0 for every gamma- (either sign).
  std::mt19937 rng(106);
  for (int trial = 0; trial < 2000; ++trial) {
    const int m = 1 + trial % 8;
    const Eigen::MatrixXd G = randomSpd(m, rng);
    const Eigen::VectorXd e = uniform(m, 0.0, 1.0, rng);
    const Eigen::VectorXd gm = uniform(m, -1.0, 1.0, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    const auto out = impact(kPoisson, G, e, gm, J);
    // Phases add up (eq. 3 with Lambda = Lambda^C + Lambda^E) and each moves gamma by G Lambda.
    BOOST_TEST((out.Lambda - out.Lambda_C - out.Lambda_E).lpNorm<Eigen::Infinity>() <= kRoundOff);
    BOOST_TEST((out.gamma_C - gm - G * out.Lambda_C).lpNorm<Eigen::Infinity>() <= kRoundOff);
    BOOST_TEST((out.gamma_plus - out.gamma_C - G * out.Lambda_E).lpNorm<Eigen::Infinity>() <=
               kRoundOff);
    const double tol = kRoundOff * std::max(1.0, infNorm(out.Lambda));
    for (int i = 0; i < m; ++i) {
      if (!J.contains(i)) {
        BOOST_TEST(out.Lambda_C(i) == 0.0);
        BOOST_TEST(out.Lambda_E(i) == 0.0);
        continue;
      }
      const double dE = out.Lambda_E(i) - e(i) * out.Lambda_C(i);
      BOOST_TEST(out.Lambda_C(i) >= 0.0);
      BOOST_TEST(out.gamma_C(i) >= -tol);
      BOOST_TEST(std::abs(out.Lambda_C(i) * out.gamma_C(i)) <= tol);
      BOOST_TEST(dE >= -tol);
      BOOST_TEST(out.gamma_plus(i) >= -tol, "trial " << trial << " contact " << i);
      BOOST_TEST(std::abs(dE * out.gamma_plus(i)) <= tol);
    }
  }
}

BOOST_AUTO_TEST_CASE(open_contacts_carry_no_impulse_but_move_through_coupling) {
  // Contacts outside J: Lambda_i = 0 and gamma+_i = gamma-_i + G_iJ Lambda_J.
  std::mt19937 rng(107);
  for (int trial = 0; trial < 500; ++trial) {
    const int m = 2 + trial % 6;
    const Eigen::MatrixXd G = randomSpd(m, rng);
    const Eigen::VectorXd e = uniform(m, 0.0, 1.0, rng);
    const Eigen::VectorXd gm = uniform(m, -1.0, 1.0, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    for (auto kind : {kNewton, kPoisson}) {
      const auto out = impact(kind, G, e, gm, J);
      for (int i = 0; i < m; ++i) {
        if (J.contains(i)) continue;
        BOOST_TEST(out.Lambda(i) == 0.0);
        double coupled = gm(i);
        for (int j : J) coupled += G(i, j) * out.Lambda(j);
        BOOST_TEST(std::abs(out.gamma_plus(i) - coupled) <=
                   kRoundOff * std::max(1.0, infNorm(out.Lambda)));
      }
      // The closed block alone, solved as its own smaller problem, gives the same impulses.
      if (J.empty()) continue;
      Eigen::MatrixXd GJJ(J.size(), J.size());
      Eigen::VectorXd eJ(J.size()), gJ(J.size());
      for (int a = 0; a < J.size(); ++a) {
        eJ(a) = e(J[a]);
        gJ(a) = gm(J[a]);
        for (int b = 0; b < J.size(); ++b) GJJ(a, b) = G(J[a], J[b]);
      }
      const auto sub = impact(kind, GJJ, eJ, gJ, laws::ContactSet::all(J.size()));
      for (int a = 0; a < J.size(); ++a) {
        BOOST_TEST(out.Lambda(J[a]) == sub.Lambda(a), tt::tolerance(kRoundOff));
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(workspace_reuse_matches_fresh_calls) {
  // One outcome and workspace reused across sizes, laws and closed sets: no stale state.
  std::mt19937 rng(108);
  laws::ImpactOutcome out;
  laws::ImpactWorkspace ws;
  for (int trial = 0; trial < 300; ++trial) {
    const int m = 1 + (trial * 7) % 8;
    const Eigen::MatrixXd G = randomSpd(m, rng);
    const Eigen::VectorXd e = uniform(m, 0.0, 1.0, rng);
    const Eigen::VectorXd gm = uniform(m, -1.0, 1.0, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    const auto kind = trial % 3 ? kPoisson : kNewton;
    laws::applyImpactLaw(laws::ImpactLaw{kind, e}, G, gm, J, out, ws);
    const auto fresh = impact(kind, G, e, gm, J);
    BOOST_TEST((out.Lambda - fresh.Lambda).lpNorm<Eigen::Infinity>() == 0.0);
    BOOST_TEST((out.gamma_plus - fresh.gamma_plus).lpNorm<Eigen::Infinity>() == 0.0);
    BOOST_TEST(out.Lambda_C.size() == fresh.Lambda_C.size());
    BOOST_TEST(out.complementarity_residual <= laws::LcpOptions{}.residual_tolerance);
  }
}

BOOST_AUTO_TEST_CASE(laws_called_directly_match_dispatch) {
  Eigen::MatrixXd G(2, 2);
  G << 2, 0.3, 0.3, 1;
  const Eigen::Vector2d e(0.4, 0.9);
  const Eigen::Vector2d gm(-1, -0.5);
  const auto J = laws::ContactSet::all(2);
  laws::ImpactOutcome a;
  laws::ImpactWorkspace ws;
  laws::newtonImpact(G, e, gm, J, a, ws);
  BOOST_TEST((a.Lambda - impact(kNewton, G, e, gm, J).Lambda).lpNorm<Eigen::Infinity>() == 0.0);
  laws::poissonImpact(G, e, gm, J, a, ws);
  BOOST_TEST((a.Lambda - impact(kPoisson, G, e, gm, J).Lambda).lpNorm<Eigen::Infinity>() == 0.0);
}

BOOST_AUTO_TEST_CASE(validate_impact_law_errors) {
  using V = Eigen::VectorXd;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  // Accepted: the ends of [0, 1].
  laws::validateImpactLaw({kPoisson, Eigen::Vector2d(0.0, 1.0)}, 2);
  laws::validateImpactLaw({kNewton, V(0)}, 0);
  expectInvalid(
      [&] {
        laws::validateImpactLaw({kPoisson, Eigen::Vector2d(0.5, -0.1)}, 2);
      },
      "restitution[1] = -0.1 is outside [0, 1]");
  expectInvalid(
      [&] {
        laws::validateImpactLaw({kNewton, Eigen::Vector2d(1.5, 0.5)}, 2);
      },
      "restitution[0] = 1.5 is outside [0, 1]");
  expectInvalid(
      [&] {
        laws::validateImpactLaw({kNewton, Eigen::Vector2d(0.5, nan)}, 2);
      },
      "restitution[1] = nan");
  expectInvalid(
      [&] {
        laws::validateImpactLaw({kNewton, Eigen::Vector2d(inf, 0.5)}, 2);
      },
      "restitution[0] = inf");
  expectInvalid(
      [&] {
        laws::validateImpactLaw({kPoisson, Eigen::Vector3d(0.5, 0.5, 0.5)}, 2);
      },
      "restitution: 3 coefficients for 2 contacts");
  expectInvalid(
      [&] {
        laws::validateImpactLaw({kPoisson, V(0)}, 1);
      },
      "restitution: 0 coefficients for 1 contacts");
}

BOOST_AUTO_TEST_CASE(law_names) {
  BOOST_TEST(laws::toString(kNewton) == "newton");
  BOOST_TEST(laws::toString(kPoisson) == "poisson");
  BOOST_TEST((laws::impactLawKindFromString("newton") == kNewton));
  BOOST_TEST((laws::impactLawKindFromString("poisson") == kPoisson));
  expectInvalid([] { (void)laws::impactLawKindFromString("Newton"); },
                "unknown impact law 'Newton' (expected newton or poisson)");
}

BOOST_AUTO_TEST_CASE(impact_size_errors) {
  const Eigen::Matrix2d G = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d e(0.5, 0.5);
  const Eigen::Vector2d gm(-1, -1);
  laws::ImpactOutcome out;
  laws::ImpactWorkspace ws;
  for (auto kind : {kNewton, kPoisson}) {
    const laws::ImpactLaw law{kind, e};
    expectInvalid([&] { laws::applyImpactLaw(law, Eigen::Matrix3d::Identity(), gm, {0}, out, ws); },
                  "Delassus matrix is 3x3 but gamma_minus has 2 entries");
    expectInvalid(
        [&] {
          laws::applyImpactLaw({kind, Eigen::Vector3d(0.5, 0.5, 0.5)}, G, gm, {0}, out, ws);
        },
        "3 restitution coefficients for 2 contacts");
    expectInvalid(
        [&] {
          laws::applyImpactLaw(law, G, gm, {0, 2}, out, ws);
        },
        "closed set {0,2} names a contact >= 2");
  }
  // A non-positive-definite closed block is an LCP failure, reported.
  Eigen::Matrix2d indefinite;
  indefinite << 1, 2, 2, 1;
  BOOST_CHECK_THROW(laws::applyImpactLaw({kPoisson, e}, indefinite, gm, {0, 1}, out, ws),
                    laws::LcpError);
}

// The closed-form path (|J| <= 3 under LcpMethod::Automatic, lcp_small_fixed.hpp) against the
// general LCP kernels of lcp.cpp (forced Enumeration and forced PrincipalPivoting run the
// runtime-size kernel) and against the laws composed here from eqs. 12-14 with solveLcp on
// G_JJ, on thousands of random SPD G, scales, restitutions, velocities and closed sets.
BOOST_AUTO_TEST_SUITE(closed_form_path)

namespace {

laws::ImpactOutcome withMethod(laws::ImpactLawKind kind, const Eigen::MatrixXd& G,
                               const Eigen::VectorXd& e, const Eigen::VectorXd& gm,
                               const laws::ContactSet& J, laws::LcpMethod method) {
  laws::LcpOptions o;
  o.method = method;
  return laws::applyImpactLaw(laws::ImpactLaw{kind, e}, G, gm, J, o);
}

// The laws written from the paper with Eigen expressions and one solveLcp per LCP (forced
// enumeration): Newton eq. 12, Poisson eqs. 13-14, gamma+ = gamma- + G Lambda.
laws::ImpactOutcome composed(laws::ImpactLawKind kind, const Eigen::MatrixXd& G,
                             const Eigen::VectorXd& e, const Eigen::VectorXd& gm,
                             const laws::ContactSet& J) {
  const int k = J.size();
  const auto m = gm.size();
  Eigen::MatrixXd GJJ(k, k);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(m, k);  // scatters J-packed vectors to R^m
  for (int a = 0; a < k; ++a) {
    P(J[a], a) = 1.0;
    for (int b = 0; b < k; ++b) GJJ(a, b) = G(J[a], J[b]);
  }
  const Eigen::VectorXd eJ = P.transpose() * e;
  const Eigen::VectorXd gJ = P.transpose() * gm;
  laws::LcpOptions o;
  o.method = laws::LcpMethod::Enumeration;
  laws::ImpactOutcome out;
  if (kind == kNewton) {
    const Eigen::VectorXd q = (Eigen::VectorXd::Ones(k) + eJ).cwiseProduct(gJ);
    out.Lambda = P * laws::solveLcp(GJJ, q, o).z;
  } else {
    const Eigen::VectorXd LC = laws::solveLcp(GJJ, gJ, o).z;
    out.Lambda_C = P * LC;
    out.gamma_C = gm + G * out.Lambda_C;
    const Eigen::VectorXd ELC = eJ.cwiseProduct(LC);
    const Eigen::VectorXd q = P.transpose() * out.gamma_C + GJJ * ELC;
    out.Lambda_E = P * (laws::solveLcp(GJJ, q, o).z + ELC);
    out.Lambda = out.Lambda_C + out.Lambda_E;
  }
  out.gamma_plus = gm + G * out.Lambda;
  return out;
}

// |a - b|_inf <= kRoundOff * scale (both empty passes: Newton has no phases).
bool agree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double scale) {
  if (a.size() != b.size()) return false;
  return infNorm(a - b) <= kRoundOff * scale;
}

}  // namespace

BOOST_AUTO_TEST_CASE(agrees_with_general_kernels_and_composed_laws) {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> exponent(-3.0, 3.0);
  std::bernoulli_distribution endpoint(0.1);
  int closed_form_calls = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int m = 1 + trial % 5;
    const double scale_G = std::pow(10.0, exponent(rng));
    const double scale_v = std::pow(10.0, exponent(rng));
    const Eigen::MatrixXd G = scale_G * randomSpd(m, rng);
    Eigen::VectorXd e = uniform(m, 0.0, 1.0, rng);
    for (int i = 0; i < m; ++i) {
      if (endpoint(rng)) e(i) = (i % 2) ? 1.0 : 0.0;  // the ends of [0, 1] too
    }
    const Eigen::VectorXd gm = scale_v * uniform(m, -1.5, 0.5, rng);
    const laws::ContactSet J = randomClosedSet(m, rng);
    if (J.size() >= 1 && J.size() <= 3) ++closed_form_calls;
    // Scales: velocities |gamma-|; impulses |G_SS^-1 q| <= 2 |gamma-| / lambda_min(G) for any
    // principal block (Cauchy interlacing) and |q| <= 2 |gamma-| in both phases.
    const double v = std::max(infNorm(gm), std::numeric_limits<double>::min());
    const double lambda_min = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(G).eigenvalues()(0);
    const double L = 4.0 * v / lambda_min;
    for (auto kind : {kNewton, kPoisson}) {
      const auto fast = impact(kind, G, e, gm, J);  // Automatic
      const auto references = {withMethod(kind, G, e, gm, J, laws::LcpMethod::Enumeration),
                               withMethod(kind, G, e, gm, J, laws::LcpMethod::PrincipalPivoting),
                               composed(kind, G, e, gm, J)};
      for (const auto& ref : references) {
        BOOST_TEST(agree(fast.Lambda, ref.Lambda, L), "trial " << trial << " Lambda");
        BOOST_TEST(agree(fast.gamma_plus, ref.gamma_plus, v), "trial " << trial << " gamma+");
        BOOST_TEST(agree(fast.Lambda_C, ref.Lambda_C, L), "trial " << trial << " Lambda^C");
        BOOST_TEST(agree(fast.Lambda_E, ref.Lambda_E, L), "trial " << trial << " Lambda^E");
        BOOST_TEST(agree(fast.gamma_C, ref.gamma_C, v), "trial " << trial << " gamma^C");
      }
      BOOST_TEST(fast.complementarity_residual <= laws::LcpOptions{}.residual_tolerance);
    }
  }
  // The closed sets drawn must actually exercise the closed-form path (|J| = 1, 2, 3).
  BOOST_TEST(closed_form_calls > 1500);
}

BOOST_AUTO_TEST_CASE(reports_the_same_failures_as_the_general_kernel) {
  // Not positive definite on the closed block, NaN in G_JJ, NaN in a closed contact's gamma-:
  // every method throws LcpError, the closed form included.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix2d indefinite;
  indefinite << 1, 2, 2, 1;
  Eigen::Matrix2d with_nan = Eigen::Matrix2d::Identity();
  with_nan(1, 0) = nan;
  const Eigen::Vector2d e(0.5, 0.5);
  const Eigen::Vector2d gm(-1, -1);
  const Eigen::Vector2d gm_nan(-1, nan);
  const auto J = laws::ContactSet::all(2);
  for (auto kind : {kNewton, kPoisson}) {
    for (auto method : {laws::LcpMethod::Automatic, laws::LcpMethod::Enumeration,
                        laws::LcpMethod::PrincipalPivoting}) {
      BOOST_CHECK_THROW(withMethod(kind, indefinite, e, gm, J, method), laws::LcpError);
      BOOST_CHECK_THROW(withMethod(kind, with_nan, e, gm, J, method), laws::LcpError);
      BOOST_CHECK_THROW(withMethod(kind, Eigen::Matrix2d::Identity(), e, gm_nan, J, method),
                        laws::LcpError);
    }
  }
}

BOOST_AUTO_TEST_SUITE_END()
