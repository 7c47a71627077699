// impactkit certify: is the impact law maximal monotone (Section 5, Proposition 1)? The options
// are defined here; the run is in the certification plugin (plugin/certify_run.cpp,
// cli/proofs_plugin.hpp), loaded only when certify runs.

#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "proofs_plugin.hpp"

namespace impactkit::cli {

Runner addCertifyCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "certify", "Certify maximal monotonicity of the impact law (Section 5, Proposition 1)");
  auto o = std::make_shared<CertifyOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--law", o->law, "Impact law: newton | poisson (default: the system's)");
  cmd->add_option("--restitution", o->restitution,
                  "Restitution coefficients e1,e2,... in [0, 1] (default: the system's)");
  cmd->add_option("--domain", o->domain,
                  "Pre-impact velocities: switched (all of R^m, eq. 23) | geometric (gamma- <= 0)")
      ->capture_default_str();
  auto* closed = cmd->add_option("--closed", o->closed, "Closed contacts i,j,... (default: all)");
  auto* all = cmd->add_flag("--all-subsets", o->all_subsets, "Certify every nonempty closed set");
  closed->excludes(all);
  all->excludes(closed);
  cmd->add_option("--samples", o->samples, "Random pairs for the sampled checks")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the random pairs (and margin starts)")
      ->capture_default_str();
  cmd->add_flag("--margin", o->margin, "Compute the Ipopt robustness margin of the restitution");
  cmd->add_option("--margin-starts", o->margin_starts, "Ipopt starts per piece for --margin")
      ->capture_default_str();
  cmd->add_flag("--sweep", o->sweep, "Sweep the (eps1, eps2) square (two contacts only)");
  cmd->add_option("--sweep-resolution", o->sweep_resolution,
                  "Grid points per axis of --sweep, in [2, 501]")
      ->capture_default_str();
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr (--sweep)");
  cmd->add_option("--monotonicity-tolerance", o->monotonicity_tolerance,
                  "Monotone iff L_S <= 1 + tol, tol in [0, 1e-6]")
      ->capture_default_str();
  cmd->add_option("--full-dimension-tolerance", o->full_dimension_tolerance,
                  "A piece is full-dimensional iff its inscribed radius (unit box) exceeds tol, in "
                  "(0, 1e-3]")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory (report.md, report.json, sweep.*)")
      ->required();
  return [o] {
    const auto run = reinterpret_cast<CertifyEntry>(proofsPluginSymbol("impactkit_run_certify"));
    return run(*o);
  };
}

}  // namespace impactkit::cli
