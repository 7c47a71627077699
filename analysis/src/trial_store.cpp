#include "trial_store.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "impactkit/core/io/system_file.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

using nlohmann::json;

bool FinishedTrials::add(const std::pair<int, int>& key, const json& j) {
  if (done_.contains(key)) return false;
  Digest d;
  d.ok = j.value("status", "") == "ok";
  if (!d.ok) {
    d.message = j.value("message", "");
  } else {
    d.max_increase = j["max_V_increase_relative"].get<double>();
    if (!j["sync_time"].is_null()) d.sync_time = j["sync_time"].get<double>();
    if (key.first == 1) {
      d.V0 = j["V0"];
      d.V_end = j["V_end"];
    } else {
      if (!j["rate"].is_null()) d.rate = j["rate"].get<double>();
      d.inadmissible = j.value("inadmissible_impacts", 0L);
      const auto& env = j["V_envelope"];
      for (std::size_t k = 0; k < env.size() && k < static_cast<std::size_t>(kEnvelopePoints);
           ++k) {
        const double r = env[k];
        const double l = std::clamp(r > 0 ? std::log10(r) : kHistLo, kHistLo, kHistHi);
        ++hist_[k][static_cast<std::size_t>((l - kHistLo) / kHistBin)];
        ++hist_count_[k];
      }
    }
  }
  done_.emplace(key, std::move(d));
  return true;
}

std::string systemContentHash(const core::SystemDescription& system) {
  const std::string text = core::formatSystemFile(system);
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a 64
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

nlohmann::ordered_json studyFingerprint(const core::SystemDescription& base,
                                        const MonteCarloOptions& o, int tpm) {
  nlohmann::ordered_json f;
  f["system"] = base.name;
  f["system-content-hash"] = systemContentHash(base);
  f["trials"] = o.trials;
  f["pairs"] = o.pairs;
  f["t-end"] = o.t_end;
  f["seed"] = o.seed;
  nlohmann::ordered_json box = nlohmann::ordered_json::array();
  for (const auto& [lo, hi] : o.box) box.push_back({lo, hi});
  f["slave-box"] = box;
  f["slave-gauss"] = o.sigma;
  f["center"] = o.center_on_master ? "master" : "slave";
  nlohmann::ordered_json vary = nlohmann::ordered_json::array();
  for (const auto& v : o.vary) vary.push_back({v.key, v.lo, v.hi});
  f["vary"] = vary;
  f["trials-per-master"] = tpm;
  f["sync-tol"] = o.sync_tolerance;
  f["control"] = o.control == NegativeControl::None          ? "none"
                 : o.control == NegativeControl::NewtonSlave ? "newton-slave"
                                                             : "hold-closed";
  if (o.control == NegativeControl::HoldClosed) {
    f["control-contact"] = o.hold_contact;
    f["control-time"] = o.hold_from;
  }
  const auto& s = o.simulation;
  f["integrator"] = core::toString(s.integrator.kind);
  f["method"] = core::toString(s.integrator.method);
  f["rtol"] = s.integrator.rtol;
  f["atol"] = s.integrator.atol;
  f["max-step"] = s.integrator.max_step;
  f["max-internal-steps"] = s.integrator.max_internal_steps;
  f["scheme"] = core::toString(s.integrator.time_stepping.scheme);
  f["step"] = s.integrator.time_stepping.step;
  f["theta"] = s.integrator.time_stepping.theta;
  f["dt-output"] = s.dt_output;
  f["gap-tol"] = s.gap_tolerance;
  f["root-offset"] = s.root_offset;
  f["grazing-guard"] = s.grazing_guard;
  f["contact-velocity-tol"] = s.contact_velocity_tolerance;
  f["zeno-velocity-tol"] = s.zeno_velocity_tolerance;
  f["force-tol"] = s.force_tolerance;
  f["max-events-per-second"] = s.max_events_per_second;
  f["path"] = o.path == MonteCarloPath::Ensemble ? "ensemble" : "per_trial";
  return f;
}

void checkFingerprint(const nlohmann::ordered_json& current, const std::filesystem::path& out,
                      const std::filesystem::path& study_path,
                      const std::filesystem::path& trials_path) {
  std::ifstream in(study_path);
  if (!in) {
    throw laws::InputError(
        "monte_carlo.resume",
        fmt::format("{} has no {}: cannot tell which study {} belongs to (start a new study in "
                    "another directory)",
                    out.string(), study_path.filename().string(), trials_path.filename().string()));
  }
  nlohmann::ordered_json stored;
  try {
    stored = nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception&) {
    throw laws::InputError("monte_carlo.resume",
                           fmt::format("{}: not a JSON study fingerprint", study_path.string()));
  }
  auto text = [](const nlohmann::ordered_json* v) { return v ? v->dump() : "(absent)"; };
  auto differs = [&](const std::string& key, const nlohmann::ordered_json* there,
                     const nlohmann::ordered_json* here) {
    return laws::InputError(
        "monte_carlo.resume",
        fmt::format("{} holds another study: {} is {} there, {} here (see {})", out.string(), key,
                    text(there), text(here), study_path.string()));
  };
  for (const auto& [key, value] : current.items()) {
    const auto it = stored.find(key);
    if (it == stored.end()) throw differs(key, nullptr, &value);
    if (*it != value) throw differs(key, &*it, &value);
  }
  for (const auto& [key, value] : stored.items()) {
    if (!current.contains(key)) throw differs(key, &value, nullptr);
  }
}

}  // namespace impactkit::analysis
