#pragma once
// A scene's particle blocks as its file writes them, typed, and their placement. A reader
// (io/scene_toml.hpp) fills the blocks and only reads: spheres given one by one or read from a bed
// file, a simple cubic lattice, random non-overlapping insertion, each block with the file and line
// it came from. place_scene_particles places them, in the order written, with the generators of
// packing/insertion.hpp (one std::mt19937_64 for every lattice jitter and random block, in that
// order, so that a scene gives the same particles bit for bit on every machine); a block that does
// not fit is refused naming its file and line (PlacementError).
//
//   packing::SceneConfig scene = io::read_scene_toml(path);   // blocks, not yet particles
//   scene = packing::place_particles(std::move(scene));       // what packing::SceneRun does first
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "poresift/dem/particles.hpp"
#include "poresift/geometry/vec3.hpp"
#include "poresift/packing/insertion.hpp"

namespace poresift::packing {

struct SceneConfig;

// Where a block was written, for messages: "FILE:LINE: particles.random[0]: ...".
struct BlockSource {
  std::filesystem::path file;
  std::size_t line = 0;  // of the block's table ([[particles.lattice]])
  std::string where;     // its dotted name ("particles.lattice[1]")
};

// What every sphere of a generated block takes (material: an index into SceneConfig::materials,
// group: into the particles' GroupTable).
struct BlockProperties {
  std::uint32_t material = 0;
  std::uint32_t group = 0;
  Vec3 velocity_m_s;
  Vec3 angular_velocity_rad_s;
};

// Spheres given as they are ([[particles.sphere]], [[particles.file]]): parallel arrays.
struct GivenSpheres {
  std::uint32_t material = 0;
  std::uint32_t group = 0;
  std::vector<Vec3> position_m;
  std::vector<double> radius_m;
  std::vector<Vec3> velocity_m_s;
  std::vector<Vec3> angular_velocity_rad_s;
};

// [[particles.lattice]]: fill.count absent means every site.
struct LatticeBlock {
  LatticeFill fill;
  BlockProperties properties;
  BlockSource source;
  std::size_t count_line = 0;  // the line of its count key (a count above the sites is refused there)
};

// [[particles.random]]: whole spheres in the region, none overlapping any sphere placed before.
struct RandomBlock {
  RandomInsertion insertion;
  BlockProperties properties;
  BlockSource source;
};

using ParticleBlock = std::variant<GivenSpheres, LatticeBlock, RandomBlock>;

// A block that does not fit: a lattice region without a site or with fewer sites than its count,
// random insertion out of attempts. what() is "FILE:LINE: MESSAGE"; the CLI reports it as the
// reader's io::InputError (file, line, message).
struct PlacementError : std::invalid_argument {
  PlacementError(std::filesystem::path block_file, std::size_t block_line, std::string what_is_wrong);

  std::filesystem::path file;
  std::size_t line = 0;
  std::string message;  // "particles.random[0]: placed only ...", without the "FILE:LINE: " prefix
};

// How many spheres a block gives once placed (a random block: its count, if they fit). Throws
// PlacementError for a lattice that holds no site or fewer than its count, which the geometry
// decides without placing.
std::size_t block_size(const ParticleBlock& block);

// The scene's particles: config.particles (those given directly, and the GroupTable) followed by
// config.blocks in order, masses from the materials' densities, drawing from `rng`. Pure: the
// same config and generator state give the same particles bit for bit. Throws PlacementError.
dem::Particles place_scene_particles(const SceneConfig& config, std::mt19937_64& rng);

// The config with its blocks placed into particles (rng seeded with config.seed) and no blocks
// left; unchanged when it has none.
SceneConfig place_particles(SceneConfig config);

}  // namespace poresift::packing
