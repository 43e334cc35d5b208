#pragma once
// Placing spheres of one radius in a region of a box: on a simple cubic lattice, or at uniformly
// random non-overlapping positions (LIGGGHTS' insert/pack with all_in yes, overlapcheck yes). What
// the `poresift dem` scene's [[particles.lattice]] and [[particles.random]] blocks ask for
// (io/scene_toml.hpp reads them into these structs, inside packing/scene_particles.hpp's blocks,
// whose place_scene_particles calls the generators); the generators only place centres, the
// caller adds masses, materials and velocities.
//
// Both draw from the caller's generator in a fixed order (three draws per site or per attempt, x,
// y, z), so a scene gives the same particles bit for bit on every machine.
#include <array>
#include <cstddef>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::packing {

// Centres lo + (i + 1/2) spacing inside [lo, hi], x fastest, then y, then z.
struct LatticeFill {
  Vec3 lo;
  Vec3 hi;
  double spacing_m = 0.0;  // >= 2 radius_m
  double radius_m = 0.0;
  double jitter = 0.0;     // random displacement as a fraction of the half gap (spacing - 2 r) / 2, in [0, 1]
  std::optional<std::size_t> count;  // at most this many sites (all of them when absent)
};
// floor((hi - lo) / spacing) per axis: the sites the region holds (0 on an axis it is too thin on).
std::array<std::size_t, 3> lattice_sites_per_axis(const LatticeFill& fill) noexcept;
// The centres, at most fill.count of them. With jitter > 0 each centre moves by jitter * gap/2 /
// sqrt(3) times three uniform draws in [-1, 1], so that |offset| stays within half the gap.
std::vector<Vec3> fill_lattice(const LatticeFill& fill, std::mt19937_64& rng);

// count whole spheres in [lo, hi] (centres in [lo + r, hi - r]), none overlapping another or any
// of the spheres already there (minimum image on the box's periodic axes).
struct RandomInsertion {
  Vec3 lo;
  Vec3 hi;
  double radius_m = 0.0;
  std::size_t count = 0;
  std::size_t max_attempts = 0;  // candidate positions drawn at most
};
struct InsertionResult {
  std::vector<Vec3> centres;  // in the order placed
  std::size_t attempts = 0;   // candidates drawn
  bool complete = false;      // all count placed within max_attempts
};
// existing_centres / existing_radii: the spheres placed before (parallel spans).
InsertionResult insert_random(const bed::Box& box, std::span<const Vec3> existing_centres,
                              std::span<const double> existing_radii, const RandomInsertion& insertion,
                              std::mt19937_64& rng);

}  // namespace poresift::packing
