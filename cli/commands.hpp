#pragma once
// The impactkit subcommands. Each registers its options on a CLI11 subcommand and returns a
// callable that runs it and yields an exit code.

#include <CLI/CLI.hpp>
#include <functional>

namespace impactkit::cli {

using Runner = std::function<int()>;

Runner addImpactCommand(CLI::App& app);
Runner addCertifyCommand(CLI::App& app);
Runner addSimulateCommand(CLI::App& app);
Runner addObserveCommand(CLI::App& app);
Runner addExampleCommand(CLI::App& app);
Runner addMonteCarloCommand(CLI::App& app);
Runner addCheckCommand(CLI::App& app);
Runner addAccuracyCommand(CLI::App& app);
Runner addMeasureCommand(CLI::App& app);
Runner addLyapunovCommand(CLI::App& app);
Runner addPeriodicCommand(CLI::App& app);
Runner addContinueCommand(CLI::App& app);
Runner addRobustnessCommand(CLI::App& app);
Runner addBifurcationCommand(CLI::App& app);
Runner addBasinsCommand(CLI::App& app);

}  // namespace impactkit::cli
