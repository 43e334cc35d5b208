#pragma once
// Typed values out of toml++ tables for poresift's TOML readers (private to src/io): every failure
// is an InputError with the file, the line of the offending node, the key in dotted form
// ("section.number[2].paper") and what is allowed.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "poresift/io/input_error.hpp"

namespace poresift::io::detail {

inline std::string join_allowed(std::span<const std::string_view> items) {
  std::string s;
  for (auto it : items) s += (s.empty() ? "" : ", ") + std::string(it);
  return s;
}
inline std::span<const std::string_view> as_span(std::initializer_list<std::string_view> items) {
  return {items.begin(), items.size()};
}

inline std::string dotted(const std::string& where, std::string_view key) {
  return where.empty() ? std::string(key) : where + "." + std::string(key);
}

class TomlReader {
 public:
  explicit TomlReader(std::filesystem::path file) : file_(std::move(file)) {}

  const std::filesystem::path& file() const noexcept { return file_; }

  [[noreturn]] void fail(const toml::node* node, const std::string& key, const std::string& what) const {
    const std::size_t line = node != nullptr ? node->source().begin.line : 0;
    throw InputError(file_, line, key.empty() ? what : key + ": " + what);
  }

  // Refuses keys not in `allowed` (most likely a typo), at the line of the unknown key.
  void check_keys(const toml::table& t, const std::string& where, std::initializer_list<std::string_view> allowed) const {
    check_keys(t, where, as_span(allowed));
  }
  void check_keys(const toml::table& t, const std::string& where, std::span<const std::string_view> allowed) const {
    for (auto&& [k, v] : t) {
      if (std::find(allowed.begin(), allowed.end(), k.str()) != allowed.end()) continue;
      throw InputError(file_, k.source().begin.line != 0 ? k.source().begin.line : v.source().begin.line,
                       fmt::format("unknown key '{}'; allowed {}: {}", dotted(where, k.str()),
                                   where.empty() ? "at the top level" : "in [" + where + "]", join_allowed(allowed)));
    }
  }

  [[noreturn]] void missing(const toml::table& t, const std::string& where, std::string_view key) const {
    fail(&t, dotted(where, key), where.empty() ? "required key missing" : "required key missing in [" + where + "]");
  }

  const toml::table* table(const toml::table& parent, const std::string& where, std::string_view key) const {
    const toml::node* n = parent.get(key);
    if (n == nullptr) return nullptr;
    const auto* t = n->as_table();
    if (t == nullptr) fail(n, dotted(where, key), "must be a table");
    return t;
  }

  // An array of tables ([[key]]); empty when absent.
  std::vector<const toml::table*> tables(const toml::table& parent, const std::string& where, std::string_view key) const {
    std::vector<const toml::table*> out;
    const toml::node* n = parent.get(key);
    if (n == nullptr) return out;
    const auto* a = n->as_array();
    if (a == nullptr) fail(n, dotted(where, key), fmt::format("must be an array of tables ([[{}]])", key));
    for (const auto& e : *a) {
      const auto* t = e.as_table();
      if (t == nullptr) fail(&e, dotted(where, key), fmt::format("must be an array of tables ([[{}]])", key));
      out.push_back(t);
    }
    return out;
  }

  std::optional<double> number(const toml::table& t, const std::string& where, std::string_view key) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return std::nullopt;
    const auto v = n->is_number() ? n->value<double>() : std::nullopt;
    if (!v || !std::isfinite(*v)) fail(n, dotted(where, key), "must be a finite number");
    return v;
  }
  double required_number(const toml::table& t, const std::string& where, std::string_view key) const {
    const auto v = number(t, where, key);
    if (!v) missing(t, where, key);
    return *v;
  }
  // A number in [lo, hi] (or (lo, hi] with lo_open), or nullopt when absent.
  std::optional<double> number_in(const toml::table& t, const std::string& where, std::string_view key, double lo,
                                  double hi, bool lo_open) const {
    const auto v = number(t, where, key);
    if (!v) return v;
    if (!(lo_open ? *v > lo : *v >= lo) || *v > hi) {
      const std::string interval = std::isinf(hi) ? fmt::format("{} {:g}", lo_open ? ">" : ">=", lo)
                                                  : fmt::format("in {}{:g}, {:g}]", lo_open ? '(' : '[', lo, hi);
      fail(t.get(key), dotted(where, key), fmt::format("must be {} (got {:g})", interval, *v));
    }
    return v;
  }

  std::optional<std::int64_t> integer(const toml::table& t, const std::string& where, std::string_view key,
                                      std::int64_t min) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return std::nullopt;
    const auto* i = n->as_integer();
    if (i == nullptr) fail(n, dotted(where, key), fmt::format("must be an integer >= {}", min));
    if (i->get() < min) fail(n, dotted(where, key), fmt::format("must be an integer >= {} (got {})", min, i->get()));
    return i->get();
  }

  std::optional<std::string> string(const toml::table& t, const std::string& where, std::string_view key) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return std::nullopt;
    const auto* s = n->as_string();
    if (s == nullptr) fail(n, dotted(where, key), "must be a string");
    return s->get();
  }
  std::string required_string(const toml::table& t, const std::string& where, std::string_view key) const {
    auto s = string(t, where, key);
    if (!s) missing(t, where, key);
    return *s;
  }

  std::optional<bool> boolean(const toml::table& t, const std::string& where, std::string_view key) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return std::nullopt;
    const auto* b = n->as_boolean();
    if (b == nullptr) fail(n, dotted(where, key), "must be true or false");
    return b->get();
  }

  // An array of strings (a single string is taken as an array of one); empty when absent.
  std::vector<std::string> strings(const toml::table& t, const std::string& where, std::string_view key) const {
    std::vector<std::string> out;
    const toml::node* n = t.get(key);
    if (n == nullptr) return out;
    if (const auto* s = n->as_string()) return {s->get()};
    const auto* a = n->as_array();
    if (a == nullptr) fail(n, dotted(where, key), "must be a string or an array of strings");
    for (const auto& e : *a) {
      const auto* s = e.as_string();
      if (s == nullptr) fail(&e, dotted(where, key), "must be an array of strings");
      out.push_back(s->get());
    }
    return out;
  }

  // One of `allowed` (its index), or nullopt when absent.
  std::optional<std::size_t> choice(const toml::table& t, const std::string& where, std::string_view key,
                                    std::initializer_list<std::string_view> allowed) const {
    return choice(t, where, key, as_span(allowed));
  }
  std::optional<std::size_t> choice(const toml::table& t, const std::string& where, std::string_view key,
                                    std::span<const std::string_view> allowed) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return std::nullopt;
    const auto* s = n->as_string();
    if (s == nullptr) fail(n, dotted(where, key), "must be a string; allowed: " + join_allowed(allowed));
    const auto it = std::find(allowed.begin(), allowed.end(), s->get());
    if (it == allowed.end())
      fail(n, dotted(where, key), fmt::format("'{}' is not allowed; allowed: {}", s->get(), join_allowed(allowed)));
    return static_cast<std::size_t>(it - allowed.begin());
  }

 private:
  std::filesystem::path file_;
};

// Parses TOML text; `source` names it in messages (InputError with the line of a syntax error).
inline toml::table parse_toml_text(std::string_view text, const std::filesystem::path& source) {
  try {
    return toml::parse(text, source.string());
  } catch (const toml::parse_error& e) {
    throw InputError(source, e.source().begin.line, fmt::format("not valid TOML: {}", e.description()));
  }
}

// The same for a whole file.
inline toml::table parse_toml_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(path, 0, "cannot open it: no such file (or not a regular file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open it (permissions?)");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_toml_text(text, path);
}

}  // namespace poresift::io::detail
