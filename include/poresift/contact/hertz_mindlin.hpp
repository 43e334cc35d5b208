#pragma once
// The Hertz-Mindlin contact law exactly as LIGGGHTS 3.8 implements `pair_style gran model hertz
// tangential history` (CFDEMproject/LIGGGHTS-PUBLIC 3.8.0: src/normal_model_hertz.h,
// src/tangential_model_history.h, src/global_properties.cpp, src/surface_model_default.h), with
// one deliberate difference: by default the normal force is never attractive (LIGGGHTS's
// `limitForce` option, off by default there, is on by default here: HertzMindlinPair::limit_force).
// Pure inline functions of (parameters, geometry, history). Derivations, units: docs/contact_laws.md.
//
// Per contact, with s = sqrt(r* delta) (m):
//   E*  from hertz.hpp: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2          (LIGGGHTS Yeff)
//   G*:  1/G* = 2 (2 - nu1)(1 + nu1)/E1 + 2 (2 - nu2)(1 + nu2)/E2       (LIGGGHTS Geff)
//   k_n = (4/3) E* s,  k_t = 8 G* s                      (N/m; normal_model_hertz.h kn, kt)
//   S_n = 2 E* s,  S_t = 8 G* s                          (N/m; the tangent normal stiffness
//                                                         dF/d(delta) and the Mindlin stiffness)
//   beta = ln e / sqrt(ln^2 e + pi^2)                    (material.hpp restitution_beta; <= 0)
//   gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),  gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*)  (N s/m)
//   F_n = k_n delta + gamma_n v_n,  v_n = d(delta)/dt (LIGGGHTS: Fn = kn deltan - gamman vn with
//         its vn = -v_n), then F_n = max(F_n, 0) (limit_force); the force on i is -F_n n.
//   Tangential: the history xi (tangential_history.hpp: update_tangential_history, called by the
//   integrator before this), F_t = -k_t xi - gamma_t v_t, Coulomb limit mu F_n applied to the
//   spring part as LIGGGHTS does (CoulombLimit::spring_only) or to the total
//   (CoulombLimit::total_force, LAMMPS pair granular).
//   The elastic part k_n delta = (4/3) E* sqrt(r*) delta^(3/2) is hertz.hpp's hertz_force.
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>

#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/hertz.hpp"
#include "poresift/contact/law.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/contact/rolling.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::contact {

// 1/G* = 2 (2 - nu1)(1 + nu1)/E1 + 2 (2 - nu2)(1 + nu2)/E2 (LIGGGHTS global_properties.cpp
// createGeff; Mindlin 1949 with G = E/(2(1 + nu)): (2 - nu)/G = 2 (2 - nu)(1 + nu)/E). For one
// material this is E / (4 (2 - nu)(1 + nu)). A rigid body (E = +inf) contributes nothing.
inline double effective_shear_modulus(const ElasticMaterial& a, const ElasticMaterial& b) noexcept {
  const double compliance = 2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus_pa +
                            2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus_pa;
  return 1.0 / compliance;
}

// sqrt(5/6), the constant LIGGGHTS writes as sqrtFiveOverSix in normal_model_hertz.h.
inline constexpr double sqrt_five_sixths = 0.91287092917527685576;

// The parameters of one pair of materials, computed once at setup (no square root of a material
// property per step). Build it with hertz_mindlin_pair(...) or make_hertz_mindlin_pair(a, b) so
// that the derived fields agree with the primary ones.
struct HertzMindlinPair {
  double effective_modulus_pa = 0.0;        // E*
  double effective_shear_modulus_pa = 0.0;  // G*
  double restitution = 1.0;                 // e of the pair
  double beta = 0.0;                        // ln e / sqrt(ln^2 e + pi^2), <= 0
  double friction = 0.0;                    // mu
  double rolling_friction = 0.0;            // mu_r (0: off)
  CoulombLimit coulomb_limit = CoulombLimit::spring_only;  // LIGGGHTS 3.8
  bool tangential_damping = true;           // LIGGGHTS `tangential_damping on` (its default)
  // Never attractive: F_n = max(F_n, 0) (LIGGGHTS `limitForce on`). poresift's default and its
  // spec; false reproduces LIGGGHTS's default (`limitForce off`), where the dashpot pulls at the
  // end of a collision. The clamp raises the measured restitution (0.2 -> 0.325, 0.8 -> 0.808;
  // docs/contact_laws.md); without it the input e is recovered to 1e-4.
  bool limit_force = true;
  // derived
  double normal_damping_factor = 0.0;      // -2 sqrt(5/6) beta sqrt(2 E*), sqrt(Pa): gamma_n = it * sqrt(s m*)
  double tangential_damping_factor = 0.0;  // -2 sqrt(5/6) beta sqrt(8 G*), sqrt(Pa): gamma_t = it * sqrt(s m*)
};

inline HertzMindlinPair hertz_mindlin_pair(double effective_modulus_pa, double effective_shear_modulus_pa,
                                           double restitution, double friction, double rolling_friction = 0.0,
                                           CoulombLimit coulomb_limit = CoulombLimit::spring_only) noexcept {
  HertzMindlinPair p;
  p.effective_modulus_pa = effective_modulus_pa;
  p.effective_shear_modulus_pa = effective_shear_modulus_pa;
  p.restitution = restitution;
  p.beta = restitution_beta(restitution);
  p.friction = friction;
  p.rolling_friction = rolling_friction;
  p.coulomb_limit = coulomb_limit;
  p.normal_damping_factor = -2.0 * sqrt_five_sixths * p.beta * std::sqrt(2.0 * effective_modulus_pa);
  p.tangential_damping_factor = -2.0 * sqrt_five_sixths * p.beta * std::sqrt(8.0 * effective_shear_modulus_pa);
  return p;
}

// The pair of two materials: E*, G* from the elastic constants; e, mu, mu_r mixed by
// mix_pair_coefficient (the geometric mean; equal values are kept). Validate the materials first
// (validate_material); this does not.
inline HertzMindlinPair make_hertz_mindlin_pair(const Material& a, const Material& b,
                                                CoulombLimit coulomb_limit = CoulombLimit::spring_only) noexcept {
  return hertz_mindlin_pair(effective_modulus(elastic(a), elastic(b)),
                            effective_shear_modulus(elastic(a), elastic(b)),
                            mix_pair_coefficient(a.restitution, b.restitution),
                            mix_pair_coefficient(a.friction, b.friction),
                            mix_pair_coefficient(a.rolling_friction, b.rolling_friction), coulomb_limit);
}

// k_n, k_t, gamma_n, gamma_t at the contact's current overlap (> 0).
inline ContactCoefficients hertz_mindlin_coefficients(const HertzMindlinPair& p, const ContactGeometry& g) noexcept {
  const double s = std::sqrt(g.effective_radius_m * g.overlap_m);  // sqrt(r* delta)
  const double q = std::sqrt(s * g.effective_mass_kg);
  ContactCoefficients c;
  c.normal_stiffness_n_m = (4.0 / 3.0) * p.effective_modulus_pa * s;
  c.tangential_stiffness_n_m = 8.0 * p.effective_shear_modulus_pa * s;
  c.normal_damping_n_s_m = p.normal_damping_factor * q;                                 // sqrt(S_n m*) form
  const double tangential_factor = p.tangential_damping_factor;  // loaded unconditionally: no branch
  c.tangential_damping_n_s_m = (p.tangential_damping ? tangential_factor : 0.0) * q;  // sqrt(S_t m*)
  return c;
}

// The force of one touching Hertz-Mindlin contact (overlap > 0); xi as below. Branch-free: an
// engine runs it across a batch of contacts as one vectorised loop.
inline ContactForces hertz_mindlin_force_in_contact(const HertzMindlinPair& p, const ContactGeometry& g,
                                                    Vec3& xi_m) noexcept {
  return spring_dashpot_force(hertz_mindlin_coefficients(p, g),
                              {p.friction, p.rolling_friction, p.coulomb_limit, p.limit_force}, g, xi_m);
}

// The force of one Hertz-Mindlin contact. xi is the tangential history of this pair, already
// updated for this step by update_tangential_history; it is rescaled here when the contact slides
// and reset to zero when the spheres do not touch (LIGGGHTS surfacesClose zeroes the shear).
// The law only knows m* through g: for two infinite masses it is not defined (skip such pairs).
inline ContactForces hertz_mindlin_force(const HertzMindlinPair& p, const ContactGeometry& g, Vec3& xi_m) noexcept {
  if (!g.touching()) {
    xi_m = Vec3{};
    return {};
  }
  return hertz_mindlin_force_in_contact(p, g, xi_m);
}

// The law as the engines see it (contact/law.hpp; registered in contact/laws.hpp). Everything
// comes from the materials: no parameters of its own.
struct HertzMindlinLaw {
  static constexpr std::string_view name = "hertz_mindlin";
  struct Parameters {
    using law = HertzMindlinLaw;
  };
  static constexpr std::array<ParameterKey<Parameters>, 0> parameter_keys{};
  using Pair = HertzMindlinPair;

  static std::string validate(const Parameters&) { return {}; }
  static Pair make_pair(const Material& a, const Material& b, const Parameters&, const LawOptions& o) noexcept {
    Pair p = make_hertz_mindlin_pair(a, b, o.coulomb_limit);
    p.limit_force = o.limit_force;
    p.tangential_damping = o.tangential_damping;
    return p;
  }
  static ContactCoefficients coefficients(const Pair& p, const ContactGeometry& g) noexcept {
    return hertz_mindlin_coefficients(p, g);
  }
  // (4/3) E* sqrt(r*) delta^(3/2) (hertz.hpp) and its integral (8/15) E* sqrt(r*) delta^(5/2).
  static double elastic_force_n(const Pair& p, double r_star_m, double overlap_m) noexcept {
    return hertz_force(p.effective_modulus_pa, r_star_m, overlap_m);
  }
  static double elastic_energy_j(const Pair& p, double r_star_m, double overlap_m) noexcept {
    return (8.0 / 15.0) * p.effective_modulus_pa * std::sqrt(r_star_m) * overlap_m * overlap_m * std::sqrt(overlap_m);
  }
  // Waves in the solid set the step (dem/timestep.hpp): the Rayleigh time, not a contact time.
  static constexpr TimeStepBasis time_step_basis = TimeStepBasis::rayleigh;
  static constexpr std::string_view contact_time_name = "Rayleigh time";
  static double contact_time_s(const Pair&, double, double) noexcept { return std::numeric_limits<double>::infinity(); }
};

}  // namespace poresift::contact
