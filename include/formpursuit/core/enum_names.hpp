#pragma once
/// @file
/// Enum names: the one table of spellings per enum, used by the library (to_string, messages,
/// JSON), by the scenario parser and by the CLI's `--help` and option checks, so that a name
/// is written once.
///
/// An enum E takes part by declaring, in its own header and namespace,
///     constexpr const auto& enum_table(E) { return kENames; }
/// with kENames a std::array<EnumName<E>, N>; the functions below find it by argument-dependent
/// lookup.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace formpursuit {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

/// The spelling of `value` ("" if the table lacks it, which a test of each table excludes).
template <class E>
constexpr std::string_view enum_name(E value) {
  for (const auto& entry : enum_table(E{}))
    if (entry.value == value) return entry.name;
  return {};
}

/// The value spelled `name`, none for an unknown spelling.
template <class E>
constexpr std::optional<E> parse_enum(std::string_view name) {
  for (const auto& entry : enum_table(E{}))
    if (entry.name == name) return entry.value;
  return std::nullopt;
}

/// Every spelling, in the table's order (for CLI11's IsMember and for messages).
template <class E>
std::vector<std::string> enum_names() {
  std::vector<std::string> names;
  for (const auto& entry : enum_table(E{})) names.emplace_back(entry.name);
  return names;
}

/// The spellings joined by `separator`: "bdf|adams".
template <class E>
std::string enum_choices(std::string_view separator = "|") {
  std::string s;
  for (const auto& entry : enum_table(E{})) {
    if (!s.empty()) s += separator;
    s += entry.name;
  }
  return s;
}

}  // namespace formpursuit
