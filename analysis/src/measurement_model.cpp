#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/laws/errors.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "impactkit/analysis/monte_carlo.hpp"

namespace impactkit::analysis {

namespace {

using core::Event;
using core::EventKind;

// The purposes of the counter-based draws: each detection k draws u(seed, purpose, k) for each
// purpose it needs, so no draw depends on how many came before (docs/robustness.md).
constexpr std::uint64_t kJitterA = 0x4a49545441ULL;  // "JITTA"
constexpr std::uint64_t kJitterB = 0x4a49545442ULL;
constexpr std::uint64_t kMiss = 0x4d495353ULL;
constexpr std::uint64_t kSwap = 0x53574150ULL;
constexpr std::uint64_t kSwapTarget = 0x53574154ULL;
constexpr std::uint64_t kFalseGap = 0x46474150ULL;
constexpr std::uint64_t kFalseContact = 0x46434f4eULL;

// The largest expected number of spurious detections (false_rate * t_end): a bound on the work.
constexpr double kMaxExpectedSpurious = 1e7;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void requireNonNegative(double x, const char* field) {
  if (!std::isfinite(x) || x < 0.0)
    throw laws::InputError(std::string("measurement.") + field, "must be a finite number >= 0");
}

void requireProbability(double p, const char* field) {
  if (!std::isfinite(p) || p < 0.0 || p > 1.0)
    throw laws::InputError(std::string("measurement.") + field, "must be in [0, 1]");
}

struct Detection {
  double t = 0.0;
  int contact = 0;
  std::vector<std::size_t> entries;
  bool has_impact = false;      // an Impact or Accumulation entry
  bool has_transition = false;  // a Close or Open entry
  double t_measured = 0.0;
  int contact_measured = 0;
  bool missed = false, dead = false, beyond = false;
};

bool isImpactKind(EventKind k) {
  return k == EventKind::Impact || k == EventKind::Accumulation;
}

}  // namespace

JitterKind jitterKindFromString(const std::string& name) {
  if (name == "gaussian") return JitterKind::Gaussian;
  if (name == "uniform") return JitterKind::Uniform;
  throw laws::InputError("measurement.jitter_kind",
                         "unknown jitter kind '" + name + "' (known: gaussian, uniform)");
}

std::string toString(JitterKind kind) {
  return kind == JitterKind::Gaussian ? "gaussian" : "uniform";
}

std::string toString(EventFate fate) {
  switch (fate) {
    case EventFate::Kept:
      return "kept";
    case EventFate::Moved:
      return "moved";
    case EventFate::Swapped:
      return "swapped";
    case EventFate::DroppedMiss:
      return "missed";
    case EventFate::DroppedDeadTime:
      return "dead_time";
    case EventFate::DroppedHorizon:
      return "beyond_horizon";
    case EventFate::Spurious:
      return "spurious";
  }
  return "unknown";
}

double counterUniform(std::uint64_t seed, std::uint64_t purpose, std::uint64_t index) {
  return static_cast<double>(streamSeed(seed, purpose, index) >> 11) * 0x1.0p-53;
}

void validateMeasurementModel(const MeasurementModel& m, int contacts) {
  requireNonNegative(m.jitter, "jitter");
  requireNonNegative(m.latency, "latency");
  requireNonNegative(m.clock, "clock");
  requireProbability(m.p_miss, "p_miss");
  requireNonNegative(m.dead_time, "dead_time");
  requireNonNegative(m.false_rate, "false_rate");
  requireProbability(m.p_swap, "p_swap");
  if (m.p_swap > 0.0 && contacts < 2)
    throw laws::InputError("measurement.p_swap", "needs at least 2 contacts (the system has " +
                                                     std::to_string(contacts) + ")");
  if (m.false_contact < -1 || m.false_contact >= contacts)
    throw laws::InputError("measurement.false_contact",
                           "contact " + std::to_string(m.false_contact) + " does not exist (" +
                               (contacts == 0 ? std::string("the system has no contacts")
                                              : "contacts are 0.." + std::to_string(contacts - 1)) +
                               "; -1: random)");
  if (m.false_rate > 0.0 && contacts < 1)
    throw laws::InputError("measurement.false_rate", "the system has no contacts");
}

CorruptedLog corruptEventLog(const core::EventLog& truth, const MeasurementModel& model,
                             std::uint64_t seed, double t_end) {
  const int m = truth.contacts();
  validateMeasurementModel(model, m);
  if (!std::isfinite(t_end) || !(t_end > 0.0))
    throw laws::InputError("measurement.t_end", "must be a finite number > 0");
  if (model.false_rate * t_end > kMaxExpectedSpurious)
    throw laws::InputError("measurement.false_rate",
                           "false_rate * t_end above 1e7 expected spurious detections");
  const auto& ev = truth.events();

  // Detections: the entries of one true instant and one contact (an impact, the Zeno cut's
  // impact + accumulation + close, an opening, ...) are seen as one and perturbed as one.
  std::vector<Detection> det;
  std::vector<long> det_of(ev.size(), -1);
  for (std::size_t i = 0; i < ev.size();) {
    std::size_t j = i;
    const std::size_t first_det = det.size();
    while (j < ev.size() && ev[j].t == ev[i].t) {
      std::size_t d = first_det;
      while (d < det.size() && det[d].contact != ev[j].contact) ++d;
      if (d == det.size()) {
        det.emplace_back();
        det.back().t = ev[j].t;
        det.back().contact = ev[j].contact;
      }
      det[d].entries.push_back(j);
      if (isImpactKind(ev[j].kind))
        det[d].has_impact = true;
      else
        det[d].has_transition = true;
      det_of[j] = static_cast<long>(d);
      ++j;
    }
    i = j;
  }

  // 1-3: jitter, latency, clock (a time moved before 0 is reported at 0).
  for (std::size_t k = 0; k < det.size(); ++k) {
    auto& d = det[k];
    double jit = 0.0;
    if (model.jitter > 0.0) {
      const auto kk = static_cast<std::uint64_t>(k);
      if (model.jitter_kind == JitterKind::Gaussian) {
        const double u1 = 1.0 - counterUniform(seed, kJitterA, kk);  // in (0, 1]
        const double u2 = counterUniform(seed, kJitterB, kk);
        jit = model.jitter * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
      } else {
        jit = model.jitter * (2.0 * counterUniform(seed, kJitterA, kk) - 1.0);
      }
    }
    double t = d.t + jit + model.latency;
    if (t < 0.0) t = 0.0;
    if (model.clock > 0.0) t = std::ceil(t / model.clock) * model.clock;
    d.t_measured = t;
    d.contact_measured = d.contact;
  }
  // Close/Open order per contact: an instant that jitter moved before its predecessor's is
  // reported at the predecessor's (a running maximum in the true order), so closures and
  // openings still alternate.
  {
    std::vector<double> last(static_cast<std::size_t>(m), -std::numeric_limits<double>::infinity());
    for (auto& d : det) {
      if (!d.has_transition) continue;
      double& l = last[static_cast<std::size_t>(d.contact)];
      d.t_measured = std::max(d.t_measured, l);
      l = d.t_measured;
    }
  }
  // The record ends at t_end.
  for (auto& d : det) d.beyond = d.t_measured > t_end;
  // 4: missed impacts.
  for (std::size_t k = 0; k < det.size(); ++k) {
    auto& d = det[k];
    if (d.has_impact && !d.beyond &&
        counterUniform(seed, kMiss, static_cast<std::uint64_t>(k)) < model.p_miss)
      d.missed = true;
  }
  // 5: dead time, per contact, in measured time order: an impact within dead_time after the last
  // reported impact of its contact is dropped (a dropped one does not restart the dead time).
  if (model.dead_time > 0.0) {
    for (int c = 0; c < m; ++c) {
      std::vector<std::size_t> idx;
      for (std::size_t k = 0; k < det.size(); ++k) {
        if (det[k].contact == c && det[k].has_impact && !det[k].beyond && !det[k].missed)
          idx.push_back(k);
      }
      std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
        return det[a].t_measured < det[b].t_measured;
      });
      bool have_last = false;
      double last = 0.0;
      for (std::size_t k : idx) {
        if (have_last && det[k].t_measured - last < model.dead_time) {
          det[k].dead = true;
        } else {
          have_last = true;
          last = det[k].t_measured;
        }
      }
    }
  }
  // 6: contact swaps of the reported impacts (the impact entries only; closures and openings
  // stay on their contact).
  if (model.p_swap > 0.0) {
    for (std::size_t k = 0; k < det.size(); ++k) {
      auto& d = det[k];
      if (!d.has_impact || d.beyond || d.missed || d.dead) continue;
      const auto kk = static_cast<std::uint64_t>(k);
      if (counterUniform(seed, kSwap, kk) >= model.p_swap) continue;
      const int j = std::min(m - 2, static_cast<int>(counterUniform(seed, kSwapTarget, kk) *
                                                     static_cast<double>(m - 1)));
      d.contact_measured = j < d.contact ? j : j + 1;
    }
  }

  CorruptedLog out;
  struct Reported {
    double t;
    std::size_t key;
    Event event;
  };
  std::vector<Reported> reported;
  out.records.reserve(ev.size());
  for (std::size_t i = 0; i < ev.size(); ++i) {
    const auto& d = det[static_cast<std::size_t>(det_of[i])];
    EventRecord r;
    r.true_index = static_cast<long>(i);
    r.detection = det_of[i];
    r.t_true = ev[i].t;
    r.contact_true = ev[i].contact;
    r.kind = ev[i].kind;
    const bool impact = isImpactKind(ev[i].kind);
    if (d.beyond || (impact && (d.missed || d.dead))) {
      r.fate = d.beyond   ? EventFate::DroppedHorizon
               : d.missed ? EventFate::DroppedMiss
                          : EventFate::DroppedDeadTime;
      r.t_measured = kNaN;
      r.contact_measured = -1;
      ++(d.beyond ? out.beyond_horizon : d.missed ? out.missed : out.dead_time);
    } else {
      Event e = ev[i];
      e.t = d.t_measured;
      if (impact && d.contact_measured != d.contact) {
        e.contact = d.contact_measured;
        e.gamma_minus = kNaN;  // the reported contact's velocities are unknown
        e.gamma_plus = kNaN;
        r.fate = EventFate::Swapped;
        ++out.swapped;
      } else if (e.t != ev[i].t) {
        r.fate = EventFate::Moved;
        ++out.moved;
      } else {
        r.fate = EventFate::Kept;
        ++out.kept;
      }
      r.t_measured = e.t;
      r.contact_measured = e.contact;
      reported.push_back({e.t, i, e});
    }
    out.records.push_back(r);
  }
  // 7: spurious impacts, a Poisson process of rate false_rate on [0, t_end] (the n-th gap from
  // draw n), on the given or a random contact, reported at the next clock tick.
  if (model.false_rate > 0.0) {
    double t = 0.0;
    for (std::uint64_t n = 0;; ++n) {
      t += -std::log(1.0 - counterUniform(seed, kFalseGap, n)) / model.false_rate;
      if (t > t_end) break;
      double tm = t;
      if (model.clock > 0.0) tm = std::ceil(tm / model.clock) * model.clock;
      if (tm > t_end) break;
      const int c = model.false_contact >= 0
                        ? model.false_contact
                        : std::min(m - 1, static_cast<int>(counterUniform(seed, kFalseContact, n) *
                                                           static_cast<double>(m)));
      EventRecord r;
      r.true_index = -1;
      r.detection = -1;
      r.t_true = kNaN;
      r.contact_true = -1;
      r.kind = EventKind::Impact;
      r.fate = EventFate::Spurious;
      r.t_measured = tm;
      r.contact_measured = c;
      out.records.push_back(r);
      ++out.spurious;
      reported.push_back({tm, ev.size() + static_cast<std::size_t>(n),
                          Event{tm, c, EventKind::Impact, kNaN, kNaN}});
    }
  }
  // Time order; at equal times the true log's order, spurious entries last.
  std::stable_sort(reported.begin(), reported.end(), [](const Reported& a, const Reported& b) {
    return a.t < b.t || (a.t == b.t && a.key < b.key);
  });
  out.measured = core::EventLog(m);
  for (const auto& r : reported) out.measured.append(r.event);
  return out;
}

std::string recordCsv(const CorruptedLog& log) {
  std::ostringstream os;
  os << "true_index,detection,t_true,contact_true,kind,fate,t_measured,contact_measured\n";
  os << std::setprecision(17);
  for (const auto& r : log.records) {
    os << r.true_index << ',' << r.detection << ',' << r.t_true << ',' << r.contact_true << ','
       << core::toString(r.kind) << ',' << toString(r.fate) << ',' << r.t_measured << ','
       << r.contact_measured << '\n';
  }
  return os.str();
}

core::EventLog compensateLatency(const core::EventLog& measured, double D) {
  if (!(std::isfinite(D) && D >= 0.0))
    throw laws::InputError("measurement.latency_compensation", "must be a finite number >= 0");
  if (D == 0.0) return measured;
  core::EventLog out(measured.contacts());
  for (core::Event e : measured.events()) {
    e.t = std::max(e.t - D, 0.0);
    out.append(e);  // times stay non-decreasing, Close/Open pairing unchanged
  }
  return out;
}

}  // namespace impactkit::analysis
