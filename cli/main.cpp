// impactkit: the command line. Thin subcommands; library exceptions become exit codes
// (0 ok, 1 a check failed, 2 bad input, 3 numerical failure, 4 I/O or environment failure,
// 5 out of memory), each error one line on stderr: every exception a subcommand throws reaches
// the one handler here, which hands it to describeCurrentException (error_report.cpp).

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>

#include "cli_support.hpp"
#include "commands.hpp"
#include "error_report.hpp"
#include "impactkit/version.hpp"

namespace {

using namespace impactkit::cli;

constexpr const char* kExitCodes =
    "Exit codes: 0 ok, 1 a check failed, 2 bad input, 3 numerical failure, 4 I/O or environment "
    "failure (an output directory or file that cannot be created or written, a full disk, an "
    "unwritable stdout, gnuplot missing or failing), 5 out of memory, 130/143 interrupted by "
    "SIGINT/SIGTERM.";

/// What each subcommand's exit code says about its verdict (the --help footer).
const std::map<std::string, std::string>& verdicts() {
  static const std::map<std::string, std::string> v{
      {"impact",
       "A kinematically inconsistent outcome is a result, not an error: exit 0 "
       "(kinematically_consistent in the JSON on stdout)."},
      {"certify",
       "The verdict is a result, not an error: 'monotone' and 'NOT monotone' both exit "
       "0; read it on stdout or in report.json."},
      {"check",
       "Exit 1 when a check fails; not_applicable (the theorem's assumptions fail on "
       "this system) counts as neither pass nor fail."},
      {"simulate",
       "Exit 3 when the run cannot continue (partial output, summary.json status "
       "incomplete); 130/143 when interrupted (status interrupted)."},
      {"observe",
       "Exit 3 when the run cannot continue (partial output, summary.json status "
       "incomplete); 130/143 when interrupted (status interrupted)."},
      {"montecarlo",
       "Exit 0 whatever fraction synchronises (a failed trial is recorded in "
       "trials.jsonl); 130/143 when interrupted (--resume continues)."},
      {"accuracy",
       "A configuration that fails is a row status in accuracy.csv, not an error: "
       "exit 0."},
      {"example", "Exit 0; 4 when stdout cannot be written."},
      {"lyapunov",
       "Exit 0; 130/143 when interrupted (checkpoint.json keeps the work, --resume continues); 3 "
       "when the master run or its tangent fails."},
      {"measure",
       "Exit 0; 2 for a bad model, log or system; 3 when the master run fails; 4 when a file "
       "cannot be written."},
      {"periodic",
       "Exit 0 with the orbit; 2 for bad input (a system without periodic forcing); 3 when "
       "Newton fails or the orbit grazes (the last iterate and its residual in the message); "
       "130/143 when interrupted."},
      {"continue",
       "Exit 0 when the branches end (at a bound, a grazing, max points or a failed step: the "
       "reason in summary.json); 2 for bad input; 3 when the first orbit is not found; 130/143 "
       "when interrupted (branches.csv and summary.json keep the points so far)."},
      {"bifurcation",
       "Exit 0 (a parameter value whose run fails is recorded in values.jsonl and "
       "summary.json); 130/143 when interrupted (--resume continues)."},
      {"basins",
       "Exit 0 (a cell whose run fails is recorded as failed in cells.csv); 130/143 when "
       "interrupted (--resume continues)."},
  };
  return v;
}

int runCommand(CLI::App& app, std::map<std::string, Runner>& runners, int argc, char** argv) {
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
  // --version / -V before any subcommand: CLI11 would first insist on a subcommand.
  for (int i = 1; i < argc && argv[i][0] == '-'; ++i) {
    const std::string a = argv[i];
    if (a == "--version" || a == "-V") {
      std::cout << "impactkit " << impactkit::kVersion << '\n';
      return kOk;
    }
  }
  auto args = joinNegativeValues(argc, argv);
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  try {
    app.parse(static_cast<int>(cargs.size()), cargs.data());
  } catch (const CLI::Success& e) {  // --help, --help-all, --version: printed by CLI11, exit 0
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "impactkit: error: " << oneLine(e.what()) << '\n';
    return kBadInput;
  }
  const std::string command = app.get_subcommands().front()->get_name();
  try {
    return runners.at(command)();
  } catch (...) {
    const ErrorReport r = describeCurrentException(command);
    std::cerr << r.line << '\n';
    return r.exit_code;
  }
}

/// stdout is the machine output of several commands: a write that failed (a full disk, a closed
/// pipe's EPIPE, /dev/full) must not end in exit 0. Flushes and checks the stream state.
int checkStdout(int code) {
  errno = 0;
  std::cout.flush();
  const bool stream_bad = !std::cout;
  const bool flush_failed = std::fflush(stdout) != 0 || std::ferror(stdout) != 0;
  if (!stream_bad && !flush_failed) return code;
  const int err = errno;
  if (code != kOk && code != kCheckFailed) return code;  // its own error line is out already
  std::cerr << "impactkit: I/O error: cannot write to stdout"
            << (err != 0 ? std::string(": ") + std::strerror(err) : std::string()) << '\n';
  return kIoFailure;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"impactkit: impact oscillators, impact laws and the collision-time observer"};
  app.set_version_flag("-V,--version", std::string("impactkit ") + impactkit::kVersion);
  app.require_subcommand(1);
  app.footer(kExitCodes);
  std::map<std::string, Runner> runners;
  runners["impact"] = addImpactCommand(app);
  runners["certify"] = addCertifyCommand(app);
  runners["simulate"] = addSimulateCommand(app);
  runners["observe"] = addObserveCommand(app);
  runners["example"] = addExampleCommand(app);
  runners["montecarlo"] = addMonteCarloCommand(app);
  runners["check"] = addCheckCommand(app);
  runners["accuracy"] = addAccuracyCommand(app);
  runners["measure"] = addMeasureCommand(app);
  runners["lyapunov"] = addLyapunovCommand(app);
  runners["periodic"] = addPeriodicCommand(app);
  runners["continue"] = addContinueCommand(app);
  runners["robustness"] = addRobustnessCommand(app);
  runners["bifurcation"] = addBifurcationCommand(app);
  runners["basins"] = addBasinsCommand(app);
  for (const auto& [name, verdict] : verdicts())
    app.get_subcommand(name)->footer(std::string(kExitCodes) + "\n" + verdict);
  return checkStdout(runCommand(app, runners, argc, argv));
}
