#pragma once
// Shared plumbing of the impactkit subcommands: exit codes, the --system/--example choice,
// vector options. Not part of any library's public API.

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "impactkit/core/io/system_file.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/model/validation.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::cli {

/// Exit codes of every subcommand (docs/architecture.md, docs/errors.md): 4 is an I/O or
/// environment failure (an output directory or file that cannot be created or written, a full disk,
/// a stdout that cannot be written), thrown by the libraries as core::IoError and mapped in
/// main.cpp alone. 130/143: interrupted by SIGINT/SIGTERM (cli/interrupt.hpp).
enum ExitCode : int {
  kOk = 0,
  kCheckFailed = 1,
  kBadInput = 2,
  kNumericalFailure = 3,
  kIoFailure = 4,
  kOutOfMemory = 5  ///< std::bad_alloc anywhere: "impactkit: out of memory (<phase>)"
};

/// The longest error line printed (characters): longer messages keep their first
/// kMessageHead and last kMessageTail characters around "... (N characters omitted) ...".
inline constexpr std::size_t kMaxMessageChars = 600;
inline constexpr std::size_t kMessageHead = 400;
inline constexpr std::size_t kMessageTail = 150;

/// A message as one line of at most about kMaxMessageChars characters: line breaks become
/// spaces, the middle of a longer one is replaced by "... (N characters omitted) ...".
[[nodiscard]] std::string oneLine(std::string_view message);

/// What the command is doing ("loading the system", "running", ...): named by the out-of-memory
/// line. Set by the subcommands at each long phase (main thread only).
void setPhase(std::string phase);
[[nodiscard]] const std::string& phase();

/// Bad input found by a subcommand itself (a flag's text, a combination of flags), its message
/// naming the flag: a laws::InputError without field, reported as one line, exit code 2. Input
/// the libraries check is theirs to report (a laws::InputError with a field path, named by its
/// flag through cli/field_flags.cpp).
class BadInput : public laws::InputError {
 public:
  using laws::InputError::InputError;
};

/// The largest --max-file-size [MiB] and --max-dofs: beyond them yaml-cpp's ~100 bytes per entry
/// and the dense f x f factorisations need more memory than a workstation has.
inline constexpr double kMaxFileSizeMiB = 4096.0;
inline constexpr int kMaxDofsOption = 100000;

/// --system FILE | --example NAME, mutually exclusive, one required.
struct SystemSource {
  std::string file;
  std::string example;
  int beam_node = 0;                 ///< --node 1|2 (beam only; 0: the default, 2)
  std::string beam_stop;             ///< --beam-stop fixed|moving (beam only)
  std::optional<int> beam_modes;     ///< --modes N (beam only; none: the default, 3)
  std::optional<int> beam_contacts;  ///< --contacts m (beam only; none: the default, 1)
  /// --max-file-size MiB: the largest system file read (default core::kMaxSystemFileBytes, 32).
  double max_file_mib = static_cast<double>(core::kMaxSystemFileBytes) / (1024.0 * 1024.0);
  /// --max-dofs F: the largest f validated (default core::ValidationOptions::max_dofs, 500).
  int max_dofs = core::ValidationOptions{}.max_dofs;
  /// The beam variant options given, as on the command line (" --node 1 --modes 10"), or "".
  [[nodiscard]] std::string variantString() const;
  void addOptions(CLI::App& app);
  /// --node, --beam-stop, --modes and --contacts alone (addOptions adds them too): `example` takes
  /// them beside its positional name, so that every variant --example can run can be printed as a
  /// file.
  void addVariantOptions(CLI::App& app);
  /// Loads and validates; throws laws::InputError with the file/field in the message.
  [[nodiscard]] core::LinearLagrangianSystem load() const;
  [[nodiscard]] core::SystemDescription loadDescription() const;
  /// Validates and factorises a loaded description; a ValidationError becomes BadInput naming
  /// the file (or the example) before the field.
  [[nodiscard]] core::LinearLagrangianSystem build(core::SystemDescription description) const;
};

/// The system's impact law with the --law and --restitution overrides applied (empty: keep),
/// validated; throws BadInput naming the option.
[[nodiscard]] laws::ImpactLaw impactLawWithOverrides(const core::LinearLagrangianSystem& system,
                                                     const std::string& law_option,
                                                     const std::string& restitution_option);

/// Throws BadInput when an output directory option is empty (`--out ""`): an empty path is
/// bad input (exit 2); a directory that cannot be created or written is an I/O failure (4).
void checkOutOption(const std::string& dir, const std::string& option = "--out");

/// Parses "v1,v2,..." into a vector; throws BadInput naming the option.
[[nodiscard]] Eigen::VectorXd parseVector(const std::string& text, const std::string& option);
/// Parses "lo:hi,..." into (lo, hi) pairs (empty text: none); throws BadInput naming the option.
[[nodiscard]] std::vector<std::pair<double, double>> parseBox(const std::string& text,
                                                              const std::string& option);
/// Parses "i,j,..." into non-negative indices; throws BadInput naming the option.
[[nodiscard]] std::vector<int> parseIndexList(const std::string& text, const std::string& option);

/// "contacts are 0..m-1", or "the system has no contacts" for m = 0 (for messages naming a
/// contact that does not exist).
[[nodiscard]] std::string contactRange(int m);

/// `text` quoted for a POSIX shell: unchanged when it holds only characters no shell treats
/// specially (letters, digits, _ . / : = , + @ % -), else in single quotes, each ' as '\''.
[[nodiscard]] std::string shellQuote(const std::string& text);

/// A command line that reruns `cmd` exactly as parsed, pasteable into a shell: `prefix`, then
/// every option given (in the order the command declares them, except those in `skip`), a flag
/// as its bare name (only when true), a value shell-quoted, a value starting with '-' as
/// --opt=value.
[[nodiscard]] std::string commandLine(const CLI::App& cmd, const std::string& prefix,
                                      const std::vector<std::string>& skip = {});

/// Rewrites "--opt -0.5,0.2" into "--opt=-0.5,0.2" so that a vector value may start with '-'.
[[nodiscard]] std::vector<std::string> joinNegativeValues(int argc, char** argv);

}  // namespace impactkit::cli
