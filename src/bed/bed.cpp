#include "poresift/bed/bed.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace poresift::bed {

std::string_view periodic_axes_name(const std::array<bool, 3>& p) noexcept {
  static constexpr std::string_view names[8] = {"", "x", "y", "xy", "z", "xz", "yz", "xyz"};
  return names[(p[0] ? 1 : 0) | (p[1] ? 2 : 0) | (p[2] ? 4 : 0)];
}

std::optional<std::array<bool, 3>> parse_periodic_axes(std::string_view text) noexcept {
  std::array<bool, 3> p{false, false, false};
  if (text == "none") return p;
  if (text.empty()) return std::nullopt;
  for (char c : text) {
    if (c < 'x' || c > 'z' || p[c - 'x']) return std::nullopt;
    p[c - 'x'] = true;
  }
  return p;
}

void Bed::reserve(std::size_t n) {
  id.reserve(n);
  type.reserve(n);
  position.reserve(n);
  radius.reserve(n);
}

void Bed::add(std::int64_t sphere_id, std::int32_t sphere_type, const Vec3& centre, double sphere_radius) {
  id.push_back(sphere_id);
  type.push_back(sphere_type);
  position.push_back(centre);
  radius.push_back(sphere_radius);
}

double Bed::min_radius() const noexcept { return radius.empty() ? 0.0 : *std::min_element(radius.begin(), radius.end()); }
double Bed::max_radius() const noexcept { return radius.empty() ? 0.0 : *std::max_element(radius.begin(), radius.end()); }

double Bed::reference_diameter() const noexcept {
  if (reference_diameter_m > 0.0) return reference_diameter_m;
  return min_radius() + max_radius();  // (2 r_min + 2 r_max) / 2
}

void wrap_into_box(Bed& bed) noexcept {
  for (int axis = 0; axis < 3; ++axis) {
    if (!bed.box.periodic[axis]) continue;
    const double lo = coordinate(bed.box.lo, axis);
    const double len = bed.box.length(axis);
    for (auto& p : bed.position) {
      double& c = coordinate(p, axis);
      c -= len * std::floor((c - lo) / len);
      if (c >= lo + len) c -= len;  // rounding can land exactly on hi
      if (c < lo) c = lo;
    }
  }
}

Bed tile_xy(const Bed& t, int nx, int ny) {
  if (!t.box.periodic[0] || !t.box.periodic[1]) throw std::invalid_argument("a tile must be periodic in x and y");
  if (nx < 1 || ny < 1) throw std::invalid_argument("a tiling needs at least one tile per axis");
  Bed b;
  b.box = t.box;
  b.box.hi.x = t.box.lo.x + nx * t.box.length(0);
  b.box.hi.y = t.box.lo.y + ny * t.box.length(1);
  b.reference_diameter_m = t.reference_diameter_m;
  const std::int64_t stride = t.id.empty() ? 0 : *std::max_element(t.id.begin(), t.id.end()) + 1;
  b.reserve(t.size() * static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const Vec3 shift{i * t.box.length(0), j * t.box.length(1), 0.0};
      const std::int64_t k = i + static_cast<std::int64_t>(nx) * j;
      for (std::size_t s = 0; s < t.size(); ++s) b.add(t.id[s] + k * stride, t.type[s], t.position[s] + shift, t.radius[s]);
    }
  }
  return b;
}

}  // namespace poresift::bed
