#include "poresift/io/flat_json.hpp"

#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "poresift/io/input_error.hpp"
#include "json_support.hpp"

namespace poresift::io {
namespace {

void flatten(const nlohmann::json& j, const std::string& key, FlatJson& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) flatten(v, key.empty() ? k : key + "." + k, out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], key + "." + std::to_string(i), out);
  } else if (j.is_number()) {
    out.numbers.emplace(key, j.get<double>());
  } else if (j.is_boolean()) {
    out.numbers.emplace(key, j.get<bool>() ? 1.0 : 0.0);
  } else if (j.is_string()) {
    out.texts.emplace(key, j.get<std::string>());
  } else if (j.is_null()) {
    out.nulls.insert(key);
  }
}

}  // namespace

std::optional<double> FlatJson::number(std::string_view key) const {
  const auto it = numbers.find(key);
  return it == numbers.end() ? std::nullopt : std::optional<double>(it->second);
}

std::optional<std::string> FlatJson::text(std::string_view key) const {
  const auto it = texts.find(key);
  return it == texts.end() ? std::nullopt : std::optional<std::string>(it->second);
}

FlatJson read_flat_json(const std::filesystem::path& path) {
  const nlohmann::json j = detail::read_json_file(path);
  FlatJson out;
  flatten(j, "", out);
  return out;
}

}  // namespace poresift::io
