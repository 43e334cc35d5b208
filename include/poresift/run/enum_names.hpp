#pragma once
// The names an enum's values have in files, on the command line and in Python: one table per enum,
// next to the enum, that every front end reads, so that "--floor wall" and floor="wall" are one
// spelling and a refusal lists the same allowed names everywhere.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace poresift::run {

template <class E>
struct NamedValue {
  std::string_view name;
  E value;
};

template <class E, std::size_t N>
constexpr std::optional<E> parse_name(const std::array<NamedValue<E>, N>& table, std::string_view name) noexcept {
  for (const auto& entry : table)
    if (entry.name == name) return entry.value;
  return std::nullopt;
}

template <class E, std::size_t N>
constexpr std::string_view name_of(const std::array<NamedValue<E>, N>& table, E value) noexcept {
  for (const auto& entry : table)
    if (entry.value == value) return entry.name;
  return {};
}

// "remove, reenter, wall": what a refusal lists as allowed.
template <class E, std::size_t N>
std::string allowed_names(const std::array<NamedValue<E>, N>& table) {
  std::string text;
  for (const auto& entry : table) {
    if (!text.empty()) text += ", ";
    text += entry.name;
  }
  return text;
}

}  // namespace poresift::run
