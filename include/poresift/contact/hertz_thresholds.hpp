#pragma once
// The trapping thresholds of spheres pressed together by a pair force F (Vyas et al., Sec. 3):
// Hertz's overlap (Eqs. 8-10, contact/hertz.hpp), then the geometric closed forms of
// geometry/thresholds.hpp. They sit in contact/, above geometry/, so that the geometry layer
// (Vec3, triads, throats) needs no contact mechanics (docs/ARCHITECTURE.md, "Layers").
#include <array>

#include "poresift/contact/hertz.hpp"
#include "poresift/geometry/thresholds.hpp"

namespace poresift::thresholds {

// Identical spheres of one material pressed by a pair force F. The overlap is Hertz's (Eq. 8)
// with E* from Eq. 9 for two spheres, E / (2 (1 - nu^2)), and r* = D/4 (docs/conventions.md).
double overlap_over_D_from_force(double force_n, const contact::ElasticMaterial& material,
                                 double diameter_m) noexcept;
double force_from_overlap_over_D(double overlap_over_D, const contact::ElasticMaterial& material,
                                 double diameter_m) noexcept;
double rt_of_force(double force_n, const contact::ElasticMaterial& material, double diameter_m) noexcept;
// The pair force at which R_t reaches rt_target (which force limit keeps R_t below it).
// NaN for rt_target < R_t0 (no compressive force widens the throat).
double force_for_rt(double rt_target, const contact::ElasticMaterial& material, double diameter_m) noexcept;

// The pair overlaps of three spheres of one material pressed together by the same pair force,
// each from Hertz with its own r*.
TriadOverlaps hertz_triad(const std::array<double, 3>& radii_m, double force_n,
                          const contact::ElasticMaterial& material) noexcept;

}  // namespace poresift::thresholds
