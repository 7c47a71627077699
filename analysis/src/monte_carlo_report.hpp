#pragma once
/// \file
/// \brief The aggregation of a Monte-Carlo study (private to analysis): summary.json,
/// report.md, sync_times.dat, envelope.dat and their figures, from the finished trials alone.

#include "impactkit/analysis/monte_carlo.hpp"
#include "trial_store.hpp"

namespace impactkit::analysis {

/// How the study ran (the "run" block of summary.json; never part of `results`).
struct StudyRun {
  double wall_time_s = 0.0;
  int threads = 1;  ///< per rank
  int ranks = 1;
  const char* path = "ensemble";  ///< "ensemble" or "per_trial"
};

/// Writes summary.json, report.md, the data and (with o.figure) the figures into o.out; returns
/// the outcome. `results` follows from the sorted trials alone, never from timing or order.
MonteCarloOutcome writeStudyReport(const core::SystemDescription& base, const MonteCarloOptions& o,
                                   const FinishedTrials& done, const StudyRun& run_info);

}  // namespace impactkit::analysis
