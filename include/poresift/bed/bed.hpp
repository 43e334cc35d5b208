#pragma once
// A bed: a set of spheres in a box whose axes are each periodic or bounded. Stored as
// structure-of-arrays, the layout the tessellation, neighbour search and fines engine all read.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "poresift/geometry/vec3.hpp"

namespace poresift::bed {

// An axis-aligned box [lo, hi) with per-axis periodicity. A bounded axis's bounds are walls or a
// free surface; a periodic axis wraps positions into [lo, hi).
struct Box {
  Vec3 lo;
  Vec3 hi;
  std::array<bool, 3> periodic{false, false, false};

  Vec3 length() const noexcept { return hi - lo; }
  double length(int axis) const noexcept { return axis == 0 ? hi.x - lo.x : (axis == 1 ? hi.y - lo.y : hi.z - lo.z); }
  double volume() const noexcept { return (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z); }
};

// The coordinate of v on axis 0, 1 or 2.
constexpr double coordinate(const Vec3& v, int axis) noexcept { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }
constexpr double& coordinate(Vec3& v, int axis) noexcept { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }

// The periodic wrap of one coordinate into [lo, lo + len), as every engine steps it (the one
// definition dem::Simulation's drift and percolation::FinesEngine share, so that their
// trajectories agree bit for bit): one shift by len in the normal case, a floor for a far jump
// (not in normal stepping), and the guard against rounding onto hi.
inline void wrap_coordinate(double& c, double lo, double len) noexcept {
  if (c >= lo + len) {
    c -= len;
    if (c >= lo + len) c = lo + len * std::floor((c - lo) / len);
  } else if (c < lo) {
    c += len;
    if (c < lo) c -= len * std::floor((c - lo) / len);
  }
  if (c >= lo + len) c = lo;
}
// The normal case of wrap_coordinate alone, branch-free so that a drift loop vectorises: equal to
// it for c within one box length of [lo, hi), hi = lo + len.
inline double wrap_coordinate_once(double c, double lo, double hi, double len) noexcept {
  c = c >= hi ? c - len : (c < lo ? c + len : c);
  return c >= hi ? lo : c;
}

// Periodicity as text, "xy", "xyz", "" (none): what files and the CLI use.
std::string_view periodic_axes_name(const std::array<bool, 3>& periodic) noexcept;
// The inverse: "xy" -> {true, true, false}; "none" for no axis; nothing for text that is not a set
// of distinct letters x, y, z.
std::optional<std::array<bool, 3>> parse_periodic_axes(std::string_view text) noexcept;

struct Bed {
  Box box;
  // The bed's reference diameter D, against which R = D/d_f is measured. 0 means "not set":
  // reference_diameter() then uses the midpoint of the diameter range, as the paper does.
  double reference_diameter_m = 0.0;

  std::vector<std::int64_t> id;
  std::vector<std::int32_t> type;
  std::vector<Vec3> position;
  std::vector<double> radius;
  // Optional per-particle velocities and angular velocities: empty, or one per particle.
  std::vector<Vec3> velocity;
  std::vector<Vec3> angular_velocity;

  std::size_t size() const noexcept { return position.size(); }
  void reserve(std::size_t n);
  // Appends one sphere; velocities, when present, must be appended by the caller.
  void add(std::int64_t sphere_id, std::int32_t sphere_type, const Vec3& centre, double sphere_radius);

  // D: reference_diameter_m if set, else (d_min + d_max) / 2; 0 for an empty bed.
  double reference_diameter() const noexcept;
  double min_radius() const noexcept;
  double max_radius() const noexcept;
};

// Brings positions on periodic axes into [lo, hi). Bounded axes are left alone.
void wrap_into_box(Bed& bed) noexcept;

// A bed periodic in x and y repeated nx x ny times in x and y (ids offset per copy, so that they
// stay unique): large beds for benchmarks and tests from a small settled one, without seams,
// since the tile was settled periodic. Throws std::invalid_argument for a tile not periodic in
// x and y or nx, ny < 1.
Bed tile_xy(const Bed& tile, int nx, int ny);

}  // namespace poresift::bed
