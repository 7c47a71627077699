#include "cli_support.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cctype>
#include <charconv>

#include <cmath>
#include <sstream>
#include <string_view>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/io/system_file.hpp"
#include "interrupt.hpp"

namespace impactkit::cli {

namespace {
std::string& phaseStorage() {
  static std::string p = "parsing the command line";
  return p;
}
}  // namespace

void setPhase(std::string phase) {
  phaseStorage() = std::move(phase);
}

const std::string& phase() {
  return phaseStorage();
}

std::string oneLine(std::string_view message) {
  std::string out(message);
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  if (out.size() <= kMaxMessageChars) return out;
  const std::size_t omitted = out.size() - kMessageHead - kMessageTail;
  return out.substr(0, kMessageHead) + " ... (" + std::to_string(omitted) +
         " characters omitted) ... " + out.substr(out.size() - kMessageTail);
}

void SystemSource::addOptions(CLI::App& app) {
  auto* sys = app.add_option("--system", file, "System file (YAML or JSON, docs/system-file.md)");
  auto* ex = app.add_option("--example", example,
                            "Built-in example: double-mass | beam | impact-oscillator");
  sys->excludes(ex);
  ex->excludes(sys);
  app.add_option("--max-file-size", max_file_mib,
                 "Largest --system file read [MiB], in (0, 4096] (docs/system-file.md: about 15 MB "
                 "for f = 500)")
      ->capture_default_str();
  app.add_option("--max-dofs", max_dofs,
                 "Largest number of degrees of freedom f accepted, in 1..100000 (load and "
                 "factorisation grow as f^2..f^3: 8.5 s at f = 500, docs/system-file.md)")
      ->capture_default_str();
  addVariantOptions(app);
}

void SystemSource::addVariantOptions(CLI::App& app) {
  app.add_option("--node", beam_node,
                 "Beam only: the node of mode 3 carrying the support, 1 (x_c/l = 0.504) or 2 "
                 "(0.868, default)");
  app.add_option(
      "--beam-stop", beam_stop,
      "Beam only: fixed (in space, the frame moves in the gap; default) | moving (with the frame)");
  app.add_option(
      "--modes", beam_modes,
      "Beam only: Galerkin modes N, 1..500 (default 3, the paper's; docs/system-file.md)");
  app.add_option(
      "--contacts", beam_contacts,
      "Beam only: supports m, 1..64 (default 1, the paper's at a node of mode 3; m >= 2: "
      "evenly over x/l in [0.5, 0.95])");
}

std::string SystemSource::variantString() const {
  std::string variant;
  if (beam_node != 0) variant += " --node " + std::to_string(beam_node);
  if (!beam_stop.empty()) variant += " --beam-stop " + beam_stop;
  if (beam_modes) variant += " --modes " + std::to_string(*beam_modes);
  if (beam_contacts) variant += " --contacts " + std::to_string(*beam_contacts);
  return variant;
}

core::SystemDescription SystemSource::loadDescription() const {
  setPhase("loading the system");
  const LoadPhase interruptible;
  if (file.empty() && example.empty())
    throw BadInput("one of --system FILE or --example NAME is required");
  if (example == "beam" || !variantString().empty()) {
    core::ExampleVariant variant;
    variant.node = beam_node;
    variant.beam_stop = beam_stop;
    variant.modes = beam_modes;
    variant.contacts = beam_contacts;
    return core::exampleByName(example, variant);  // "example.node" ... name the flags
  }
  // core::SystemFileError names the file and line; an unknown example is field "example".
  if (!(max_file_mib > 0.0 && max_file_mib <= kMaxFileSizeMiB)) {
    throw BadInput(fmt::format("--max-file-size: {:g} (must be in (0, {:g}] MiB)", max_file_mib,
                               kMaxFileSizeMiB));
  }
  if (max_dofs < 1 || max_dofs > kMaxDofsOption) {
    throw BadInput(fmt::format("--max-dofs: {} (must be in 1..{})", max_dofs, kMaxDofsOption));
  }
  if (!file.empty()) {
    return core::readSystemFile(
        file, static_cast<std::uintmax_t>(std::floor(max_file_mib * 1024.0 * 1024.0)),
        "--max-file-size raises it");
  }
  return core::exampleByName(example);
}

core::LinearLagrangianSystem SystemSource::load() const {
  setPhase("loading the system");
  return build(loadDescription());
}

core::LinearLagrangianSystem SystemSource::build(core::SystemDescription d) const {
  setPhase("validating and factorising the system");
  const LoadPhase interruptible;
  try {
    if (d.dofs() > max_dofs) {
      // Before validation: the limit is the CLI's option (core names ValidationOptions::max_dofs).
      throw BadInput(fmt::format(
          "{}: M: {} degrees of freedom, above the limit of {} (--max-dofs raises it; the load "
          "and factorisation grow as f^2..f^3, docs/system-file.md)",
          file.empty() ? "example " + example : file, d.dofs(), max_dofs));
    }
    core::ValidationOptions validation;
    validation.max_dofs = max_dofs;
    return core::LinearLagrangianSystem(std::move(d), validation);
  } catch (const core::ValidationError& e) {
    throw BadInput((file.empty() ? "example " + example : file) + ": " + e.what());
  }
}

laws::ImpactLaw impactLawWithOverrides(const core::LinearLagrangianSystem& system,
                                       const std::string& law_option,
                                       const std::string& restitution_option) {
  laws::ImpactLaw law = system.impactLaw();
  if (!law_option.empty()) law.kind = laws::impactLawKindFromString(law_option, "impact_law.kind");
  if (!restitution_option.empty())
    law.restitution = parseVector(restitution_option, "--restitution");
  try {
    laws::validateImpactLaw(law, system.contacts());
  } catch (const std::invalid_argument& e) {
    throw BadInput(std::string("--restitution: ") + e.what());
  }
  return law;
}

void checkOutOption(const std::string& dir, const std::string& option) {
  if (dir.empty()) throw BadInput(option + ": empty path (an output directory is required)");
}

Eigen::VectorXd parseVector(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    double v = 0.0;
    const char* first = item.data();
    const char* last = item.data() + item.size();
    while (first < last && std::isspace(static_cast<unsigned char>(*first))) ++first;
    if (first < last && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (item.empty() || ec != std::errc() || ptr != last) {
      throw BadInput(option + ": '" + item + "' is not a number (expected v1,v2,...)");
    }
    if (!std::isfinite(v)) throw BadInput(option + ": '" + item + "' is not finite");
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

std::vector<std::pair<double, double>> parseBox(const std::string& text,
                                                const std::string& option) {
  std::vector<std::pair<double, double>> box;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    const auto colon = item.find(':');
    if (colon == std::string::npos) throw BadInput(option + ": '" + item + "' is not lo:hi");
    const auto lo = parseVector(item.substr(0, colon), option);
    const auto hi = parseVector(item.substr(colon + 1), option);
    box.emplace_back(lo(0), hi(0));
  }
  return box;
}

std::string contactRange(int m) {
  if (m <= 0) return "the system has no contacts";
  return "contacts are 0.." + std::to_string(m - 1);
}

std::vector<int> parseIndexList(const std::string& text, const std::string& option) {
  std::vector<int> out;
  if (text.empty()) return out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    int v = 0;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() || v < 0) {
      throw BadInput(option + ": '" + item + "' is not a contact index (expected i,j,... from 0)");
    }
    out.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string shellQuote(const std::string& text) {
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 ||
           std::string_view("_./:=,+@%-").find(c) != std::string_view::npos;
  });
  if (plain) return text;
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string commandLine(const CLI::App& cmd, const std::string& prefix,
                        const std::vector<std::string>& skip) {
  std::string line = prefix;
  for (const auto* opt : cmd.get_options()) {
    const std::string name = opt->get_name();
    if (opt->count() == 0 || name == "--help" ||
        std::find(skip.begin(), skip.end(), name) != skip.end())
      continue;
    if (opt->get_expected_max() == 0) {  // a flag: its name when true, nothing when false
      if (opt->as<bool>()) line += " " + name;
      continue;
    }
    for (const auto& value : opt->results()) {
      if (!opt->nonpositional()) {
        line += " " + shellQuote(value);
      } else if (!value.empty() && value[0] == '-') {
        line += " " + shellQuote(name + "=" + value);
      } else {
        line += " " + name + " " + shellQuote(value);
      }
    }
  }
  return line;
}

std::vector<std::string> joinNegativeValues(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const auto& a = args[i];
    const bool is_long_option =
        a.size() > 2 && a.rfind("--", 0) == 0 && a.find('=') == std::string::npos;
    if (is_long_option && i + 1 < args.size()) {
      const auto& next = args[i + 1];
      if (next.size() >= 2 && next[0] == '-' &&
          (std::isdigit(static_cast<unsigned char>(next[1])) || next[1] == '.')) {
        out.push_back(a + "=" + next);
        ++i;
        continue;
      }
    }
    out.push_back(a);
  }
  return out;
}

}  // namespace impactkit::cli
