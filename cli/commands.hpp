#pragma once
// The impactkit subcommands. Each registers its options on a CLI11 subcommand and returns a
// callable that runs it and yields an exit code.

#include <CLI/CLI.hpp>
#include <functional>

namespace impactkit::cli {

using Runner = std::function<int()>;

Runner addImpactCommand(CLI::App& app);
Runner addExampleCommand(CLI::App& app);

}  // namespace impactkit::cli
