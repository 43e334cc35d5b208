#include "poresift/io/study_cache.hpp"

#include <fmt/format.h>

#include <string>

#include "poresift/io/csv.hpp"

#ifndef PORESIFT_VERSION_STRING
#define PORESIFT_VERSION_STRING "0"
#endif

namespace poresift::io {

std::uint64_t fnv1a64(std::string_view text) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

std::filesystem::path StudyCache::entry(std::string_view name, std::string_view config, bool create) const {
  const std::string keyed = std::string(config) + "\n# poresift " PORESIFT_VERSION_STRING "\n";
  const auto dir = root_ / fmt::format("{}-{:016x}", name, fnv1a64(keyed));
  if (create) std::filesystem::create_directories(dir);
  return dir;
}

bool StudyCache::complete(const std::filesystem::path& entry) { return std::filesystem::exists(entry / "complete"); }

void StudyCache::mark_complete(const std::filesystem::path& entry) { write_file_atomically(entry / "complete", "done\n"); }

}  // namespace poresift::io
