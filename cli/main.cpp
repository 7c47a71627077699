// impactkit: the command line. Thin subcommands; library exceptions become exit codes
// (0 ok, 1 a check failed, 2 bad input, 3 numerical failure), each error one line on stderr.

#include <CLI/CLI.hpp>
#include <iostream>
#include <map>
#include <new>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/laws/lcp.hpp"
#include "impactkit/version.hpp"

int main(int argc, char** argv) {
  using namespace impactkit::cli;
  CLI::App app{"impactkit: impact oscillators, impact laws and the collision-time observer"};
  app.set_version_flag("--version", std::string(impactkit::kVersion));
  app.require_subcommand(1);
  std::map<std::string, Runner> runners;
  runners["impact"] = addImpactCommand(app);
  runners["certify"] = addCertifyCommand(app);
  runners["simulate"] = addSimulateCommand(app);
  runners["observe"] = addObserveCommand(app);
  runners["example"] = addExampleCommand(app);
  runners["montecarlo"] = addMonteCarloCommand(app);
  runners["check"] = addCheckCommand(app);
  runners["accuracy"] = addAccuracyCommand(app);

  if (argc > 1 && argv[1][0] != '-' && !runners.contains(argv[1])) {
    std::string known;
    for (const auto& [name, runner] : runners) {
      if (!known.empty()) known += ", ";
      known += name;
    }
    std::cerr << "impactkit: error: unknown subcommand '" << argv[1] << "' (known: " << known
              << ")\n";
    return kBadInput;
  }
  auto args = joinNegativeValues(argc, argv);
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  try {
    app.parse(static_cast<int>(cargs.size()), cargs.data());
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "impactkit: error: " << oneLine(e.what()) << '\n';
    return kBadInput;
  }
  try {
    for (const auto* sub : app.get_subcommands()) return runners.at(sub->get_name())();
  } catch (const BadInput& e) {
    std::cerr << "impactkit: error: " << oneLine(e.what()) << '\n';
    return kBadInput;
  } catch (const impactkit::laws::LcpError& e) {
    std::cerr << "impactkit: numerical failure: " << oneLine(e.what()) << '\n';
    return kNumericalFailure;
  } catch (const std::invalid_argument& e) {
    std::cerr << "impactkit: error: " << oneLine(e.what()) << '\n';
    return kBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "impactkit: out of memory: " << app.get_subcommands().front()->get_name() << ", "
              << phase() << '\n';
    return kOutOfMemory;
  } catch (const std::exception& e) {
    std::cerr << "impactkit: failure: " << oneLine(e.what()) << '\n';
    return kNumericalFailure;
  }
  return kOk;
}
