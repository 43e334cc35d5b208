#include "poresift/contact/hertz_thresholds.hpp"

#include <limits>

namespace poresift::thresholds {

double overlap_over_D_from_force(double force_n, const contact::ElasticMaterial& material,
                                 double diameter_m) noexcept {
  const double e_star = contact::effective_modulus(material, material);
  const double r_star = contact::effective_radius(0.5 * diameter_m, 0.5 * diameter_m);
  return contact::hertz_overlap(e_star, r_star, force_n) / diameter_m;
}

double force_from_overlap_over_D(double overlap_over_D, const contact::ElasticMaterial& material,
                                 double diameter_m) noexcept {
  const double e_star = contact::effective_modulus(material, material);
  const double r_star = contact::effective_radius(0.5 * diameter_m, 0.5 * diameter_m);
  return contact::hertz_force(e_star, r_star, overlap_over_D * diameter_m);
}

double rt_of_force(double force_n, const contact::ElasticMaterial& material, double diameter_m) noexcept {
  return rt_of_overlap(overlap_over_D_from_force(force_n, material, diameter_m));
}

double force_for_rt(double rt_target, const contact::ElasticMaterial& material, double diameter_m) noexcept {
  const double overlap = overlap_for_rt(rt_target);
  if (!(overlap >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return force_from_overlap_over_D(overlap, material, diameter_m);
}

TriadOverlaps hertz_triad(const std::array<double, 3>& radii_m, double force_n,
                          const contact::ElasticMaterial& material) noexcept {
  const double e_star = contact::effective_modulus(material, material);
  auto pair_overlap = [&](double ra, double rb) {
    return contact::hertz_overlap(e_star, contact::effective_radius(ra, rb), force_n);
  };
  return {radii_m, pair_overlap(radii_m[0], radii_m[1]), pair_overlap(radii_m[0], radii_m[2]),
          pair_overlap(radii_m[1], radii_m[2])};
}

}  // namespace poresift::thresholds
