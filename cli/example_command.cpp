// impactkit example NAME: print a built-in example as a system file (a starting point for your
// own).

#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/core/examples.hpp"
#include "impactkit/core/system_file.hpp"

namespace impactkit::cli {

Runner addExampleCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("example",
                                 "Print a built-in example (double-mass | beam) as a system file");
  auto name = std::make_shared<std::string>();
  cmd->add_option("name", *name, "Example name: double-mass | beam")->required();
  return [name] {
    core::SystemDescription d;
    try {
      d = core::exampleByName(*name);
    } catch (const std::invalid_argument& e) {
      throw BadInput(std::string("example: ") + e.what());
    }
    std::cout << "# impactkit built-in example '" << *name << "' (docs/system-file.md)\n"
              << core::formatSystemFile(d);
    return static_cast<int>(kOk);
  };
}

}  // namespace impactkit::cli
