#include "impactkit/laws/impact_law.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "lcp_closed_set.hpp"
#include "lcp_kernel.hpp"
#include "lcp_small_fixed.hpp"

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

// ---------------------------------------------------------------------------------------------
// A closed set of |J| = K <= detail::kMaxClosedFormSize contacts under LcpMethod::Automatic goes
// to the fixed-size kernel (lcp_small_fixed.hpp): J packed into a std::array, G_JJ gathered once
// per impact and shared by both Poisson phases, every loop with a compile-time bound. The laws
// below are written once for both kernels (the closed set as a std::array or a ContactSet).

template <int K>
std::array<int, K> packedIndices(const ContactSet& closed) {
  std::array<int, K> J{};
  for (int a = 0; a < K; ++a) J[a] = closed[a];
  return J;
}

// target = source + G_{:,J} impulse_J over all m contacts, K closed columns.
template <std::size_t N>
void addCoupledChange(const Eigen::Ref<const Eigen::MatrixXd>& G, const std::array<int, N>& J,
                      const double* impulse, const double* source, double* target) {
  constexpr int K = static_cast<int>(N);
  std::array<const double*, K> col{};
  for (int a = 0; a < K; ++a) col[a] = G.data() + J[a] * G.outerStride();
  for (Eigen::Index i = 0; i < G.rows(); ++i) {
    double t = source[i];
    for (int a = 0; a < K; ++a) t += col[a][i] * impulse[a];
    target[i] = t;
  }
}

// full = packed_J on J (sorted), zero elsewhere: one pass, no memset call for a tiny vector.
template <std::size_t N>
void scatter(const std::array<int, N>& J, const double* packed, Eigen::VectorXd& full) {
  constexpr int K = static_cast<int>(N);
  double* f = full.data();
  int a = 0;
  for (Eigen::Index i = 0; i < full.size(); ++i) f[i] = (a < K && J[a] == i) ? packed[a++] : 0.0;
}

// The LCP solve of either closed-set kernel (the general one holds its options).
template <int K>
double solveClosedSet(const detail::SmallFixedLcp<K>& problem, const double* q, double* z,
                      double* w, const LcpOptions& lcp) {
  return problem.solve(q, z, w, lcp);
}
double solveClosedSet(const detail::ClosedSetLcp& problem, const double* q, double* z, double* w,
                      const LcpOptions& /*lcp: held by problem*/) {
  return problem.solve(q, z, w);
}

// Newton (eq. 12) on the k contacts J (a std::array<int, K> for the fixed-size kernel, the
// ContactSet for the general one): the LCP (G_JJ, q_J), q_J = (I + E) gamma-_J, as
// xi_J = G_JJ Lambda_J + q_J; gamma+ = gamma- + G_{:,J} Lambda_J.
template <class Closed, class Problem>
void newtonOnClosedSet(const Eigen::Ref<const Eigen::MatrixXd>& G,
                       const Eigen::Ref<const Eigen::VectorXd>& restitution,
                       const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const Closed& J, int k,
                       const Problem& problem, double* q, double* z, double* w, ImpactOutcome& out,
                       const LcpOptions& lcp) {
  const auto m = gamma_minus.size();
  for (int a = 0; a < k; ++a) q[a] = (1.0 + restitution(J[a])) * gamma_minus(J[a]);
  out.complementarity_residual = solveClosedSet(problem, q, z, w, lcp);
  out.Lambda.resize(m);
  out.gamma_plus.resize(m);
  scatter(J, z, out.Lambda);
  addCoupledChange(G, J, z, gamma_minus.data(), out.gamma_plus.data());
  out.Lambda_C.resize(0);
  out.Lambda_E.resize(0);
  out.gamma_C.resize(0);
}

template <int K>
void newtonClosedForm(const Eigen::Ref<const Eigen::MatrixXd>& G,
                      const Eigen::Ref<const Eigen::VectorXd>& restitution,
                      const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                      const ContactSet& closed, ImpactOutcome& out, const LcpOptions& lcp) {
  const std::array<int, K> J = packedIndices<K>(closed);
  const detail::SmallFixedLcp<K> problem(G, J);
  std::array<double, K> q{}, z{}, w{};
  newtonOnClosedSet(G, restitution, gamma_minus, J, K, problem, q.data(), z.data(), w.data(), out,
                    lcp);
}

// Where gamma+ is summed from. gamma+ = gamma- + G_{:,J} Lambda_J = gamma^C + G_{:,J} Lambda^E_J:
// the same up to round-off; the fixed-size path sums from the input gamma-, the general one from
// gamma^C, and each keeps the bits it has always produced.
enum class GammaPlusFrom { GammaMinus, GammaC };

// Poisson (eqs. 13-14) on the k contacts J (as newtonOnClosedSet), both phases on the one
// gathered G_JJ; s: 5 scratch vectors of k entries (q, Lambda^C, w, Lambda^E, z).
template <GammaPlusFrom kFrom, class Closed, class Problem>
void poissonOnClosedSet(const Eigen::Ref<const Eigen::MatrixXd>& G,
                        const Eigen::Ref<const Eigen::VectorXd>& restitution,
                        const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const Closed& J,
                        int k, const Problem& problem, double* q, double* LC, double* w, double* LE,
                        double* z, ImpactOutcome& out, const LcpOptions& lcp) {
  const auto m = gamma_minus.size();
  out.gamma_plus.resize(m);
  out.gamma_C.resize(m);
  // Compression (eq. 13): LCP (G_JJ, gamma-_J) in Lambda^C_J; gamma^C = gamma- + G_{:,J}
  // Lambda^C_J.
  for (int a = 0; a < k; ++a) q[a] = gamma_minus(J[a]);
  const double residual_C = solveClosedSet(problem, q, LC, w, lcp);
  addCoupledChange(G, J, LC, gamma_minus.data(), out.gamma_C.data());
  // Expansion (eq. 14) in z = Lambda^E_J - E Lambda^C_J: gamma+_J = G_JJ z + q_J with
  // q_J = gamma^C_J + G_JJ E Lambda^C_J.
  for (int a = 0; a < k; ++a) LE[a] = restitution(J[a]) * LC[a];
  for (int a = 0; a < k; ++a) {
    double s = out.gamma_C(J[a]);
    for (int b = 0; b < k; ++b) s += problem(a, b) * LE[b];
    q[a] = s;
  }
  const double residual_E = solveClosedSet(problem, q, z, w, lcp);
  // Lambda^E = E Lambda^C + z; Lambda = Lambda^C + Lambda^E.
  out.Lambda_C.resize(m);
  out.Lambda_E.resize(m);
  out.Lambda.resize(m);
  if constexpr (kFrom == GammaPlusFrom::GammaMinus) {
    double* L = q;  // free now
    for (int a = 0; a < k; ++a) {
      LE[a] += z[a];
      L[a] = LC[a] + LE[a];
    }
    addCoupledChange(G, J, L, gamma_minus.data(), out.gamma_plus.data());
    scatter(J, L, out.Lambda);
  } else {
    for (int a = 0; a < k; ++a) LE[a] += z[a];
    addCoupledChange(G, J, LE, out.gamma_C.data(), out.gamma_plus.data());
  }
  scatter(J, LC, out.Lambda_C);
  scatter(J, LE, out.Lambda_E);
  if constexpr (kFrom == GammaPlusFrom::GammaC) {
    double* L = out.Lambda.data();
    for (Eigen::Index i = 0; i < m; ++i) L[i] = out.Lambda_C(i) + out.Lambda_E(i);
  }
  out.complementarity_residual = std::max(residual_C, residual_E);
}

template <int K>
void poissonClosedForm(const Eigen::Ref<const Eigen::MatrixXd>& G,
                       const Eigen::Ref<const Eigen::VectorXd>& restitution,
                       const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                       const ContactSet& closed, ImpactOutcome& out, const LcpOptions& lcp) {
  const std::array<int, K> J = packedIndices<K>(closed);
  const detail::SmallFixedLcp<K> problem(G, J);
  std::array<double, K> q{}, LC{}, w{}, LE{}, z{};
  poissonOnClosedSet<GammaPlusFrom::GammaMinus>(G, restitution, gamma_minus, J, K, problem,
                                                q.data(), LC.data(), w.data(), LE.data(), z.data(),
                                                out, lcp);
}

// ---------------------------------------------------------------------------------------------
// The laws on any other closed set (or a forced LcpMethod): the LCPs by the general kernel
// (lcp_closed_set.hpp), scratch on the stack up to kSmallLcpCapacity contacts, the workspace above.

void newtonGeneral(const Eigen::Ref<const Eigen::MatrixXd>& G,
                   const Eigen::Ref<const Eigen::VectorXd>& restitution,
                   const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                   ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  const int k = closed.size();
  const detail::ClosedSetLcp problem(G, closed, ws.G_JJ, lcp);
  ClosedSetVectors v(k, 3, ws);
  newtonOnClosedSet(G, restitution, gamma_minus, closed, k, problem, v[0], v[1], v[2], out, lcp);
}

void poissonGeneral(const Eigen::Ref<const Eigen::MatrixXd>& G,
                    const Eigen::Ref<const Eigen::VectorXd>& restitution,
                    const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                    ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  const int k = closed.size();
  const detail::ClosedSetLcp problem(G, closed, ws.G_JJ, lcp);
  ClosedSetVectors v(k, 5, ws);
  poissonOnClosedSet<GammaPlusFrom::GammaC>(G, restitution, gamma_minus, closed, k, problem, v[0],
                                            v[1], v[2], v[3], v[4], out, lcp);
}

// ---------------------------------------------------------------------------------------------
// The opening both laws share: sizes checked, then the fixed-size path for a closed set of at
// most kMaxClosedFormSize contacts under Automatic, the general kernel otherwise.

struct Newton {
  template <int K, class... Args>
  static void fixedSize(Args&&... args) {
    newtonClosedForm<K>(std::forward<Args>(args)...);
  }
  template <class... Args>
  static void general(Args&&... args) {
    newtonGeneral(std::forward<Args>(args)...);
  }
};

struct Poisson {
  template <int K, class... Args>
  static void fixedSize(Args&&... args) {
    poissonClosedForm<K>(std::forward<Args>(args)...);
  }
  template <class... Args>
  static void general(Args&&... args) {
    poissonGeneral(std::forward<Args>(args)...);
  }
};

template <class Law>
void impactOnClosedSet(const Eigen::Ref<const Eigen::MatrixXd>& G,
                       const Eigen::Ref<const Eigen::VectorXd>& restitution,
                       const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                       const ContactSet& closed, ImpactOutcome& out, ImpactWorkspace& ws,
                       const LcpOptions& lcp) {
  checkSizes(G, restitution, gamma_minus, closed);
  const int k = closed.size();
  if (detail::closedFormApplies(k, lcp)) {
    return detail::withClosedFormSize(k, [&](auto K) {
      Law::template fixedSize<decltype(K)::value>(G, restitution, gamma_minus, closed, out, lcp);
    });
  }
  Law::general(G, restitution, gamma_minus, closed, out, ws, lcp);
}

}  // namespace

std::string toString(ImpactLawKind kind) {
  return std::string(enumName(kind, "poisson"));
}

ImpactLawKind impactLawKindFromString(const std::string& name, const std::string& field) {
  if (const auto kind = findEnum<ImpactLawKind>(name)) return *kind;
  throw InputError(field, "unknown impact law '" + name + "' (expected " +
                              enumNameList<ImpactLawKind>(", ", " or ") + ")");
}

void validateImpactLaw(const ImpactLaw& law, int contacts) {
  if (law.restitution.size() != contacts) {
    throw std::invalid_argument("restitution: " + std::to_string(law.restitution.size()) +
                                " coefficients for " + std::to_string(contacts) + " contacts");
  }
  for (int i = 0; i < contacts; ++i) {
    const double e = law.restitution(i);
    if (!std::isfinite(e) || e < 0.0 || e > 1.0) {
      throw std::invalid_argument("restitution[" + std::to_string(i) +
                                  "] = " + detail::numberText(e) + " is outside [0, 1]");
    }
  }
}

void newtonImpact(const Eigen::Ref<const Eigen::MatrixXd>& G,
                  const Eigen::Ref<const Eigen::VectorXd>& restitution,
                  const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                  ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  impactOnClosedSet<Newton>(G, restitution, gamma_minus, closed, out, ws, lcp);
}

void poissonImpact(const Eigen::Ref<const Eigen::MatrixXd>& G,
                   const Eigen::Ref<const Eigen::VectorXd>& restitution,
                   const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                   ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp) {
  impactOnClosedSet<Poisson>(G, restitution, gamma_minus, closed, out, ws, lcp);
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
