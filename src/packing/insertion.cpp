#include "poresift/packing/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace poresift::packing {
namespace {

// Finds spheres overlapping a candidate: a uniform grid over the box (cells at least one largest
// diameter wide, so overlapping spheres are in neighbouring cells), minimum image on periodic
// axes. Unlike bed::CellList, which is built once over a fixed set, it grows one sphere at a
// time, as insertion needs (rebuilding a CellList per accepted sphere would make insertion
// quadratic); the overlap test's arithmetic is the scene parser's of before, so the same seed
// gives the same accepted positions.
class OverlapGrid {
 public:
  OverlapGrid(const bed::Box& box, double max_radius) : box_(box) {
    for (int a = 0; a < 3; ++a) {
      const double len = box.length(a);
      n_[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(len / (2.0 * max_radius))));
      n_[a] = std::min<std::int64_t>(n_[a], 512);
      cell_[a] = len / static_cast<double>(n_[a]);
    }
  }
  void add(const Vec3& p, double r) {
    centres_.push_back(p);
    radii_.push_back(r);
    cells_[key(cell_of(p))].push_back(centres_.size() - 1);
  }
  bool overlaps(const Vec3& p, double r) const {
    const auto c = cell_of(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          std::array<std::int64_t, 3> q{c[0] + dx, c[1] + dy, c[2] + dz};
          bool skip = false;
          for (int a = 0; a < 3; ++a) {
            if (q[a] < 0 || q[a] >= n_[a]) {
              if (!box_.periodic[a]) skip = true;
              else q[a] = (q[a] + n_[a]) % n_[a];
            }
          }
          if (skip) continue;
          const auto it = cells_.find(key(q));
          if (it == cells_.end()) continue;
          for (std::size_t j : it->second) {
            Vec3 d = centres_[j] - p;
            for (int a = 0; a < 3; ++a) {
              if (!box_.periodic[a]) continue;
              double& x = bed::coordinate(d, a);
              const double len = box_.length(a);
              if (x > 0.5 * len) x -= len; else if (x < -0.5 * len) x += len;
            }
            const double s = r + radii_[j];
            if (norm2(d) < s * s) return true;
          }
        }
    return false;
  }

 private:
  std::array<std::int64_t, 3> cell_of(const Vec3& p) const {
    std::array<std::int64_t, 3> c{};
    for (int a = 0; a < 3; ++a) {
      const auto i = static_cast<std::int64_t>(std::floor((bed::coordinate(p, a) - bed::coordinate(box_.lo, a)) / cell_[a]));
      c[a] = std::clamp<std::int64_t>(i, 0, n_[a] - 1);
    }
    return c;
  }
  std::int64_t key(const std::array<std::int64_t, 3>& c) const { return (c[2] * n_[1] + c[1]) * n_[0] + c[0]; }

  bed::Box box_;
  std::int64_t n_[3] = {1, 1, 1};
  double cell_[3] = {1, 1, 1};
  std::vector<Vec3> centres_;
  std::vector<double> radii_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
};

}  // namespace

std::array<std::size_t, 3> lattice_sites_per_axis(const LatticeFill& fill) noexcept {
  std::array<std::size_t, 3> m{};
  for (int a = 0; a < 3; ++a) {
    const double len = bed::coordinate(fill.hi, a) - bed::coordinate(fill.lo, a);
    m[static_cast<std::size_t>(a)] = len > 0.0 ? static_cast<std::size_t>(std::floor(len / fill.spacing_m)) : 0;
  }
  return m;
}

std::vector<Vec3> fill_lattice(const LatticeFill& fill, std::mt19937_64& rng) {
  const auto m = lattice_sites_per_axis(fill);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double spacing = fill.spacing_m;
  const double amplitude = fill.jitter * 0.5 * (spacing - 2.0 * fill.radius_m) / std::sqrt(3.0);  // |offset| <= half the gap
  const std::size_t max_count = fill.count.value_or(std::numeric_limits<std::size_t>::max());
  std::vector<Vec3> out;
  for (std::size_t k = 0; k < m[2] && out.size() < max_count; ++k)
    for (std::size_t j = 0; j < m[1] && out.size() < max_count; ++j)
      for (std::size_t i = 0; i < m[0] && out.size() < max_count; ++i) {
        Vec3 x = fill.lo + Vec3{(static_cast<double>(i) + 0.5) * spacing, (static_cast<double>(j) + 0.5) * spacing,
                                (static_cast<double>(k) + 0.5) * spacing};
        if (amplitude > 0.0) x += amplitude * Vec3{u(rng), u(rng), u(rng)};  // braced: drawn x, y, z in order
        out.push_back(x);
      }
  return out;
}

InsertionResult insert_random(const bed::Box& box, std::span<const Vec3> existing_centres,
                              std::span<const double> existing_radii, const RandomInsertion& insertion,
                              std::mt19937_64& rng) {
  const double r = insertion.radius_m;
  double r_max = r;
  for (double x : existing_radii) r_max = std::max(r_max, x);
  OverlapGrid grid(box, r_max);
  for (std::size_t i = 0; i < existing_centres.size(); ++i) grid.add(existing_centres[i], existing_radii[i]);
  const Vec3& lo = insertion.lo;
  const Vec3& hi = insertion.hi;
  std::uniform_real_distribution<double> ux(lo.x + r, hi.x - r), uy(lo.y + r, hi.y - r), uz(lo.z + r, hi.z - r);
  InsertionResult out;
  while (out.centres.size() < insertion.count) {
    if (out.attempts >= insertion.max_attempts) return out;
    ++out.attempts;
    const Vec3 x{ux(rng), uy(rng), uz(rng)};
    if (grid.overlaps(x, r)) continue;
    grid.add(x, r);
    out.centres.push_back(x);
  }
  out.complete = true;
  return out;
}

}  // namespace poresift::packing
