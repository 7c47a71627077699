#pragma once
/// \file
/// \brief The run's picture, written as a gnuplot script next to trajectory.csv and events.csv
/// (fixed names, read from gnuplot's current directory) and rendered to figure.png and
/// figure.svg. Three panels on one time axis, each with its x label:
///  - DoubleMass (the paper's Figure 3): top V on a log axis, middle q_m and q_s of the
///    coordinate contact 0 acts on most (q_1 for the double mass);
///  - Beam (Figure 5, any observer run with 3 or more degrees of freedom): top the modal
///    energies V_1..V_f (at most kMaxFigureCurves, a note in the figure says how many are left
///    out) and V drawn last, thick and black; middle the gap g_1 of contact 0 (g >= 0: open) of
///    master and slave;
///  - Master / Slave (simulate, observe --events): top the coordinates the contacts act on (rows
///    of W with a nonzero entry), middle the gaps g_j;
///  - bottom, every layout: a strip with one row per contact, a tick at each impact and a
///    triangle at each accumulation point (from events.csv).
/// The title (user text) goes in as a gnuplotString literal with noenhanced.

#include <filesystem>
#include <string>
#include <vector>

#include "impactkit/analysis/observer_result.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

enum class FigureLayout { DoubleMass, Beam, Master, Slave };

/// Curves of one kind per panel at most (modal energies, coordinates, gaps).
inline constexpr int kMaxFigureCurves = 8;

/// The layout for a run: Master for a master-only run, Slave for a slave-only run, Beam for
/// observer runs of systems with 3 or more degrees of freedom, DoubleMass otherwise.
[[nodiscard]] FigureLayout chooseLayout(int dofs, bool has_master, bool has_slave);

/// The 1-based coordinates i with a nonzero entry in row i of W (the ones the contacts act on).
[[nodiscard]] std::vector<int> contactCoordinates(const core::LinearLagrangianSystem& system);

/// The gnuplot script (reads trajectory.csv, whose columns `recorder` names, and events.csv;
/// writes figure.png and figure.svg in the current directory of gnuplot).
[[nodiscard]] std::string figureScript(const core::LinearLagrangianSystem& system,
                                       const ObserverRecorder& recorder, FigureLayout layout,
                                       const std::string& title);

/// Writes `dir`/figure.gp and runs `gnuplot figure.gp` in `dir`. Throws GnuplotError (one line)
/// if gnuplot fails or is missing.
void renderFigure(const std::filesystem::path& dir, const core::LinearLagrangianSystem& system,
                  const ObserverRecorder& recorder, FigureLayout layout, const std::string& title);

}  // namespace impactkit::analysis
