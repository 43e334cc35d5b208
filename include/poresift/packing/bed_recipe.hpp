#pragma once
// A packed-bed recipe: which protocol makes the bed (gravity settling, Sec. 2.1 of the paper, or
// the overburden compression of a Lubachevsky-Stillinger packing, Sec. 3.2) with its typed
// options, and what to make of the bed. io/bed_config.hpp fills it from a TOML file
// (studies/beds/*.toml); study/bed_recipe_run.hpp runs it.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "poresift/packing/compression.hpp"
#include "poresift/packing/settling.hpp"

namespace poresift::packing {

enum class BedProtocol { settling, compression };

struct BedOutput {
  bool vtk = true;       // bed.vtp beside bed.csv
  bool throats = false;  // the throat study of the bed, in the summary
};

struct BedRecipe {
  std::filesystem::path source;  // the recipe file (messages, a checkpoint's identity)
  BedProtocol protocol = BedProtocol::settling;
  // Only the protocol's own options are filled; particles and seed are in both.
  SettlingOptions settling;
  CompressionOptions compression;
  std::filesystem::path packing;  // compression: a packing file to compress (empty: grow one)
  BedOutput output;

  std::size_t particles() const noexcept {
    return protocol == BedProtocol::settling ? settling.particles : compression.particles;
  }
  std::uint64_t seed() const noexcept { return protocol == BedProtocol::settling ? settling.seed : compression.seed; }
};

// The recipe for n particles (same box aspect ratio and distribution), and with another seed.
void set_particles(BedRecipe& recipe, std::size_t n);
void set_seed(BedRecipe& recipe, std::uint64_t seed);
// The recipe a checkpoint was taken of: its particle count and seed (a resumed run goes on with
// what it started with, whatever the recipe file says now).
void continue_from(BedRecipe& recipe, const ProtocolCheckpoint& checkpoint);

}  // namespace poresift::packing
