#pragma once
/// \file
/// \brief Imperfect collision measurements (issue 17): a MeasurementModel (timing jitter,
/// latency, clock quantisation, missed detections, sensor dead time, spurious detections,
/// contact swaps) and corruptEventLog, which turns a true event log chi(t) into the log a
/// sensor would report, with a record of what happened to every true entry. Reproducible from a
/// seed with counter-based random numbers: every draw is a hash of (seed, detection index,
/// purpose), so one detection's perturbation never depends on the draws made before it.
/// docs/robustness.md states the models, the order of operations and what the slave does.

#include <cstdint>
#include <string>
#include <vector>

#include "impactkit/core/io/event_log.hpp"

namespace impactkit::analysis {

enum class JitterKind {
  Gaussian,  ///< N(0, jitter^2)
  Uniform    ///< U(-jitter, +jitter)
};

/// "gaussian" | "uniform"; throws std::invalid_argument otherwise.
[[nodiscard]] JitterKind jitterKindFromString(const std::string& name);
[[nodiscard]] std::string toString(JitterKind kind);

/// The sensor. All times in seconds; the default is the perfect sensor (the identity).
struct MeasurementModel {
  JitterKind jitter_kind = JitterKind::Gaussian;
  double jitter = 0.0;      ///< sigma (Gaussian) or half-width a (Uniform), >= 0
  double latency = 0.0;     ///< constant detection delay d, >= 0
  double clock = 0.0;       ///< sampler period H (times reported at the next tick k H), 0 = off
  double p_miss = 0.0;      ///< probability that an impact detection is dropped, in [0, 1]
  double dead_time = 0.0;   ///< per-contact sensor dead time after a reported impact, >= 0
  double false_rate = 0.0;  ///< rate lambda of spurious impacts (Poisson, 1/s), >= 0
  int false_contact = -1;   ///< contact of the spurious impacts; -1: uniformly random
  double p_swap = 0.0;      ///< probability that an impact is reported on another contact
};

/// Throws std::invalid_argument naming the field ("measurement.jitter: must be ...") unless every
/// parameter is finite and in range for a system with `contacts` contacts (p_swap > 0 needs
/// m >= 2, false_contact must exist).
void validateMeasurementModel(const MeasurementModel& model, int contacts);

/// What happened to one entry of the true log, or where a spurious entry came from.
enum class EventFate {
  Kept,             ///< reported at its true time on its true contact
  Moved,            ///< reported at another time (jitter, latency, clock), same contact
  Swapped,          ///< reported on another contact (and possibly at another time)
  DroppedMiss,      ///< an impact the sensor missed (p_miss)
  DroppedDeadTime,  ///< an impact within the dead time after a reported impact of its contact
  DroppedHorizon,   ///< reported after t_end (the record ends there)
  Spurious          ///< a false detection (no true entry)
};

[[nodiscard]] std::string toString(EventFate fate);

/// One row of the record: a true entry (true_index >= 0) or a spurious one (true_index = -1,
/// t_true NaN, contact_true -1). Dropped entries have t_measured NaN and contact_measured -1.
struct EventRecord {
  long true_index = -1;
  long detection = -1;  ///< the detection (true instant and contact) it belongs to; -1 spurious
  double t_true = 0.0;
  int contact_true = -1;
  core::EventKind kind = core::EventKind::Impact;
  EventFate fate = EventFate::Kept;
  double t_measured = 0.0;
  int contact_measured = -1;
};

struct CorruptedLog {
  core::EventLog measured;           ///< valid for EventLog's checks, readable by observe --events
  std::vector<EventRecord> records;  ///< every true entry in log order, then the spurious ones
  long kept = 0, moved = 0, swapped = 0, missed = 0, dead_time = 0, beyond_horizon = 0,
       spurious = 0;
};

/// The log the sensor reports for `truth` over [0, t_end] (t_end > 0 finite), for the contacts
/// of `truth` (truth.contacts(): the measured log has the same m). Throws std::invalid_argument
/// for a bad model (validateMeasurementModel) or t_end. With the default model the measured log
/// equals the truth entry for entry (same doubles, same CSV bytes). docs/robustness.md states
/// the order of operations.
[[nodiscard]] CorruptedLog corruptEventLog(const core::EventLog& truth,
                                           const MeasurementModel& model, std::uint64_t seed,
                                           double t_end);

/// Latency compensation (observe --latency-compensation D): the measured log shifted by -D, every
/// entry at max(t - D, 0), in the same order, contacts and kinds unchanged. The slave reads its
/// log in order, so shifting the whole log before the run is the same as applying each event at
/// its compensated instant: a compensated instant is never earlier than the slave's current time
/// (the previous entry's instant) because t - D is non-decreasing in t (the rounding of t - D
/// is monotone). An entry whose compensated instant falls before 0 (the slave's start) is
/// applied at t = 0, from the slave's initial state (docs/robustness.md, "Latency
/// compensation"). D = 0 returns the log unchanged (the same doubles). Throws
/// laws::InputError("measurement.latency_compensation") unless D is finite and >= 0.
[[nodiscard]] core::EventLog compensateLatency(const core::EventLog& measured, double D);

/// The record as CSV: "true_index,detection,t_true,contact_true,kind,fate,t_measured,
/// contact_measured", full precision, NaN as "nan".
[[nodiscard]] std::string recordCsv(const CorruptedLog& log);

/// The counter-based uniform draw in [0, 1) of (seed, purpose, index): 53 bits of a SplitMix64
/// hash (analysis::streamSeed). Exposed for the tests.
[[nodiscard]] double counterUniform(std::uint64_t seed, std::uint64_t purpose, std::uint64_t index);

}  // namespace impactkit::analysis
