#include "impactkit/analysis/lyapunov_spectrum.hpp"

#include <fmt/format.h>

#include <Eigen/Householder>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <functional>

#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A double as JSON that survives non-finite values (nlohmann writes them as null): finite
/// numbers as numbers (shortest round-trip form), the others as "-inf", "inf", "nan".
nlohmann::json number(double x) {
  if (std::isfinite(x)) return x;
  if (std::isnan(x)) return "nan";
  return x > 0 ? "inf" : "-inf";
}

double fromNumber(const nlohmann::json& j) {
  if (j.is_number()) return j.get<double>();
  const auto s = j.get<std::string>();
  if (s == "-inf") return -kInf;
  if (s == "inf") return kInf;
  return kNaN;
}

nlohmann::json numbers(const Eigen::Ref<const Eigen::VectorXd>& v) {
  auto a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(number(v(i)));
  return a;
}

Eigen::VectorXd fromNumbers(const nlohmann::json& a) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v(static_cast<Eigen::Index>(i)) = fromNumber(a[i]);
  return v;
}

}  // namespace

Eigen::MatrixXd initialBasis(int n, int k) {
  // Entries of a fixed quasi-random matrix (sin of incommensurate arguments), orthonormalised:
  // generic, so that no column starts inside an invariant subspace the dynamics never leaves (a
  // coordinate basis would: the beam's mode 3 is decoupled from a support at its node).
  Eigen::MatrixXd X(n, k);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j)
      X(i, j) =
          std::sin(1.0 + 0.7548776662 * (i + 1) + 0.5698402910 * (j + 1) * (j + 2) + 0.1 * i * j);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(X);
  return qr.householderQ() * Eigen::MatrixXd::Identity(n, k);
}

void LyapunovOptions::check(int dimension) const {
  auto bad = [](const std::string& field, const std::string& message) {
    return laws::InputError(field, message);
  };
  if (!std::isfinite(transient) || transient < 0)
    throw bad("lyapunov.transient", fmt::format("{} must be finite and >= 0", transient));
  if (!std::isfinite(t_end) || t_end <= transient)
    throw bad("t_end", fmt::format("{} must be finite and > the transient {}", t_end, transient));
  if (exponents < 0 || exponents > dimension)
    throw bad("lyapunov.exponents",
              fmt::format("{} must be in 1..{} (the tangent space's dimension 2f; 0: all)",
                          exponents, dimension));
  if (!std::isfinite(renormalise) || renormalise <= 0)
    throw bad("lyapunov.renormalise", fmt::format("{} must be finite and > 0", renormalise));
  if (windows < 2) throw bad("lyapunov.windows", fmt::format("{} must be >= 2", windows));
  if (finite_time_intervals < 1)
    throw bad("lyapunov.finite_time_intervals",
              fmt::format("{} must be >= 1", finite_time_intervals));
  if (histogram_bins < 1)
    throw bad("lyapunov.histogram_bins", fmt::format("{} must be >= 1", histogram_bins));
  if (!(capture_rank_tolerance > 0 && capture_rank_tolerance < 1))
    throw bad("lyapunov.capture_rank_tolerance",
              fmt::format("{} must be in (0, 1)", capture_rank_tolerance));
  // 1e8 intervals: a bound on work (and memory of the finite-time exponents) no run should need.
  const double n = (t_end - transient) / renormalise;
  if (n > 1e8)
    throw bad(
        "lyapunov.renormalise",
        fmt::format("{} gives {:.3g} intervals over the horizon (at most 1e8)", renormalise, n));
  if (static_cast<double>(intervals()) < windows)
    throw bad("lyapunov.windows",
              fmt::format("{} windows need at least as many intervals of {} s after the "
                          "transient; the horizon has {}",
                          windows, renormalise, intervals()));
}

std::size_t LyapunovOptions::intervals() const {
  // Whole intervals, the last one shortened to end at t_end; a remainder below 1e-9 of an interval
  // (round-off of the division) does not make one of its own.
  const double n = (t_end - transient) / renormalise;
  return static_cast<std::size_t>(std::max(1.0, std::ceil(n - 1e-9)));
}

double kaplanYorkeDimension(const Eigen::VectorXd& exponents) {
  std::vector<double> l(exponents.data(), exponents.data() + exponents.size());
  std::sort(l.begin(), l.end(), std::greater<>());
  double partial = 0.0;
  for (std::size_t j = 0; j < l.size(); ++j) {
    if (partial + l[j] < 0) {
      // j exponents have a non-negative sum, the (j+1)-th makes it negative.
      return static_cast<double>(j) + (std::isinf(l[j]) ? 0.0 : partial / std::abs(l[j]));
    }
    partial += l[j];
  }
  return static_cast<double>(l.size());
}

LyapunovSpectrum::LyapunovSpectrum(const LyapunovOptions& options, int dimension)
    : o_(options), n_(dimension) {
  o_.check(dimension);
  k_ = o_.exponents == 0 ? n_ : o_.exponents;
  total_ = o_.intervals();
  in_transient_ = o_.transient > 0;
  Q_ = initialBasis(n_, k_);
  sums_ = Eigen::VectorXd::Zero(k_);
  window_sums_ = Eigen::MatrixXd::Zero(k_, o_.windows);
  window_start_.assign(static_cast<std::size_t>(o_.windows), kNaN);
  window_end_.assign(static_cast<std::size_t>(o_.windows), kNaN);
  killed_.assign(static_cast<std::size_t>(k_), false);
  killed_at_.assign(static_cast<std::size_t>(k_), kNaN);
  killed_window_.assign(static_cast<std::size_t>(k_), -1);
}

bool LyapunovSpectrum::done() const {
  return !in_transient_ && interval_ >= total_;
}

bool LyapunovSpectrum::step(TangentStepper& stepper) {
  if (done()) return false;
  double t_next;
  if (in_transient_) {
    t_next = std::min(t_ + o_.renormalise, o_.transient);
    if (o_.transient - t_next < 1e-9 * o_.renormalise) t_next = o_.transient;
  } else {
    t_next = interval_ + 1 == total_
                 ? o_.t_end
                 : o_.transient + static_cast<double>(interval_ + 1) * o_.renormalise;
  }
  const TangentAdvance adv = stepper.advance(t_next, Q_);
  if (!Q_.allFinite()) {
    throw laws::NumericalError(
        fmt::format("lyapunov: the tangent map over [{}, {}] is not finite", t_, t_next));
  }
  events_ += adv.events;
  if (adv.capture) ++captures_;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(Q_);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(k_).triangularView<Eigen::Upper>();
  Eigen::MatrixXd Qn = qr.householderQ() * Eigen::MatrixXd::Identity(n_, k_);
  Eigen::VectorXd logs(k_);
  const double r_max = R.diagonal().cwiseAbs().maxCoeff();
  const double dt = t_next - t_;
  const int w = in_transient_
                    ? -1
                    : static_cast<int>((interval_ * static_cast<std::size_t>(o_.windows)) / total_);
  for (int i = 0; i < k_; ++i) {
    const double r = R(i, i);
    if (r < 0) Qn.col(i) = -Qn.col(i);
    const double a = std::abs(r);
    const bool lost = a == 0.0 || (adv.capture && a <= o_.capture_rank_tolerance * r_max);
    const auto iu = static_cast<std::size_t>(i);
    if (lost && !killed_[iu]) {
      killed_[iu] = true;
      killed_at_[iu] = t_next;
      killed_window_[iu] = in_transient_ ? 0 : w;
    }
    logs(i) = killed_[iu] ? -kInf : std::log(a);
  }
  Q_ = std::move(Qn);
  if (!in_transient_) {
    const auto wu = static_cast<std::size_t>(w);
    if (std::isnan(window_start_[wu])) window_start_[wu] = t_;
    window_end_[wu] = t_next;
    for (int i = 0; i < k_; ++i) {
      if (killed_[static_cast<std::size_t>(i)]) {
        sums_(i) = -kInf;
        window_sums_(i, w) = -kInf;
      } else {
        sums_(i) += logs(i);
        window_sums_(i, w) += logs(i);
      }
    }
    sum_log_det_ += adv.log_det_saltation;
    trace_integral_ += adv.trace_integral;
    summed_events_ += adv.events;
    // Finite-time largest exponent over blocks of finite_time_intervals intervals.
    ft_sum_ += logs(0);
    ft_duration_ += dt;
    ft_killed_ = ft_killed_ || std::isinf(logs(0));
    if (++ft_count_ == o_.finite_time_intervals) {
      if (ft_killed_) {
        ++ft_minus_inf_;
      } else {
        finite_time_.push_back(ft_sum_ / ft_duration_);
      }
      ft_sum_ = ft_duration_ = 0.0;
      ft_count_ = 0;
      ft_killed_ = false;
    }
    ++interval_;
  }
  t_ = t_next;
  if (in_transient_ && t_ >= o_.transient) in_transient_ = false;
  return true;
}

LyapunovRunning LyapunovSpectrum::running() const {
  LyapunovRunning r;
  r.t = t_;
  r.interval = interval_;
  r.intervals = total_;
  r.events = events_;
  const double d = t_ - o_.transient;
  r.estimates = d > 0 ? Eigen::VectorXd(sums_ / d) : Eigen::VectorXd::Constant(k_, kNaN);
  for (int i = 0; i < k_; ++i)
    if (killed_[static_cast<std::size_t>(i)]) r.estimates(i) = -kInf;
  return r;
}

LyapunovResult LyapunovSpectrum::result() const {
  LyapunovResult r;
  const double d = t_ - o_.transient;
  r.exponents = sums_ / d;
  r.uncertainty = Eigen::VectorXd::Constant(k_, kNaN);
  const int W = o_.windows;
  r.windows = Eigen::MatrixXd::Constant(k_, W, kNaN);
  r.window_start = window_start_;
  r.window_end = window_end_;
  for (int w = 0; w < W; ++w) {
    const double len =
        window_end_[static_cast<std::size_t>(w)] - window_start_[static_cast<std::size_t>(w)];
    if (!(len > 0)) continue;  // not reached yet
    for (int i = 0; i < k_; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      r.windows(i, w) = killed_[iu] && w >= killed_window_[iu] ? -kInf : window_sums_(i, w) / len;
    }
  }
  // Windows reached (all of them once done).
  int reached = 0;
  while (reached < W && !std::isnan(window_start_[static_cast<std::size_t>(reached)])) ++reached;
  for (int i = 0; i < k_; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    if (killed_[iu]) {
      r.exponents(i) = -kInf;
      continue;
    }
    if (reached < 2) continue;
    const Eigen::VectorXd x = r.windows.row(i).head(reached).transpose();
    const double mean = x.mean();
    const double var = (x.array() - mean).square().sum() / (reached - 1);
    r.uncertainty(i) = std::sqrt(var / reached);
  }
  r.killed = killed_;
  r.killed_at = killed_at_;
  r.sum = r.exponents.sum();  // -inf if one is (no +inf can occur)
  r.kaplan_yorke = kaplanYorkeDimension(r.exponents);
  r.sum_log_det_saltation = sum_log_det_;
  r.trace_integral = trace_integral_;
  r.liouville_sum = (trace_integral_ + sum_log_det_) / d;
  r.events = events_;
  r.summed_events = summed_events_;
  r.captures = captures_;
  r.finite_time = finite_time_;
  r.finite_time_minus_inf = ft_minus_inf_;
  r.finite_time_duration = o_.finite_time_intervals * o_.renormalise;
  const int bins = o_.histogram_bins;
  r.histogram_counts.assign(static_cast<std::size_t>(bins), 0);
  if (!finite_time_.empty()) {
    const auto [lo_it, hi_it] = std::minmax_element(finite_time_.begin(), finite_time_.end());
    double lo = *lo_it, hi = *hi_it;
    if (hi - lo <= 1e-12 * std::max(1.0, std::abs(hi))) {  // one value: a bin of width 1e-6
      lo -= 0.5e-6 * std::max(1.0, std::abs(lo));
      hi += 0.5e-6 * std::max(1.0, std::abs(hi));
    }
    for (int b = 0; b <= bins; ++b) r.histogram_edges.push_back(lo + (hi - lo) * b / bins);
    for (double x : finite_time_) {
      auto b = static_cast<int>((x - lo) / (hi - lo) * bins);
      b = std::clamp(b, 0, bins - 1);
      ++r.histogram_counts[static_cast<std::size_t>(b)];
    }
  }
  return r;
}

nlohmann::json LyapunovSpectrum::state() const {
  nlohmann::json s;
  s["n"] = n_;
  s["k"] = k_;
  s["t"] = t_;
  s["in_transient"] = in_transient_;
  s["interval"] = interval_;
  auto q = nlohmann::json::array();
  for (int j = 0; j < k_; ++j) q.push_back(numbers(Q_.col(j)));
  s["Q_columns"] = q;
  s["sums"] = numbers(sums_);
  auto ws = nlohmann::json::array();
  for (int w = 0; w < o_.windows; ++w) ws.push_back(numbers(window_sums_.col(w)));
  s["window_sums"] = ws;
  auto vec = [](const std::vector<double>& v) {
    auto a = nlohmann::json::array();
    for (double x : v) a.push_back(number(x));
    return a;
  };
  s["window_start"] = vec(window_start_);
  s["window_end"] = vec(window_end_);
  s["killed"] = killed_;
  s["killed_at"] = vec(killed_at_);
  s["killed_window"] = killed_window_;
  s["sum_log_det"] = number(sum_log_det_);
  s["trace_integral"] = trace_integral_;
  s["events"] = events_;
  s["summed_events"] = summed_events_;
  s["captures"] = captures_;
  s["ft_sum"] = number(ft_sum_);
  s["ft_duration"] = ft_duration_;
  s["ft_count"] = ft_count_;
  s["ft_killed"] = ft_killed_;
  s["finite_time"] = vec(finite_time_);
  s["ft_minus_inf"] = ft_minus_inf_;
  return s;
}

void LyapunovSpectrum::restore(const nlohmann::json& s) {
  try {
    if (s.at("n").get<int>() != n_ || s.at("k").get<int>() != k_) {
      throw laws::InputError("lyapunov.resume",
                             fmt::format("the checkpoint has {} exponents in dimension {}, this "
                                         "run {} in {}",
                                         s.at("k").get<int>(), s.at("n").get<int>(), k_, n_));
    }
    t_ = s.at("t").get<double>();
    in_transient_ = s.at("in_transient").get<bool>();
    interval_ = s.at("interval").get<std::size_t>();
    for (int j = 0; j < k_; ++j) Q_.col(j) = fromNumbers(s.at("Q_columns").at(j));
    sums_ = fromNumbers(s.at("sums"));
    for (int w = 0; w < o_.windows; ++w)
      window_sums_.col(w) = fromNumbers(s.at("window_sums").at(w));
    auto vec = [](const nlohmann::json& a) {
      std::vector<double> v;
      for (const auto& x : a) v.push_back(fromNumber(x));
      return v;
    };
    window_start_ = vec(s.at("window_start"));
    window_end_ = vec(s.at("window_end"));
    killed_ = s.at("killed").get<std::vector<bool>>();
    killed_at_ = vec(s.at("killed_at"));
    killed_window_ = s.at("killed_window").get<std::vector<int>>();
    sum_log_det_ = fromNumber(s.at("sum_log_det"));
    trace_integral_ = s.at("trace_integral").get<double>();
    events_ = s.at("events").get<std::size_t>();
    summed_events_ = s.at("summed_events").get<std::size_t>();
    captures_ = s.at("captures").get<std::size_t>();
    ft_sum_ = fromNumber(s.at("ft_sum"));
    ft_duration_ = s.at("ft_duration").get<double>();
    ft_count_ = s.at("ft_count").get<int>();
    ft_killed_ = s.at("ft_killed").get<bool>();
    finite_time_ = vec(s.at("finite_time"));
    ft_minus_inf_ = s.at("ft_minus_inf").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    throw laws::InputError(
        "lyapunov.resume",
        fmt::format("the checkpoint's spectrum state is damaged ({})", e.what()));
  }
  if (static_cast<int>(window_start_.size()) != o_.windows ||
      static_cast<int>(killed_.size()) != k_) {
    throw laws::InputError("lyapunov.resume", "the checkpoint's spectrum state has other sizes");
  }
}

}  // namespace impactkit::analysis
