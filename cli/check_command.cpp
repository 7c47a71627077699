// impactkit check: every claim of the paper checked on one system, in one report. The options
// are defined here; the run is in the certification plugin (plugin/check_run.cpp,
// cli/proofs_plugin.hpp), loaded only when check runs.

#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "proofs_plugin.hpp"

namespace impactkit::cli {

Runner addCheckCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "check", "Check every claim of the paper numerically on one system (report.md, report.json)");
  auto o = std::make_shared<CheckOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--t-end", o->suite.t_end,
                  "Horizon of the master, observer and Theorem 1 runs [s]")
      ->capture_default_str();
  cmd->add_option("--samples", o->suite.samples,
                  "Sampled impacts and pairs for the impact-law checks")
      ->capture_default_str();
  cmd->add_option("--seed", o->suite.seed, "Seed of every random draw")->capture_default_str();
  cmd->add_option("--only", o->only, "Run only these checks (comma-separated names)");
  cmd->add_option("--out", o->out, "Output directory (report.md, report.json, pictures)")
      ->required();
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--force", o->force,
                "Run although the observer run's estimated output (above 1 GiB) or work (above "
                "1e8 integrator steps) exceeds the limits of docs/simulation.md");
  return [o] {
    const auto run = reinterpret_cast<CheckEntry>(proofsPluginSymbol("impactkit_run_check"));
    return run(*o);
  };
}

}  // namespace impactkit::cli
