#include "integrators/block_structure.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <iterator>
#include <numeric>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace impactkit::core::detail {

BlockStructure blockStructure(const Eigen::MatrixXd& A) {
  const int n = static_cast<int>(A.rows());
  std::vector<std::vector<int>> deps(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      if (i != j && A(i, j) != 0.0) deps[static_cast<std::size_t>(i)].push_back(j);
    }
  }
  // Tarjan's strongly connected components, iteratively (no recursion depth limit). Tarjan emits
  // a component only after every component it reaches: the emission order is the dependency
  // order wanted (a block depends only on blocks emitted before it).
  std::vector<int> index(static_cast<std::size_t>(n), -1), low(static_cast<std::size_t>(n), 0),
      comp(static_cast<std::size_t>(n), -1);
  std::vector<char> on_stack(static_cast<std::size_t>(n), 0);
  std::vector<int> stack;
  std::vector<std::pair<int, std::size_t>> call;  // (vertex, next dependency to visit)
  BlockStructure s;
  int counter = 0;
  for (int root = 0; root < n; ++root) {
    if (index[static_cast<std::size_t>(root)] >= 0) continue;
    call.emplace_back(root, 0);
    while (!call.empty()) {
      auto& [v, next] = call.back();
      const auto vv = static_cast<std::size_t>(v);
      if (next == 0 && index[vv] < 0) {
        index[vv] = low[vv] = counter++;
        stack.push_back(v);
        on_stack[vv] = 1;
      }
      if (next < deps[vv].size()) {
        const int w = deps[vv][next++];
        const auto ww = static_cast<std::size_t>(w);
        if (index[ww] < 0) {
          call.emplace_back(w, 0);
        } else if (on_stack[ww]) {
          low[vv] = std::min(low[vv], index[ww]);
        }
        continue;
      }
      if (low[vv] == index[vv]) {
        std::vector<int> block;
        int w = -1;
        do {
          w = stack.back();
          stack.pop_back();
          on_stack[static_cast<std::size_t>(w)] = 0;
          comp[static_cast<std::size_t>(w)] = static_cast<int>(s.blocks.size());
          block.push_back(w);
        } while (w != v);
        std::sort(block.begin(), block.end());
        s.blocks.push_back(std::move(block));
      }
      const int done = v;
      call.pop_back();
      if (!call.empty()) {
        const auto parent = static_cast<std::size_t>(call.back().first);
        low[parent] = std::min(low[parent], low[static_cast<std::size_t>(done)]);
      }
    }
  }
  // Closures in dependency order: a block's is itself and the closures of the blocks it uses.
  const std::size_t nb = s.blocks.size();
  s.closure.resize(nb);
  std::vector<int> mark(nb, -1);
  for (std::size_t b = 0; b < nb; ++b) {
    std::vector<int> used;
    for (int v : s.blocks[b]) {
      for (int w : deps[static_cast<std::size_t>(v)]) {
        const int c = comp[static_cast<std::size_t>(w)];
        if (static_cast<std::size_t>(c) != b &&
            mark[static_cast<std::size_t>(c)] != static_cast<int>(b)) {
          mark[static_cast<std::size_t>(c)] = static_cast<int>(b);
          used.push_back(c);
        }
      }
    }
    std::vector<int> cl = s.blocks[b];
    for (int c : used) {
      const auto& other = s.closure[static_cast<std::size_t>(c)];
      cl.insert(cl.end(), other.begin(), other.end());
    }
    std::sort(cl.begin(), cl.end());
    cl.erase(std::unique(cl.begin(), cl.end()), cl.end());
    s.closure[b] = std::move(cl);
  }
  return s;
}

namespace {

/// Sorted union of two sorted index lists.
std::vector<int> unite(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> out;
  out.reserve(a.size() + b.size());
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

double cube(std::size_t k) {
  const auto x = static_cast<double>(k);
  return x * x * x;
}

/// Fills the rows of E on the closed set `cl` from e^{A[cl, cl] t}.
void expOnClosedSet(const Eigen::MatrixXd& A, double t, const std::vector<int>& cl,
                    Eigen::MatrixXd& E, std::vector<char>& row_done) {
  const auto k = static_cast<Eigen::Index>(cl.size());
  Eigen::MatrixXd sub(k, k);
  for (Eigen::Index j = 0; j < k; ++j) {
    for (Eigen::Index i = 0; i < k; ++i)
      sub(i, j) = A(cl[static_cast<std::size_t>(i)], cl[static_cast<std::size_t>(j)]) * t;
  }
  const Eigen::MatrixXd e = sub.exp();
  // Every state of cl belongs to a block whose closure lies inside cl: its row is exact here.
  for (Eigen::Index i = 0; i < k; ++i) {
    const auto r = static_cast<std::size_t>(cl[static_cast<std::size_t>(i)]);
    if (row_done[r]) continue;
    row_done[r] = 1;
    for (Eigen::Index j = 0; j < k; ++j)
      E(static_cast<Eigen::Index>(r), cl[static_cast<std::size_t>(j)]) = e(i, j);
  }
}

}  // namespace

Eigen::MatrixXd blockExp(const Eigen::MatrixXd& A, double t, const BlockStructure& s) {
  const auto n = A.rows();
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, n);
  std::vector<std::size_t> order(s.blocks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return s.closure[a].size() > s.closure[b].size();
  });
  // Closed sets to exponentiate: largest closures first; a closure joins the current set when
  // one Pade on the union costs less (|U|^3) than one on each (blocks that share a large
  // part, e.g. error states driven by one coupled master block), else the set is done and a
  // new one starts. A union of closed sets is closed.
  std::vector<char> row_done(static_cast<std::size_t>(n), 0);
  std::vector<int> current;
  for (std::size_t b : order) {
    if (row_done[static_cast<std::size_t>(s.blocks[b].front())]) continue;
    const auto& cl = s.closure[b];
    if (std::includes(current.begin(), current.end(), cl.begin(), cl.end())) continue;
    std::vector<int> joined = unite(current, cl);
    if (!current.empty() && cube(joined.size()) > cube(current.size()) + cube(cl.size())) {
      expOnClosedSet(A, t, current, E, row_done);
      if (row_done[static_cast<std::size_t>(s.blocks[b].front())]) {
        current.clear();
        continue;
      }
      joined = cl;
    }
    current = std::move(joined);
  }
  if (!current.empty()) expOnClosedSet(A, t, current, E, row_done);
  return E;
}

Eigen::VectorXcd blockEigenvalues(const Eigen::MatrixXd& A, const BlockStructure& s) {
  Eigen::VectorXcd values(A.rows());
  Eigen::Index at = 0;
  for (const auto& block : s.blocks) {
    const auto k = static_cast<Eigen::Index>(block.size());
    Eigen::MatrixXd sub(k, k);
    for (Eigen::Index i = 0; i < k; ++i) {
      for (Eigen::Index j = 0; j < k; ++j)
        sub(i, j) = A(block[static_cast<std::size_t>(i)], block[static_cast<std::size_t>(j)]);
    }
    const Eigen::EigenSolver<Eigen::MatrixXd> eig(sub, false);
    if (eig.info() != Eigen::Success)
      throw std::runtime_error("eigenvalues of a block of the generator did not converge");
    values.segment(at, k) = eig.eigenvalues();
    at += k;
  }
  return values;
}

}  // namespace impactkit::core::detail
