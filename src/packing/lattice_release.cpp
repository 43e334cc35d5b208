#include "poresift/packing/lattice_release.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "poresift/bed/size_distribution.hpp"

namespace poresift::packing {

namespace {

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument("release_on_lattice: " + what); }

// Uniform in [−a, a], from the portable stream.
double symmetric(std::mt19937_64& rng, double a) noexcept { return a * (2.0 * bed::uniform_01(rng) - 1.0); }

}  // namespace

LatticeBed release_on_lattice(std::span<const double> diameters_m, const LatticeRelease& o, std::mt19937_64& rng) {
  if (diameters_m.empty()) refuse("no diameters");
  for (double d : diameters_m)
    if (!(std::isfinite(d) && d > 0.0)) refuse("diameters must be positive and finite");
  if (!(std::isfinite(o.side_x_m) && o.side_x_m > 0.0 && std::isfinite(o.side_y_m) && o.side_y_m > 0.0))
    refuse("side_x_m and side_y_m must be positive and finite");
  if (!(std::isfinite(o.origin_x_m) && std::isfinite(o.origin_y_m) && std::isfinite(o.floor_z_m)))
    refuse("origin_x_m, origin_y_m and floor_z_m must be finite");
  if (!(std::isfinite(o.gap) && o.gap >= 0.0)) refuse("gap must be finite and >= 0");
  if (!(o.jitter >= 0.0 && o.jitter <= 1.0)) refuse("jitter must lie in [0, 1]");
  if (!(std::isfinite(o.speed_m_s) && o.speed_m_s >= 0.0)) refuse("speed_m_s must be finite and >= 0");

  LatticeBed out;
  const double d_max = *std::max_element(diameters_m.begin(), diameters_m.end());
  out.pitch_m = d_max * (1.0 + o.gap);
  // floor: a row of nx sites needs nx pitches, the period included, for the first and last sphere
  // of a row to clear each other's images.
  const double fit_x = std::floor(o.side_x_m / out.pitch_m), fit_y = std::floor(o.side_y_m / out.pitch_m);
  if (fit_x < 1.0 || fit_y < 1.0) refuse("the box side is shorter than one lattice pitch d_max (1 + gap)");
  out.sites_x = static_cast<std::size_t>(fit_x);
  out.sites_y = static_cast<std::size_t>(fit_y);
  out.spacing_x_m = o.side_x_m / fit_x;
  out.spacing_y_m = o.side_y_m / fit_y;
  const std::size_t per_layer = out.sites_x * out.sites_y;
  const std::size_t n = diameters_m.size();
  out.layers = (n + per_layer - 1) / per_layer;

  std::vector<double> distinct(diameters_m.begin(), diameters_m.end());
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());

  bed::Bed& bed = out.bed;
  bed.box.lo = {o.origin_x_m, o.origin_y_m, o.floor_z_m};
  bed.box.periodic = {true, true, false};
  bed.reference_diameter_m = o.reference_diameter_m;
  bed.reserve(n);
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 0.5 * diameters_m[i];
    const std::size_t layer = i / per_layer, in_layer = i % per_layer;
    const std::size_t ix = in_layer % out.sites_x, iy = in_layer / out.sites_x;
    const double room_x = 0.5 * out.spacing_x_m - r, room_y = 0.5 * out.spacing_y_m - r;
    const Vec3 centre{o.origin_x_m + (static_cast<double>(ix) + 0.5) * out.spacing_x_m + symmetric(rng, o.jitter * room_x),
                      o.origin_y_m + (static_cast<double>(iy) + 0.5) * out.spacing_y_m + symmetric(rng, o.jitter * room_y),
                      o.floor_z_m + (static_cast<double>(layer) + 0.5) * out.pitch_m};
    const auto rank = std::lower_bound(distinct.begin(), distinct.end(), diameters_m[i]) - distinct.begin();
    bed.add(static_cast<std::int64_t>(i), static_cast<std::int32_t>(rank + 1), centre, r);
    top = std::max(top, centre.z + r);
  }
  if (o.speed_m_s > 0.0) {
    bed.velocity.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double vx = symmetric(rng, o.speed_m_s), vy = symmetric(rng, o.speed_m_s), vz = symmetric(rng, o.speed_m_s);
      bed.velocity.push_back({vx, vy, vz});
    }
  }
  out.top_m = top;
  bed.box.hi = {o.origin_x_m + o.side_x_m, o.origin_y_m + o.side_y_m, top};
  return out;
}

}  // namespace poresift::packing
