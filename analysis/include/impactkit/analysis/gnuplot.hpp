#pragma once
/// \file
/// \brief Rendering pictures with gnuplot: a script written next to its outputs, run in that
/// directory, so that a reader can edit and re-run it by hand.
///
/// Nothing from a file, a path or an option reaches gnuplot as code: gnuplot is started without
/// a shell (its arguments are fixed), scripts read their data from fixed file names relative to
/// the run directory, and every user text (a system's name, a label built from options) goes
/// into the script only through gnuplotString, single-quoted literals that gnuplot neither
/// evaluates nor substitutes (no backquote, no escape), printed with `noenhanced`.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace impactkit::analysis {

/// `text` as a gnuplot string expression that gnuplot neither evaluates nor substitutes:
/// single-quoted literals (no backquote substitution, no escapes inside single quotes), every
/// control character (newline, CR, tab, ...) replaced by a space, bytes >= 0x80 (UTF-8) kept,
/// and each apostrophe as the constant "'" concatenated between the pieces: it's becomes
/// 'it'."'".'s' (gnuplot 5.4 misparses doubled quotes such as a literal of four quotes). Valid
/// wherever gnuplot takes a string (set title, set label, set xlabel, plot ... title, print);
/// gnuplot prints it as the text itself. Use it with `noenhanced` so that `_ ^ { } @ & ~` are
/// literal too.
[[nodiscard]] std::string gnuplotString(std::string_view text);

/// gnuplot could not be started or failed on a script. The message is one line: the script,
/// the exit status or the reason it did not start, gnuplot's first error line and the log.
class GnuplotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `script` to dir/<name>.gp and runs `gnuplot <name>.gp` in dir (no shell: the program
/// `gnuplot` looked up on PATH, started with that one argument in dir), its stdout and stderr
/// going to dir/<name>.log and its stdin from /dev/null. Throws GnuplotError if gnuplot is
/// missing, cannot be started, is killed or exits non-zero.
void runGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script);

}  // namespace impactkit::analysis
