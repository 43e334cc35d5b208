#pragma once
// Finished work of `poresift reproduce` (a bed, a fines run, a throat analysis), kept so that a
// rerun, a changed plot or an interrupted reproduce reuses it. An entry is the directory
// ROOT/<name>-<hash>/, hash = 64-bit FNV-1a of the configuration text that produced it and of
// poresift's version; it is finished only once its "complete" marker exists, which is written
// last, so work interrupted half-way is redone rather than trusted.
#include <cstdint>
#include <filesystem>
#include <string_view>

namespace poresift::io {

std::uint64_t fnv1a64(std::string_view text) noexcept;

class StudyCache {
 public:
  explicit StudyCache(std::filesystem::path root) : root_(std::move(root)) {}

  // The entry's directory for this name and configuration, created if missing unless `create` is
  // false (a dry run looks without writing).
  std::filesystem::path entry(std::string_view name, std::string_view config, bool create = true) const;
  static bool complete(const std::filesystem::path& entry);
  static void mark_complete(const std::filesystem::path& entry);

 private:
  std::filesystem::path root_;
};

}  // namespace poresift::io
