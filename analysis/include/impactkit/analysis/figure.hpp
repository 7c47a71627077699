#pragma once
/// \file
/// \brief The run's picture, written as a gnuplot script next to trajectory.csv and rendered to
/// figure.png and figure.svg:
///  - DoubleMass (the paper's Figure 3): top V on a log axis, bottom q_m1 and q_s1;
///  - Beam (Figure 5): top V and V_1..V_3 on a log axis, bottom the displacement at the support
///    (the gap g of contact 1) of master and slave;
///  - Master: the master alone (simulate): positions and gaps.

#include <filesystem>
#include <string>

#include "impactkit/analysis/observer_result.hpp"

namespace impactkit::analysis {

enum class FigureLayout { DoubleMass, Beam, Master, Slave };

/// The layout for a run: Master for a master-only run, Slave for a slave-only run, Beam for
/// observer runs of systems with 3 or more degrees of freedom, DoubleMass otherwise.
[[nodiscard]] FigureLayout chooseLayout(int dofs, bool has_master, bool has_slave);

/// The gnuplot script (reads `data_file`, writes figure.png and figure.svg in the current
/// directory of gnuplot).
[[nodiscard]] std::string figureScript(const ObserverRecorder& recorder, FigureLayout layout,
                                       const std::string& title, const std::string& data_file);

/// Writes `dir`/figure.gp and runs `gnuplot figure.gp` in `dir`. Throws std::runtime_error
/// (with gnuplot's exit status) if gnuplot fails or is missing.
void renderFigure(const std::filesystem::path& dir, const ObserverRecorder& recorder,
                  FigureLayout layout, const std::string& title);

}  // namespace impactkit::analysis
