#include "impactkit/laws/impact_law.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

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

// ---------------------------------------------------------------------------------------------
// Closed-form path for small closed sets, |J| = K <= kMaxClosedFormSize (every impact of the
// examples, both Poisson phases included), taken under LcpMethod::Automatic. It is the
// principal pivoting method of lcp.cpp (Murty's least-index rule from the sign-pattern guess
// {a : q_a < 0}) written out for a compile-time K, with the same closed forms per active set
// (Cramer's rule / the symmetric adjugate on the lower triangle, positive definiteness by
// Sylvester's criterion), the same feasibility slack, clipping, residual check and LcpError
// messages. Pivoting, not enumeration: on the benchmark's data it tries 1.50 active sets per
// 3x3 LCP against enumeration's 2.23 (binary order after a wrong guess), the same unique
// solution. What it saves is the generic machinery: G_JJ is gathered and checked once per
// impact into a fixed-size array shared by both Poisson phases, every loop has a compile-time
// bound, and nothing goes through the runtime-size kernel, its scratch set-up or an Eigen
// temporary. The factor of an active block is its closed form (one division), computed when
// the candidate is tried: precomputing the reciprocals of all blocks once per impact was
// measured slower (Poisson m = 2: 61 vs 58 ns), since the expansion phase usually has the empty
// active set and needs no division at all. Results agree with the general kernels to round-off
// (tests/laws/test_impact_law.cpp, suite closed_form_path).

/// Largest closed set solved by the closed-form path (8 candidate active sets).
constexpr int kMaxClosedFormSize = 3;

// Only under Automatic: a forced Enumeration or PrincipalPivoting runs the general kernel the
// caller asked for, which is also what the tests compare the closed forms against.
bool closedFormApplies(int k, const LcpOptions& options) {
  return k >= 1 && k <= kMaxClosedFormSize && options.method == LcpMethod::Automatic;
}

// Calls f(std::integral_constant<int, K>{}) with K = k, for 1 <= k <= kMaxClosedFormSize.
template <class F>
void withClosedFormSize(int k, F&& f) {
  static_assert(kMaxClosedFormSize == 3);
  switch (k) {
    case 1:
      return f(std::integral_constant<int, 1>{});
    case 2:
      return f(std::integral_constant<int, 2>{});
    default:
      return f(std::integral_constant<int, 3>{});
  }
}

template <int K>
class SmallClosedSetLcp {
 public:
  SmallClosedSetLcp(const Eigen::Ref<const Eigen::MatrixXd>& G, const std::array<int, K>& J) {
    bool finite = true;
    for (int b = 0; b < K; ++b) {
      for (int a = 0; a < K; ++a) {
        const double v = G(J[a], J[b]);
        finite = finite && std::isfinite(v);
        g_[a][b] = v;
        amax_ = std::max(amax_, std::abs(v));
      }
    }
    if (!finite) throw LcpError("LCP data contain NaN or Inf (Delassus block G_JJ)");
  }

  [[nodiscard]] double operator()(int a, int b) const { return g_[a][b]; }

  // z solves 0 <= z ⊥ w = G_JJ z + q >= 0; returns the relative natural residual.
  double solve(const double* q, double* z, double* w, const LcpOptions& options) const {
    double qscale = std::numeric_limits<double>::min();
    unsigned guess = 0;
    for (int a = 0; a < K; ++a) {
      if (!std::isfinite(q[a])) throw LcpError("LCP data contain NaN or Inf (velocity vector)");
      if (q[a] < 0.0) guess |= 1U << a;
      qscale = std::max(qscale, std::abs(q[a]));
    }
    const double slack = options.feasibility_tolerance * qscale;
    unsigned S = guess;
    for (int pivots = 1;; ++pivots) {
      evaluate(S, q, z, w);
      int flip = -1;
      for (int a = 0; a < K; ++a) {
        if (((S >> a) & 1U) ? z[a] < -slack : w[a] < -slack) {
          flip = a;
          break;
        }
      }
      if (flip < 0) break;
      if (pivots > options.max_pivots) {
        throw LcpError("principal pivoting did not terminate within " +
                       std::to_string(options.max_pivots) + " pivots (size " + std::to_string(K) +
                       ")");
      }
      S ^= 1U << flip;
    }
    // Clip round-off, recompute w = G_JJ z + q in full, natural residual against the scale.
    double zmax = 0.0;
    for (int a = 0; a < K; ++a) {
      z[a] = std::max(z[a], 0.0);
      zmax = std::max(zmax, z[a]);
    }
    double residual = 0.0;
    for (int a = 0; a < K; ++a) {
      double s = q[a];
      for (int b = 0; b < K; ++b) s += g_[a][b] * z[b];
      w[a] = s;
      residual = std::max(residual, std::abs(std::min(z[a], s)));
    }
    // An exactly complementary pair (the usual case for inactive contacts) needs no division.
    if (residual > 0.0) residual /= std::max(qscale, amax_ * zmax);
    if (!(residual <= options.residual_tolerance)) {
      throw LcpError(
          "LCP solve failed: complementarity residual " + detail::numberText(residual, 3) +
          " exceeds tolerance " + detail::numberText(options.residual_tolerance) + " (size " +
          std::to_string(K) + ", method " + toString(LcpMethod::PrincipalPivoting) + ")");
    }
    return residual;
  }

 private:
  [[noreturn]] static void throwNotPositiveDefinite(int k) {
    throw LcpError("LCP matrix is not positive definite on a principal block of size " +
                   std::to_string(k));
  }

  // z_S = -G_SS^-1 q_S on the active set S (a bit mask), z = 0 off S, w = G_JJ z + q.
  void evaluate(unsigned S, const double* q, double* z, double* w) const {
    std::array<int, K> idx{};
    std::array<double, K> y{};
    int k = 0;
    for (int a = 0; a < K; ++a) {
      z[a] = 0.0;
      if ((S >> a) & 1U) idx[k++] = a;
    }
    if (k == 1) {
      const int i = idx[0];
      if (!(g_[i][i] > 0.0)) throwNotPositiveDefinite(1);
      y[0] = -q[i] / g_[i][i];
    }
    if constexpr (K >= 2) {
      if (k == 2) {
        const int i = idx[0];
        const int j = idx[1];
        const double aii = g_[i][i];
        const double aji = g_[j][i];
        const double ajj = g_[j][j];
        const double det = aii * ajj - aji * aji;
        if (!(aii > 0.0) || !(det > 0.0)) throwNotPositiveDefinite(2);
        const double inv = 1.0 / det;
        y[0] = (-q[i] * ajj + q[j] * aji) * inv;
        y[1] = (-q[j] * aii + q[i] * aji) * inv;
      }
    }
    if constexpr (K == 3) {
      if (k == 3) {
        // Symmetric adjugate of [a b c; b d e; c e f] (lower triangle): one division.
        const double a0 = g_[0][0], b0 = g_[1][0], c0 = g_[2][0];
        const double d0 = g_[1][1], e0 = g_[2][1], f0 = g_[2][2];
        const double c00 = d0 * f0 - e0 * e0;
        const double c01 = c0 * e0 - b0 * f0;
        const double c02 = b0 * e0 - c0 * d0;
        const double c11 = a0 * f0 - c0 * c0;
        const double c12 = b0 * c0 - a0 * e0;
        const double c22 = a0 * d0 - b0 * b0;
        const double det = a0 * c00 + b0 * c01 + c0 * c02;
        if (!(a0 > 0.0) || !(c22 > 0.0) || !(det > 0.0)) throwNotPositiveDefinite(3);
        const double inv = -1.0 / det;
        y[0] = (c00 * q[0] + c01 * q[1] + c02 * q[2]) * inv;
        y[1] = (c01 * q[0] + c11 * q[1] + c12 * q[2]) * inv;
        y[2] = (c02 * q[0] + c12 * q[1] + c22 * q[2]) * inv;
      }
    }
    for (int b = 0; b < k; ++b) z[idx[b]] = y[b];
    for (int a = 0; a < K; ++a) {
      double wa = q[a];
      for (int b = 0; b < k; ++b) wa += g_[a][idx[b]] * y[b];
      w[a] = wa;
    }
  }

  double g_[K][K];
  double amax_ = 0.0;
};

template <int K>
std::array<int, K> packedIndices(const ContactSet& closed) {
  std::array<int, K> J{};
  for (int a = 0; a < K; ++a) J[a] = closed[a];
  return J;
}

// target = source + G_{:,J} impulse_J over all m contacts, K closed columns.
template <int K>
void addCoupledChange(const Eigen::Ref<const Eigen::MatrixXd>& G, const std::array<int, K>& J,
                      const double* impulse, const double* source, double* target) {
  std::array<const double*, K> col{};
  for (int a = 0; a < K; ++a) col[a] = G.data() + J[a] * G.outerStride();
  for (Eigen::Index i = 0; i < G.rows(); ++i) {
    double t = source[i];
    for (int a = 0; a < K; ++a) t += col[a][i] * impulse[a];
    target[i] = t;
  }
}

// full = packed_J on J (sorted), zero elsewhere: one pass, no memset call for a tiny vector.
template <int K>
void scatter(const std::array<int, K>& J, const double* packed, Eigen::VectorXd& full) {
  double* f = full.data();
  int a = 0;
  for (Eigen::Index i = 0; i < full.size(); ++i) f[i] = (a < K && J[a] == i) ? packed[a++] : 0.0;
}

// Newton (eq. 12) on |J| = K: the LCP (G_JJ, (I + E) gamma-_J).
template <int K>
void newtonClosedForm(const Eigen::Ref<const Eigen::MatrixXd>& G,
                      const Eigen::Ref<const Eigen::VectorXd>& restitution,
                      const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                      const ContactSet& closed, ImpactOutcome& out, const LcpOptions& lcp) {
  const auto m = gamma_minus.size();
  const std::array<int, K> J = packedIndices<K>(closed);
  const SmallClosedSetLcp<K> problem(G, J);
  std::array<double, K> q{}, z{}, w{};
  for (int a = 0; a < K; ++a) q[a] = (1.0 + restitution(J[a])) * gamma_minus(J[a]);
  out.complementarity_residual = problem.solve(q.data(), z.data(), w.data(), lcp);
  out.Lambda.resize(m);
  out.gamma_plus.resize(m);
  scatter<K>(J, z.data(), out.Lambda);
  addCoupledChange<K>(G, J, z.data(), gamma_minus.data(), out.gamma_plus.data());
  out.Lambda_C.resize(0);
  out.Lambda_E.resize(0);
  out.gamma_C.resize(0);
}

// Poisson (eqs. 13-14) on |J| = K: both phases on the one cached G_JJ.
template <int K>
void poissonClosedForm(const Eigen::Ref<const Eigen::MatrixXd>& G,
                       const Eigen::Ref<const Eigen::VectorXd>& restitution,
                       const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                       const ContactSet& closed, ImpactOutcome& out, const LcpOptions& lcp) {
  const auto m = gamma_minus.size();
  const std::array<int, K> J = packedIndices<K>(closed);
  const SmallClosedSetLcp<K> problem(G, J);
  std::array<double, K> q{}, LC{}, w{}, LE{}, z{};
  out.gamma_plus.resize(m);
  out.gamma_C.resize(m);
  // Compression (eq. 13): LCP (G_JJ, gamma-_J) in Lambda^C_J; its w is gamma^C_J.
  for (int a = 0; a < K; ++a) q[a] = gamma_minus(J[a]);
  const double residual_C = problem.solve(q.data(), LC.data(), w.data(), lcp);
  addCoupledChange<K>(G, J, LC.data(), gamma_minus.data(), out.gamma_C.data());
  // Expansion (eq. 14) in z = Lambda^E_J - E Lambda^C_J, q_J = gamma^C_J + G_JJ E Lambda^C_J.
  for (int a = 0; a < K; ++a) LE[a] = restitution(J[a]) * LC[a];
  for (int a = 0; a < K; ++a) {
    double s = out.gamma_C(J[a]);
    for (int b = 0; b < K; ++b) s += problem(a, b) * LE[b];
    q[a] = s;
  }
  const double residual_E = problem.solve(q.data(), z.data(), w.data(), lcp);
  std::array<double, K> L{};  // Lambda = Lambda^C + Lambda^E
  for (int a = 0; a < K; ++a) {
    LE[a] += z[a];
    L[a] = LC[a] + LE[a];
  }
  // gamma+ = gamma- + G_{:,J} Lambda_J (= gamma^C + G_{:,J} Lambda^E_J up to round-off), from
  // the input rather than from gamma^C just written.
  addCoupledChange<K>(G, J, L.data(), gamma_minus.data(), out.gamma_plus.data());
  out.Lambda_C.resize(m);
  out.Lambda_E.resize(m);
  out.Lambda.resize(m);
  scatter<K>(J, LC.data(), out.Lambda_C);
  scatter<K>(J, LE.data(), out.Lambda_E);
  scatter<K>(J, L.data(), out.Lambda);
  out.complementarity_residual = std::max(residual_C, residual_E);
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
      throw std::invalid_argument("restitution[" + std::to_string(i) +
                                  "] = " + detail::numberText(e) + " is outside [0, 1]");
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
  if (closedFormApplies(k, lcp)) {
    return withClosedFormSize(k, [&](auto K) {
      newtonClosedForm<decltype(K)::value>(G, restitution, gamma_minus, closed, out, lcp);
    });
  }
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
  if (closedFormApplies(k, lcp)) {
    return withClosedFormSize(k, [&](auto K) {
      poissonClosedForm<decltype(K)::value>(G, restitution, gamma_minus, closed, out, lcp);
    });
  }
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
