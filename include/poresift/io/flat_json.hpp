#pragma once
// A JSON summary (summary.json of `poresift bed`, `percolate`, `throats`) read as flat named
// values: nested keys joined by '.', array elements by their index ("stress.2.2",
// "throats.full_passage_R", "depth_distribution.preferred"). What a study that reads many runs'
// summaries (study/ reproduce) looks numbers up in, without a JSON library of its own.
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>

namespace poresift::io {

struct FlatJson {
  std::map<std::string, double, std::less<>> numbers;     // numbers, and booleans as 0 / 1
  std::map<std::string, std::string, std::less<>> texts;  // strings
  std::set<std::string, std::less<>> nulls;               // JSON null (poresift writes it for inf and NaN)

  std::optional<double> number(std::string_view key) const;
  bool is_null(std::string_view key) const { return nulls.find(key) != nulls.end(); }
  std::optional<std::string> text(std::string_view key) const;
};

// Throws InputError naming the file when it cannot be read or is not JSON.
FlatJson read_flat_json(const std::filesystem::path& path);

}  // namespace poresift::io
