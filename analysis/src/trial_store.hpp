#pragma once
/// \file
/// \brief The trial store of a Monte-Carlo study (private to analysis): FinishedTrials (what the
/// aggregate keeps of the lines of trials.jsonl), the study's fingerprint study.json and its
/// check on --resume (checkFingerprint, used by every study through study_runner.cpp).

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "impactkit/analysis/monte_carlo.hpp"

namespace impactkit::analysis {

constexpr int kEnvelopePoints = 101;
// log10(V / V0) histogram for the envelope: bins of 0.05 decades on [-40, 2].
constexpr double kHistLo = -40.0, kHistHi = 2.0, kHistBin = 0.05;

/// What the aggregate needs of the finished lines of trials.jsonl, kept instead of the lines
/// themselves (each carries a V envelope of kEnvelopePoints values): per (kind, index) a few
/// numbers, and the envelope histograms summed as lines arrive. Integer counts and the sorted
/// per-trial values make `results` independent of the order of arrival; memory is ~50 bytes per
/// trial (the sync times and rates the exact quantiles need) plus the fixed histograms.
class FinishedTrials {
 public:
  struct Digest {
    bool ok = false;
    double sync_time = NAN, rate = NAN;  // NaN: null in the line
    double max_increase = 0.0;           // max_V_increase_relative
    double V0 = 0.0, V_end = 0.0;        // pairs
    long inadmissible = 0;
    std::string message;  // failed trials only
  };

  FinishedTrials()
      : hist_(kEnvelopePoints,
              std::vector<int>(static_cast<std::size_t>((kHistHi - kHistLo) / kHistBin) + 1, 0)),
        hist_count_(kEnvelopePoints, 0) {}

  [[nodiscard]] bool contains(const std::pair<int, int>& key) const { return done_.contains(key); }
  /// Keeps the digest of one line (kind 0 trial, 1 pair); false if (kind, index) is there.
  bool add(const std::pair<int, int>& key, const nlohmann::json& j);
  /// Ordered by (kind, index).
  [[nodiscard]] const std::map<std::pair<int, int>, Digest>& digests() const { return done_; }
  [[nodiscard]] const std::vector<std::vector<int>>& histograms() const { return hist_; }
  [[nodiscard]] const std::vector<int>& histogramCounts() const { return hist_count_; }

 private:
  std::map<std::pair<int, int>, Digest> done_;
  std::vector<std::vector<int>> hist_;  // per envelope point: counts of log10(V/V0) bins
  std::vector<int> hist_count_;
};

/// "fnv1a64:<16 hex digits>": the FNV-1a 64 hash of the system's canonical text, the
/// "system-content-hash" of every study's fingerprint.
[[nodiscard]] std::string systemContentHash(const core::SystemDescription& system);

/// Everything that changes the study's results: the system (its canonical text, hashed) and
/// every option, under the names of the CLI flags (tpm: the effective trials per master). Stored
/// as study.json; --resume refuses a directory whose study.json differs.
[[nodiscard]] nlohmann::ordered_json studyFingerprint(const core::SystemDescription& base,
                                                      const MonteCarloOptions& o, int tpm);

/// --resume: study_path (in `out`) must hold `current`; throws std::invalid_argument naming the
/// first field that differs, with both values.
void checkFingerprint(const nlohmann::ordered_json& current, const std::filesystem::path& out,
                      const std::filesystem::path& study_path,
                      const std::filesystem::path& trials_path);

}  // namespace impactkit::analysis
