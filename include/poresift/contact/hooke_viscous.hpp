#pragma once
// Hooke with viscous damping: a linear spring and a dashpot of given coefficient (Cundall &
// Strack, Geotechnique 29 (1979) 47), the worked example of docs/contact_laws.md ("How to add a
// contact law"). Unlike linear.hpp, whose dashpot is set from the restitution coefficient, the
// damping coefficient gamma_n is a parameter, so the restitution follows from it:
//
//   F_n = k_n delta + gamma_n v_n (clamped at 0 with limit_force);  F_t = -k_t xi - gamma_t v_t,
//   gamma_t = gamma_n (tangential_damping; else 0), Coulomb-limited (tangential_history.hpp).
//
// For a head-on impact without the clamp, delta obeys m* delta'' + gamma_n delta' + k_n delta = 0
// while in contact: an underdamped oscillator of damping ratio zeta = gamma_n / (2 sqrt(k_n m*)),
// which separates after t_c = pi / (omega_0 sqrt(1 - zeta^2)), omega_0 = sqrt(k_n / m*), with the
// coefficient of restitution e = exp(-pi zeta / sqrt(1 - zeta^2)) (tests/unit/test_contact_laws.cpp).
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/law.hpp"
#include "poresift/contact/material.hpp"

namespace poresift::contact {

struct HookeViscousLaw {
  static constexpr std::string_view name = "hooke_viscous";
  struct Parameters {
    using law = HookeViscousLaw;
    double normal_stiffness_n_m = 0.0;       // k_n, > 0
    double normal_damping_n_s_m = 0.0;       // gamma_n, >= 0 (given as > 0 in a scene)
    double tangential_stiffness_n_m = -1.0;  // k_t; < 0: (2/7) k_n
  };
  static constexpr std::array<ParameterKey<Parameters>, 3> parameter_keys{
      {{"k_n", &Parameters::normal_stiffness_n_m, true},
       {"gamma_n", &Parameters::normal_damping_n_s_m, true},
       {"k_t", &Parameters::tangential_stiffness_n_m, false}}};

  struct Pair {
    double normal_stiffness_n_m = 0.0;
    double tangential_stiffness_n_m = 0.0;
    double normal_damping_n_s_m = 0.0;
    double friction = 0.0;
    double rolling_friction = 0.0;
    CoulombLimit coulomb_limit = CoulombLimit::spring_only;
    bool tangential_damping = true;
    bool limit_force = true;
  };

  static std::string validate(const Parameters& q) {
    if (!(q.normal_stiffness_n_m > 0.0) || !std::isfinite(q.normal_stiffness_n_m)) return "hooke_viscous needs k_n > 0";
    if (!(q.normal_damping_n_s_m >= 0.0) || !std::isfinite(q.normal_damping_n_s_m))
      return "hooke_viscous needs gamma_n >= 0";
    return {};
  }
  // The materials give friction and rolling friction (mixed as for every law); their elastic
  // constants and restitution are not used.
  static Pair make_pair(const Material& a, const Material& b, const Parameters& q, const LawOptions& o) noexcept {
    return {q.normal_stiffness_n_m,
            q.tangential_stiffness_n_m >= 0.0 ? q.tangential_stiffness_n_m : (2.0 / 7.0) * q.normal_stiffness_n_m,
            q.normal_damping_n_s_m,
            mix_pair_coefficient(a.friction, b.friction),
            mix_pair_coefficient(a.rolling_friction, b.rolling_friction),
            o.coulomb_limit,
            o.tangential_damping,
            o.limit_force};
  }
  static ContactCoefficients coefficients(const Pair& p, const ContactGeometry&) noexcept {
    return {p.normal_stiffness_n_m, p.tangential_stiffness_n_m, p.normal_damping_n_s_m,
            (p.tangential_damping ? 1.0 : 0.0) * p.normal_damping_n_s_m};
  }
  static double elastic_force_n(const Pair& p, double, double overlap_m) noexcept {
    return p.normal_stiffness_n_m * overlap_m;
  }
  static double elastic_energy_j(const Pair& p, double, double overlap_m) noexcept {
    return 0.5 * p.normal_stiffness_n_m * overlap_m * overlap_m;
  }
  static constexpr TimeStepBasis time_step_basis = TimeStepBasis::contact_time;
  static constexpr std::string_view contact_time_name = "undamped contact time pi sqrt(m*/k_n)";
  static double contact_time_s(const Pair& p, double m_star_kg, double) noexcept {
    return std::numbers::pi * std::sqrt(m_star_kg / p.normal_stiffness_n_m);
  }
};

}  // namespace poresift::contact
