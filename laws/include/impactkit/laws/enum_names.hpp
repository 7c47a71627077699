#pragma once
/// \file
/// \brief Enum names in one place: one constexpr table of {value, name} pairs per enum and the
/// generic look-ups both ways, with the "known: ..." list of an error generated from the table.
///
/// An enum takes part by declaring, in its own namespace (found by argument-dependent lookup),
///     constexpr auto enumNames(MyEnum) { return std::array{EnumName<MyEnum>{MyEnum::A, "a"}, ...};
///     }
/// next to the enum. Then enumName(value) gives the name, findEnum<MyEnum>(text) the value or
/// nothing, and enumFromName<MyEnum>(text, what, field) the value or throws
/// laws::InputError with that field, "<field>: unknown <what> 'text' (known: a, b, c)" (no
/// "<field>: " when field is empty). laws is the bottom module, so every module can use it.

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "impactkit/laws/errors.hpp"

namespace impactkit::laws {

/// One row of an enum's name table.
template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

/// The name of `value` in its table, `fallback` for a value the table does not list.
template <class E>
[[nodiscard]] constexpr std::string_view enumName(E value, std::string_view fallback = "unknown") {
  for (const auto& row : enumNames(E{})) {
    if (row.value == value) return row.name;
  }
  return fallback;
}

/// The value named `text` (exact, case-sensitive match), nothing if no row has that name.
template <class E>
[[nodiscard]] constexpr std::optional<E> findEnum(std::string_view text) {
  for (const auto& row : enumNames(E{})) {
    if (row.name == text) return row.value;
  }
  return std::nullopt;
}

/// Every name of E in table order, joined by `separator`, the last two by `last_separator`:
/// "a, b, c" by default, "a or b" with last_separator " or ".
template <class E>
[[nodiscard]] std::string enumNameList(std::string_view separator = ", ",
                                       std::string_view last_separator = ", ") {
  const auto table = enumNames(E{});
  std::string list;
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (i > 0) list += i + 1 == table.size() ? last_separator : separator;
    list += table[i].name;
  }
  return list;
}

/// The value named `text`; otherwise throws laws::InputError (field `field`)
/// "<field>: unknown <what> '<text>' (known: <enumNameList<E>()>)", without "<field>: " when
/// `field` is empty.
template <class E>
[[nodiscard]] E enumFromName(std::string_view text, std::string_view what,
                             std::string_view field = {}) {
  if (const auto value = findEnum<E>(text)) return *value;
  std::string message = "unknown ";
  message += what;
  message += " '";
  message += text;
  message += "' (known: " + enumNameList<E>() + ")";
  throw InputError(std::string(field), std::move(message));
}

}  // namespace impactkit::laws
