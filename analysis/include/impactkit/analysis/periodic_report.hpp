#pragma once
/// \file
/// \brief The outputs of `impactkit periodic` (docs/periodic.md): summary.json (the orbit's
/// state, period, events, minimum gaps, Floquet multipliers with |mu| and arg, stability, the
/// Newton history, provenance), orbit.csv (one period sampled) and the phase portrait
/// orbit.png / orbit.svg (q_i against u_i of the coordinate contact 0 acts on most, impacts
/// marked).

#include <filesystem>
#include <string>
#include <vector>

#include "impactkit/analysis/periodic_orbit.hpp"

namespace impactkit::analysis {

/// The files `impactkit periodic` writes in its directory (for prepareOutputDirectory).
[[nodiscard]] std::vector<std::string> periodicOutputFiles();

/// orbit.csv: t,kind,q_1..q_f,u_1..u_f,g_1..g_m (kind: grid, before, after an event).
[[nodiscard]] std::string orbitCsv(const core::LinearLagrangianSystem& system,
                                   const PeriodicOrbit& orbit);

/// summary.json's text. `guess` is the initial guess, `guess_source` how it was obtained.
[[nodiscard]] std::string periodicSummaryJson(const core::LinearLagrangianSystem& system,
                                              const PeriodicOrbit& orbit,
                                              const PeriodicOrbitOptions& options,
                                              const Eigen::VectorXd& guess,
                                              const std::string& guess_source,
                                              const std::string& command_line);

/// The 0-based coordinate the phase portrait shows: the one contact 0 acts on most (0 without
/// contacts).
[[nodiscard]] int portraitCoordinate(const core::LinearLagrangianSystem& system);

/// The gnuplot script of the phase portrait (reads orbit.csv and orbit_events.csv; writes
/// orbit.png and orbit.svg). The title goes in as a gnuplotString literal.
[[nodiscard]] std::string phasePortraitScript(const core::LinearLagrangianSystem& system,
                                              const std::string& title);

/// Writes orbit.csv, orbit_events.csv and summary.json into `dir` (atomically) and, with
/// `figure`, renders the phase portrait (GnuplotError if gnuplot fails).
void writePeriodicOutputs(const std::filesystem::path& dir,
                          const core::LinearLagrangianSystem& system, const PeriodicOrbit& orbit,
                          const PeriodicOrbitOptions& options, const Eigen::VectorXd& guess,
                          const std::string& guess_source, const std::string& command_line,
                          bool figure);

}  // namespace impactkit::analysis
