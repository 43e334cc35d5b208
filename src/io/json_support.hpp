#pragma once
// Private to src/io: what the JSON summaries and checkpoints share.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "poresift/io/input_error.hpp"

namespace poresift::io::detail {

// A double for a JSON summary, null where it is not finite (JSON has no inf or NaN).
inline nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// A JSON file (a checkpoint.json, a summary) parsed; InputError naming the file if it cannot be
// opened or is not JSON. The caller checks that it is its own kind of file.
inline nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path, 0, "cannot open the file");
  try {
    return nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, 0, fmt::format("not JSON ({})", e.what()));
  }
}

}  // namespace poresift::io::detail
