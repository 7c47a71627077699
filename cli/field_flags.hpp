#pragma once
// The one table from the libraries' field paths (laws::InputError::field()) to the flags of the
// subcommands (docs/architecture.md, "Errors"). A library names the culprit by its path in its
// options ("integrator.rtol", "monte_carlo.trials", "accuracy.times"); the CLI user knows a flag.

#include <span>
#include <string>
#include <string_view>

namespace impactkit::cli {

/// One row: `field` is named `flag` by `command` (empty: by every subcommand that has no row of
/// its own for the field).
struct FieldFlag {
  std::string_view command;
  std::string_view field;
  std::string_view flag;
};

/// Every row.
[[nodiscard]] std::span<const FieldFlag> fieldFlags();

/// The flag `command` names `field` by, or empty when no row maps it. Several paths joined by
/// ", " ("t_end, dt_output") map part by part ("--t-end, --dt-output"); a part without a row
/// stays as the library named it.
[[nodiscard]] std::string flagForField(std::string_view command, std::string_view field);

}  // namespace impactkit::cli
