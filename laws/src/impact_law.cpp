#include "impactkit/laws/impact_law.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "lcp_kernel.hpp"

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
    throw std::invalid_argument("impact: closed set " + closed.toString() +
                                " names a contact >= " + std::to_string(m));
  }
}

// Solves the LCP (G_JJ, q_J) for the closed set J, impulses into z_J (k = |J| entries).
// G_JJ is gathered into a stack copy for k <= kSmallLcpCapacity (the workspace otherwise), and the
// raw kernel is called directly: no Eigen temporaries, no allocation, for the small closed sets
// of every impact in a simulation. Returns the LCP's relative residual.
class ClosedSetLcp {
 public:
  ClosedSetLcp(const Eigen::Ref<const Eigen::MatrixXd>& G, const ContactSet& J, ImpactWorkspace& ws,
               const LcpOptions& options)
      : k_(J.size()), options_(options), method_(detail::resolveMethod(k_, options)) {
    if (k_ <= detail::kSmallLcpCapacity) {
      block_ = small_.data();
    } else {
      ws.G_JJ.resize(k_, k_);
      block_ = ws.G_JJ.data();
    }
    bool finite = true;
    for (int b = 0; b < k_; ++b) {
      for (int a = 0; a < k_; ++a) {
        const double v = G(J[a], J[b]);
        finite = finite && std::isfinite(v);
        block_[a + b * k_] = v;
      }
    }
    if (!finite) throw LcpError("LCP data contain NaN or Inf (Delassus block G_JJ)");
  }

  // z = solution of 0 <= z ⊥ G_JJ z + q >= 0; w = G_JJ z + q.
  double solve(const double* q, double* z, double* w) const {
    for (int a = 0; a < k_; ++a) {
      if (!std::isfinite(q[a])) throw LcpError("LCP data contain NaN or Inf (velocity vector)");
    }
    int candidates = 0;
    return detail::solveLcpRaw(k_, block_, k_, q, z, w, options_, method_, candidates);
  }

  [[nodiscard]] double block(int a, int b) const { return block_[a + b * k_]; }

 private:
  int k_;
  const LcpOptions& options_;
  LcpMethod method_;
  std::array<double, detail::kSmallLcpCapacity * detail::kSmallLcpCapacity> small_;
  double* block_ = nullptr;
};

// Per-closed-contact scratch vectors: stack for k <= kSmallLcpCapacity, the workspace otherwise.
class ClosedSetVectors {
 public:
  ClosedSetVectors(int k, int count, ImpactWorkspace& ws) {
    if (k <= detail::kSmallLcpCapacity) {
      data_ = small_.data();
    } else {
      ws.q_J.resize(static_cast<Eigen::Index>(k) * count);
      data_ = ws.q_J.data();
    }
    k_ = k;
  }
  double* operator[](int v) { return data_ + static_cast<std::ptrdiff_t>(v) * k_; }

 private:
  std::array<double, 5 * detail::kSmallLcpCapacity> small_;  // up to 5 vectors
  double* data_ = nullptr;
  int k_ = 0;
};

// target = source + G_{:,J} impulse_J (impulse_J packed, k entries), over all m contacts.
void addCoupledChange(const Eigen::Ref<const Eigen::MatrixXd>& G, const ContactSet& J,
                      const double* impulse, const double* source, double* target) {
  const auto m = G.rows();
  for (Eigen::Index i = 0; i < m; ++i) target[i] = source[i];
  for (int a = 0; a < J.size(); ++a) {
    const double* Gj = G.data() + J[a] * G.outerStride();
    const double x = impulse[a];
    for (Eigen::Index i = 0; i < m; ++i) target[i] += Gj[i] * x;
  }
}

// Full-length vector equal to packed_J on J and zero elsewhere.
void scatter(const ContactSet& J, const double* packed, Eigen::VectorXd& full) {
  double* f = full.data();
  for (Eigen::Index i = 0; i < full.size(); ++i) f[i] = 0.0;
  for (int a = 0; a < J.size(); ++a) f[J[a]] = packed[a];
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
  const int k = closed.size();
  const ClosedSetLcp problem(G, closed, ws, lcp);
  ClosedSetVectors v(k, 3, ws);
  double* q = v[0];
  double* z = v[1];
  double* w = v[2];
  // q_J = (I + E) gamma-_J: xi_J = G_JJ Lambda_J + q_J (eq. 12).
  for (int a = 0; a < k; ++a) q[a] = (1.0 + restitution(closed[a])) * gamma_minus(closed[a]);
  out.complementarity_residual = problem.solve(q, z, w);
  out.Lambda.resize(m);
  out.gamma_plus.resize(m);
  scatter(closed, z, out.Lambda);
  addCoupledChange(G, closed, z, gamma_minus.data(), out.gamma_plus.data());
  out.Lambda_C.resize(0);
  out.Lambda_E.resize(0);
  out.gamma_C.resize(0);
}

void poissonImpact(const Eigen::Ref<const Eigen::MatrixXd>& G,
                   const Eigen::Ref<const Eigen::VectorXd>& restitution,
                   const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                   ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  checkSizes(G, restitution, gamma_minus, closed);
  const auto m = gamma_minus.size();
  const int k = closed.size();
  const ClosedSetLcp problem(G, closed, ws, lcp);
  ClosedSetVectors v(k, 5, ws);
  double* q = v[0];
  double* LC = v[1];
  double* w = v[2];
  double* LE = v[3];
  double* z = v[4];
  out.Lambda.resize(m);
  out.gamma_plus.resize(m);
  out.Lambda_C.resize(m);
  out.Lambda_E.resize(m);
  out.gamma_C.resize(m);
  // Compression (eq. 13): LCP (G_JJ, gamma-_J) in Lambda^C_J; gamma^C = gamma- + G_{:,J}
  // Lambda^C_J.
  for (int a = 0; a < k; ++a) q[a] = gamma_minus(closed[a]);
  const double residual_C = problem.solve(q, LC, w);
  addCoupledChange(G, closed, LC, gamma_minus.data(), out.gamma_C.data());
  // Expansion (eq. 14) in z = Lambda^E_J - E Lambda^C_J: gamma+_J = G_JJ z + q_J with
  // q_J = gamma^C_J + G_JJ E Lambda^C_J .
  for (int a = 0; a < k; ++a) LE[a] = restitution(closed[a]) * LC[a];
  for (int a = 0; a < k; ++a) {
    double s = out.gamma_C(closed[a]);
    for (int b = 0; b < k; ++b) s += problem.block(a, b) * LE[b];
    q[a] = s;
  }
  const double residual_E = problem.solve(q, z, w);
  for (int a = 0; a < k; ++a) LE[a] += z[a];
  addCoupledChange(G, closed, LE, out.gamma_C.data(), out.gamma_plus.data());
  scatter(closed, LC, out.Lambda_C);
  scatter(closed, LE, out.Lambda_E);
  double* L = out.Lambda.data();
  for (Eigen::Index i = 0; i < m; ++i) L[i] = out.Lambda_C(i) + out.Lambda_E(i);
  out.complementarity_residual = std::max(residual_C, residual_E);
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
