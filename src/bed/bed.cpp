#include "poresift/bed/bed.hpp"

#include <algorithm>
#include <cmath>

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

}  // namespace poresift::bed
