#pragma once
// A whole JSON file parsed, for io's readers (private to src/io): InputError naming the file when
// it cannot be opened or is not JSON.
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "poresift/io/input_error.hpp"

namespace poresift::io::detail {

inline nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open the file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, 0, fmt::format("not JSON ({})", e.what()));
  }
}

}  // namespace poresift::io::detail
