// impactkit example [NAME]: print a built-in example as a system file (a starting point for your
// own), with the same variant options as --example NAME (--node, --beam-stop, --modes,
// --contacts); without NAME, list the examples.

#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/io/system_file.hpp"

namespace impactkit::cli {

Runner addExampleCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("example",
                                 "Print a built-in example (double-mass | beam | "
                                 "impact-oscillator) as a system file; without a name, list them");
  auto source = std::make_shared<SystemSource>();
  cmd->add_option(
      "name", source->example,
      "Example name: double-mass | beam | impact-oscillator (none: list the examples on stdout)");
  source->addVariantOptions(*cmd);
  return [source] {
    if (source->example.empty()) {
      if (const std::string variant = source->variantString(); !variant.empty())
        throw BadInput(variant.substr(1, variant.find(' ', 1) - 1) +
                       ": only with the example beam");
      for (const auto& name : core::exampleNames()) std::cout << name << '\n';
      return static_cast<int>(kOk);
    }
    // The same description --example NAME [--node N] [--beam-stop S] runs.
    const core::SystemDescription d = source->loadDescription();
    const std::string variant = source->variantString();
    std::cout << "# impactkit built-in example '" << source->example << "'" << variant
              << " (docs/system-file.md)\n"
              << core::formatSystemFile(d);
    return static_cast<int>(kOk);
  };
}

}  // namespace impactkit::cli
