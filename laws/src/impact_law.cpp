#include "impactkit/laws/impact_law.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace impactkit::laws {
namespace {

void checkSizes(const Eigen::Ref<const Eigen::MatrixXd>& G,
                const Eigen::Ref<const Eigen::VectorXd>& restitution,
                const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed) {
  const auto m = gamma_minus.size();
  if (G.rows() != m || G.cols() != m) {
    throw std::invalid_argument("impact: Delassus matrix is " + std::to_string(G.rows()) + "x" +
                                std::to_string(G.cols()) + " but gamma_minus has " +
                                std::to_string(m) + " entries");
  }
  if (restitution.size() != m) {
    throw std::invalid_argument("impact: " + std::to_string(restitution.size()) +
                                " restitution coefficients for " + std::to_string(m) + " contacts");
  }
  if (closed.requiredContacts() > m) {
    throw std::invalid_argument("impact: closed set " + closed.toString() + " names a contact >= " +
                                std::to_string(m));
  }
}

// G_JJ and a zeroed total impulse for the closed set.
void gatherBlock(const Eigen::Ref<const Eigen::MatrixXd>& G, const ContactSet& J,
                 ImpactWorkspace& ws) {
  const int k = J.size();
  ws.G_JJ.resize(k, k);
  ws.q_J.resize(k);
  for (int a = 0; a < k; ++a) {
    for (int b = 0; b < k; ++b) ws.G_JJ(a, b) = G(J[a], J[b]);
  }
}

// gamma_out = gamma_in + G_{:,J} impulse_J, with impulse_J stored in the J entries of `impulse`.
void addCoupledChange(const Eigen::Ref<const Eigen::MatrixXd>& G, const ContactSet& J,
                      const Eigen::VectorXd& impulse, Eigen::VectorXd& gamma) {
  for (int j : J) gamma += G.col(j) * impulse(j);
}

}  // namespace

std::string toString(ImpactLawKind kind) {
  return kind == ImpactLawKind::Newton ? "newton" : "poisson";
}

ImpactLawKind impactLawKindFromString(const std::string& name) {
  if (name == "newton") return ImpactLawKind::Newton;
  if (name == "poisson") return ImpactLawKind::Poisson;
  throw std::invalid_argument("unknown impact law '" + name + "' (expected newton or poisson)");
}

void validateImpactLaw(const ImpactLaw& law, int contacts) {
  if (law.restitution.size() != contacts) {
    throw std::invalid_argument("restitution: " + std::to_string(law.restitution.size()) +
                                " coefficients for " + std::to_string(contacts) + " contacts");
  }
  for (int i = 0; i < contacts; ++i) {
    const double e = law.restitution(i);
    if (!std::isfinite(e) || e < 0.0 || e > 1.0) {
      throw std::invalid_argument("restitution[" + std::to_string(i) + "] = " + std::to_string(e) +
                                  " is outside [0, 1]");
    }
  }
}

void newtonImpact(const Eigen::Ref<const Eigen::MatrixXd>& G,
                  const Eigen::Ref<const Eigen::VectorXd>& restitution,
                  const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                  ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  checkSizes(G, restitution, gamma_minus, closed);
  const auto m = gamma_minus.size();
  gatherBlock(G, closed, ws);
  // q_J = (I + E) gamma-_J: xi_J = G_JJ Lambda_J + q_J.
  for (int a = 0; a < closed.size(); ++a) {
    ws.q_J(a) = (1.0 + restitution(closed[a])) * gamma_minus(closed[a]);
  }
  solveLcp(ws.G_JJ, ws.q_J, ws.lcp, lcp);
  out.Lambda.setZero(m);
  for (int a = 0; a < closed.size(); ++a) out.Lambda(closed[a]) = ws.lcp.z(a);
  out.gamma_plus = gamma_minus;
  addCoupledChange(G, closed, out.Lambda, out.gamma_plus);
  out.Lambda_C.resize(0);
  out.Lambda_E.resize(0);
  out.gamma_C.resize(0);
  out.complementarity_residual = ws.lcp.residual;
}

void poissonImpact(const Eigen::Ref<const Eigen::MatrixXd>& G,
                   const Eigen::Ref<const Eigen::VectorXd>& restitution,
                   const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                   ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  checkSizes(G, restitution, gamma_minus, closed);
  const auto m = gamma_minus.size();
  const int k = closed.size();
  gatherBlock(G, closed, ws);
  // Compression (eq. 13): LCP (G_JJ, gamma-_J) in Lambda^C_J.
  for (int a = 0; a < k; ++a) ws.q_J(a) = gamma_minus(closed[a]);
  solveLcp(ws.G_JJ, ws.q_J, ws.lcp, lcp);
  out.Lambda_C.setZero(m);
  for (int a = 0; a < k; ++a) out.Lambda_C(closed[a]) = ws.lcp.z(a);
  out.gamma_C = gamma_minus;
  addCoupledChange(G, closed, out.Lambda_C, out.gamma_C);
  double residual = ws.lcp.residual;
  // Expansion (eq. 14): z = Lambda^E_J - E Lambda^C_J, gamma+_J = G_JJ z + gamma^C_J + G_JJ E Lambda^C_J.
  out.Lambda_E.setZero(m);
  for (int j : closed) out.Lambda_E(j) = restitution(j) * out.Lambda_C(j);
  out.gamma_plus = out.gamma_C;
  addCoupledChange(G, closed, out.Lambda_E, out.gamma_plus);  // gamma^C + G E Lambda^C
  for (int a = 0; a < k; ++a) ws.q_J(a) = out.gamma_plus(closed[a]);
  solveLcp(ws.G_JJ, ws.q_J, ws.lcp, lcp);
  for (int a = 0; a < k; ++a) {
    const int j = closed[a];
    out.Lambda_E(j) += ws.lcp.z(a);
    out.gamma_plus += G.col(j) * ws.lcp.z(a);
  }
  out.Lambda = out.Lambda_C + out.Lambda_E;
  out.complementarity_residual = std::max(residual, ws.lcp.residual);
}

void applyImpactLaw(const ImpactLaw& law, const Eigen::Ref<const Eigen::MatrixXd>& G,
                    const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                    ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  if (law.kind == ImpactLawKind::Newton) {
    newtonImpact(G, law.restitution, gamma_minus, closed, out, ws, lcp);
  } else {
    poissonImpact(G, law.restitution, gamma_minus, closed, out, ws, lcp);
  }
}

ImpactOutcome applyImpactLaw(const ImpactLaw& law, const Eigen::Ref<const Eigen::MatrixXd>& G,
                             const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                             const ContactSet& closed, const LcpOptions& lcp) {
  ImpactOutcome out;
  ImpactWorkspace ws;
  applyImpactLaw(law, G, gamma_minus, closed, out, ws, lcp);
  return out;
}

}  // namespace impactkit::laws
