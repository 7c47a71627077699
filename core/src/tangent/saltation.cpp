// Saltation matrices of the master's events (saltation.hpp, docs/tangent.md).

#include "impactkit/core/tangent/saltation.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

namespace {

// Columns J of W (f x |J|).
Eigen::MatrixXd columns(const Eigen::MatrixXd& W, const laws::ContactSet& J) {
  Eigen::MatrixXd out(W.rows(), J.size());
  for (int a = 0; a < J.size(); ++a) out.col(a) = W.col(J[a]);
  return out;
}

}  // namespace

Eigen::MatrixXd saltationMatrix(const Eigen::Ref<const Eigen::MatrixXd>& R_x,
                                const Eigen::Ref<const Eigen::VectorXd>& R_t,
                                const Eigen::Ref<const Eigen::VectorXd>& F_minus,
                                const Eigen::Ref<const Eigen::VectorXd>& F_plus,
                                const Eigen::Ref<const Eigen::RowVectorXd>& h_x, double hdot) {
  if (!(hdot != 0.0) || !std::isfinite(hdot))
    throw laws::NumericalError("saltation: the guard's rate is 0 (grazing): not differentiable");
  const Eigen::VectorXd jump = F_plus - R_x * F_minus - R_t;
  return R_x + jump * (h_x / hdot);
}

Eigen::VectorXd modeVectorField(const ModeFlow& mode, const Eigen::VectorXd& x, double t) {
  const auto f = x.size() / 2;
  const Eigen::VectorXd z = mode.augment(x.head(f), x.tail(f), t);
  return (mode.generator().topRows(2 * f) * z);
}

ImpactJacobian impactLawJacobian(const laws::ImpactLaw& law, const Eigen::MatrixXd& G,
                                 const Eigen::VectorXd& gamma_minus, const laws::ContactSet& closed,
                                 const laws::ImpactOutcome& outcome, double degeneracy_tolerance,
                                 double velocity_scale, const std::vector<int>& held) {
  ImpactJacobian jac;
  jac.closed = closed;
  const int k = closed.size();
  Eigen::MatrixXd G_JJ(k, k);
  Eigen::VectorXd e(k);
  for (int a = 0; a < k; ++a) {
    e(a) = law.restitution(closed[a]);
    for (int b = 0; b < k; ++b) G_JJ(a, b) = G(closed[a], closed[b]);
  }
  const double threshold = degeneracy_tolerance * velocity_scale;
  // The active set of the LCP 0 <= z ⊥ w >= 0 (packed over J): z_a > 0 (compared in velocity
  // units, G_aa z_a against w_a); pairs with both members below the threshold are degenerate.
  auto activeSet = [&](const Eigen::VectorXd& z, const Eigen::VectorXd& w,
                       std::vector<int>& degenerate) {
    std::vector<bool> A(static_cast<std::size_t>(k), false);
    for (int a = 0; a < k; ++a) {
      const double zs = std::abs(G_JJ(a, a) * z(a));
      if (zs <= threshold && std::abs(w(a)) <= threshold) degenerate.push_back(a);
      A[static_cast<std::size_t>(a)] = zs > std::abs(w(a));
    }
    return A;
  };
  // X with X_A = -G_AA^-1 rhs_A (rows A), zero rows elsewhere: the LCP's solution map.
  auto solveOn = [&](const std::vector<bool>& mask, const Eigen::MatrixXd& rhs) {
    std::vector<int> A;
    for (int a = 0; a < k; ++a)
      if (mask[static_cast<std::size_t>(a)]) A.push_back(a);
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(k, rhs.cols());
    if (A.empty()) return X;
    const auto s = static_cast<Eigen::Index>(A.size());
    Eigen::MatrixXd G_AA(s, s), rhs_A(s, rhs.cols());
    for (Eigen::Index a = 0; a < s; ++a) {
      rhs_A.row(a) = rhs.row(A[static_cast<std::size_t>(a)]);
      for (Eigen::Index b = 0; b < s; ++b)
        G_AA(a, b) = G_JJ(A[static_cast<std::size_t>(a)], A[static_cast<std::size_t>(b)]);
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(G_AA);
    if (llt.info() != Eigen::Success)
      throw laws::NumericalError("saltation: G_AA of the active set not positive definite");
    const Eigen::MatrixXd X_A = -llt.solve(rhs_A);
    for (Eigen::Index a = 0; a < s; ++a) X.row(A[static_cast<std::size_t>(a)]) = X_A.row(a);
    return X;
  };
  auto packed = [&](const Eigen::VectorXd& v) {
    Eigen::VectorXd p(k);
    for (int a = 0; a < k; ++a) p(a) = v(closed[a]);
    return p;
  };
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(k, k);
  const Eigen::MatrixXd onePlusE = (Eigen::VectorXd::Ones(k) + e).asDiagonal();
  // D for given active sets (Newton: first only; Poisson: compression, expansion).
  auto jacobianFor = [&](const std::vector<bool>& A1, const std::vector<bool>& A2) {
    if (law.kind == laws::ImpactLawKind::Newton) return Eigen::MatrixXd(solveOn(A1, onePlusE));
    const Eigen::MatrixXd D_C = solveOn(A1, I);
    const Eigen::MatrixXd dq = I + G_JJ * onePlusE * D_C;
    return Eigen::MatrixXd(onePlusE * D_C + solveOn(A2, dq));
  };
  std::vector<int> deg1, deg2;
  std::vector<bool> A1, A2;
  if (law.kind == laws::ImpactLawKind::Newton) {
    // xi_J = G_JJ Lambda_J + (I + E) gamma-_J (eq. 12).
    const Eigen::VectorXd z = packed(outcome.Lambda);
    const Eigen::VectorXd w = packed(outcome.gamma_plus) + e.cwiseProduct(packed(gamma_minus));
    A1 = activeSet(z, w, deg1);
  } else {
    // Compression (eq. 13): Lambda^C_J solves the LCP (G_JJ, gamma-_J). Expansion (eq. 14):
    // z = Lambda^E_J - E Lambda^C_J solves the LCP (G_JJ, q_J), q_J = gamma^C_J + G_JJ E
    // Lambda^C_J, so dq = I + G_JJ (I + E) D_C.
    const Eigen::VectorXd zc = packed(outcome.Lambda_C);
    A1 = activeSet(zc, packed(outcome.gamma_C), deg1);
    const Eigen::VectorXd ze = packed(outcome.Lambda_E) - e.cwiseProduct(zc);
    A2 = activeSet(ze, packed(outcome.gamma_plus), deg2);
  }
  jac.D = jacobianFor(A1, A2);
  // A degenerate pair matters only if the other branch (the contact in or out of the active
  // set) gives another linearisation on the admissible perturbations: dgamma-_a = 0 for the
  // contacts `held` at gamma = 0 (persistent contact before the impact).
  Eigen::MatrixXd admissible = I;
  for (int a = 0; a < k; ++a)
    if (std::find(held.begin(), held.end(), closed[a]) != held.end()) admissible(a, a) = 0.0;
  const double scale = std::max(1.0, (jac.D * admissible).cwiseAbs().maxCoeff());
  auto differs = [&](const Eigen::MatrixXd& other) {
    return ((other - jac.D) * admissible).cwiseAbs().maxCoeff() > 1e-12 * scale;
  };
  for (int a : deg1) {
    std::vector<bool> T = A1;
    T[static_cast<std::size_t>(a)] = !T[static_cast<std::size_t>(a)];
    if (differs(jacobianFor(T, A2))) jac.flags |= kTangentLcpDegenerate;
  }
  for (int a : deg2) {
    std::vector<bool> T = A2;
    T[static_cast<std::size_t>(a)] = !T[static_cast<std::size_t>(a)];
    if (differs(jacobianFor(A1, T))) jac.flags |= kTangentLcpDegenerate;
  }
  return jac;
}

Eigen::MatrixXd impactSaltation(const LinearLagrangianSystem& system, double t,
                                const Eigen::VectorXd& x_minus, const Eigen::VectorXd& x_plus,
                                const ImpactJacobian& jacobian, int contact, const ModeFlow& before,
                                const ModeFlow& after) {
  const int f = system.dofs();
  const int n = 2 * f;
  if (x_minus.size() != n || x_plus.size() != n)
    throw laws::InputError("x", "saltation: states of 2f = " + std::to_string(n) + " entries");
  if (!jacobian.closed.contains(contact))
    throw laws::InputError("contact", "saltation: the guard's contact is not in the closed set");
  const laws::ContactSet& J = jacobian.closed;
  const Eigen::MatrixXd W_J = columns(system.W(), J);
  const Eigen::MatrixXd MinvW_J = columns(system.massInverseW(), J);
  Eigen::MatrixXd R_x = Eigen::MatrixXd::Identity(n, n);
  R_x.bottomRightCorner(f, f).noalias() += MinvW_J * jacobian.D * W_J.transpose();
  Eigen::VectorXd r2;
  system.gapOffset().secondDerivative(t, r2);
  Eigen::VectorXd r2_J(J.size());
  for (int a = 0; a < J.size(); ++a) r2_J(a) = r2.size() > 0 ? r2(J[a]) : 0.0;
  Eigen::VectorXd R_t = Eigen::VectorXd::Zero(n);
  R_t.tail(f) = MinvW_J * (jacobian.D * r2_J);
  const Eigen::VectorXd F_minus = modeVectorField(before, x_minus, t);
  const Eigen::VectorXd F_plus = modeVectorField(after, x_plus, t);
  Eigen::RowVectorXd h_x = Eigen::RowVectorXd::Zero(n);
  h_x.head(f) = system.W().col(contact).transpose();
  const double hdot = system.constraintVelocity(x_minus.tail(f), t)(contact);
  return saltationMatrix(R_x, R_t, F_minus, F_plus, h_x, hdot);
}

Eigen::MatrixXd captureSaltation(const LinearLagrangianSystem& system, double t,
                                 const Eigen::VectorXd& x_minus, const Eigen::VectorXd& x_plus,
                                 const ImpactJacobian& jacobian, int contact,
                                 const ModeFlow& before, const ModeFlow& after) {
  if (!after.stuck().contains(contact))
    throw laws::InputError(
        "after", "saltation: a capture's mode after must hold contact " + std::to_string(contact));
  return impactSaltation(system, t, x_minus, x_plus, jacobian, contact, before, after);
}

Eigen::MatrixXd openingSaltation(const LinearLagrangianSystem& system, double t,
                                 const Eigen::VectorXd& x, int contact, const ModeFlow& before,
                                 const ModeFlow& after, double* hdot_out) {
  const int f = system.dofs();
  const int n = 2 * f;
  const laws::ContactSet& J = before.stuck();
  int row = -1;
  for (int a = 0; a < J.size(); ++a)
    if (J[a] == contact) row = a;
  if (row < 0)
    throw laws::InputError("before", "saltation: an opening's mode before must hold contact " +
                                         std::to_string(contact));
  const Eigen::VectorXd z = before.augment(x.head(f), x.tail(f), t);
  const Eigen::VectorXd Az = before.generator() * z;
  const Eigen::RowVectorXd force = before.forceRows().row(row);
  const double hdot = force.dot(Az);  // lambda_i' along the constrained flow
  if (hdot_out != nullptr) *hdot_out = hdot;
  const Eigen::VectorXd F_minus = Az.head(n);
  const Eigen::VectorXd F_plus = modeVectorField(after, x, t);
  return saltationMatrix(Eigen::MatrixXd::Identity(n, n), Eigen::VectorXd::Zero(n), F_minus, F_plus,
                         force.head(n), hdot);
}

}  // namespace impactkit::core
