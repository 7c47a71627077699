#pragma once
/// \file
/// \brief The outputs of `impactkit continue` (docs/periodic.md, "Reading branches.csv"):
/// branches.csv (one row per point, written as the continuation goes), summary.json (every
/// special point, the branches, the options, provenance) and the figure branches.png /
/// branches.svg (parameter against the orbit's norm, stable solid, unstable dashed, special
/// points marked and labelled).

#include <filesystem>
#include <string>
#include <vector>

#include "impactkit/analysis/continuation.hpp"

namespace impactkit::analysis {

/// The files `impactkit continue` writes in its directory (for prepareOutputDirectory).
[[nodiscard]] std::vector<std::string> continuationOutputFiles();

/// branches.csv's header for a state of n = 2f entries: exactly
/// `branch,point,parameter,period_multiple,norm,stable,x_0..x_{n-1},mu_0_re,mu_0_im,...,
/// mu_{n-1}_re,mu_{n-1}_im,event`.
[[nodiscard]] std::string branchesCsvHeader(int n);
/// One row (with its newline); `stable` is 1 or 0, `event` eventLabel(point.event).
[[nodiscard]] std::string branchesCsvRow(const ContinuationPoint& point);

/// summary.json's text.
[[nodiscard]] std::string continuationSummaryJson(const std::string& system_name,
                                                  const ContinuationOptions& options,
                                                  const ContinuationResult& result,
                                                  const std::string& command_line);

/// The gnuplot script of the figure, its data inline (datablocks): one curve per stretch of
/// constant stability of each branch (solid stable, dashed unstable, a colour per period
/// multiple), the special points marked and labelled. Writes branches.png and branches.svg.
[[nodiscard]] std::string continuationFigureScript(const ContinuationResult& result,
                                                   const std::string& parameter_label,
                                                   const std::string& title);

}  // namespace impactkit::analysis
