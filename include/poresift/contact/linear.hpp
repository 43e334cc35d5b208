#pragma once
// The linear spring-dashpot law (Cundall & Strack, Geotechnique 29 (1979) 47), with the damping
// set from the coefficient of restitution as LIGGGHTS's hooke models do (normal_model_hooke.h:
// gamma_n = sqrt(4 m* k_n / (1 + (pi/ln e)^2)) = -2 beta sqrt(k_n m*)), the tangential history and
// Coulomb limit of tangential_history.hpp, and the never-attractive clamp of the Hertz law.
// The paper settles its beds with k_n = 1e12 N/m (Vyas et al., Sec. 2.2). Pure inline functions.
//
//   F_n = k_n delta + gamma_n v_n, clamped at 0 (limit_force); gamma_n = -2 beta sqrt(k_n m*)      (N, N s/m)
//   F_t = -k_t xi - gamma_t v_t, Coulomb-limited;  gamma_t = gamma_n (LIGGGHTS hooke and
//         hooke/stiffness, `tangential_damping on`; LAMMPS gran/hooke/history defaults to
//         gamma_n / 2 instead)
//   k_t = (2/7) k_n by default: the ratio that makes the tangential and normal oscillation periods
//         of a sphere equal (LAMMPS gran/hooke/history with Kt = NULL; Silbert et al., Phys. Rev. E
//         64 (2001) 051302). LIGGGHTS hooke uses k_t = k_n unless `ktToKnUser on` gives 2/7.
//
// For this law, beta gives exactly e for a collision that ends when delta returns to 0 (an
// underdamped oscillator with damping ratio -beta: e = exp(-pi zeta / sqrt(1 - zeta^2)));
// with the clamp the separation starts slightly earlier (F_n = 0 at delta > 0) and the
// measured e is slightly larger (tests/validation/test_contact_single.cpp measures it).
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/law.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/contact/rolling.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::contact {

inline constexpr double default_tangential_to_normal_stiffness = 2.0 / 7.0;

struct LinearPair {
  double normal_stiffness_n_m = 0.0;      // k_n
  double tangential_stiffness_n_m = 0.0;  // k_t
  double restitution = 1.0;               // e of the pair
  double beta = 0.0;                      // ln e / sqrt(ln^2 e + pi^2), <= 0
  double friction = 0.0;                  // mu
  double rolling_friction = 0.0;          // mu_r (0: off)
  CoulombLimit coulomb_limit = CoulombLimit::spring_only;
  bool tangential_damping = true;
  bool limit_force = true;  // never attractive, as in HertzMindlinPair
  // derived
  double damping_factor = 0.0;  // -2 beta sqrt(k_n), sqrt(N/m): gamma_n = it * sqrt(m*)
};

inline LinearPair linear_pair(double normal_stiffness_n_m, double tangential_stiffness_n_m, double restitution,
                              double friction, double rolling_friction = 0.0,
                              CoulombLimit coulomb_limit = CoulombLimit::spring_only) noexcept {
  LinearPair p;
  p.normal_stiffness_n_m = normal_stiffness_n_m;
  p.tangential_stiffness_n_m = tangential_stiffness_n_m;
  p.restitution = restitution;
  p.beta = restitution_beta(restitution);
  p.friction = friction;
  p.rolling_friction = rolling_friction;
  p.coulomb_limit = coulomb_limit;
  p.damping_factor = -2.0 * p.beta * std::sqrt(normal_stiffness_n_m);
  return p;
}

// The pair of two materials with the given normal stiffness and k_t = (2/7) k_n; e, mu, mu_r
// mixed by mix_pair_coefficient. The materials' elastic constants are not used.
inline LinearPair make_linear_pair(const Material& a, const Material& b, double normal_stiffness_n_m,
                                   double tangential_stiffness_n_m = -1.0,
                                   CoulombLimit coulomb_limit = CoulombLimit::spring_only) noexcept {
  const double kt = tangential_stiffness_n_m >= 0.0 ? tangential_stiffness_n_m
                                                    : default_tangential_to_normal_stiffness * normal_stiffness_n_m;
  return linear_pair(normal_stiffness_n_m, kt, mix_pair_coefficient(a.restitution, b.restitution),
                     mix_pair_coefficient(a.friction, b.friction),
                     mix_pair_coefficient(a.rolling_friction, b.rolling_friction), coulomb_limit);
}

inline ContactCoefficients linear_coefficients(const LinearPair& p, const ContactGeometry& g) noexcept {
  ContactCoefficients c;
  c.normal_stiffness_n_m = p.normal_stiffness_n_m;
  c.tangential_stiffness_n_m = p.tangential_stiffness_n_m;
  c.normal_damping_n_s_m = p.damping_factor * std::sqrt(g.effective_mass_kg);
  c.tangential_damping_n_s_m = (p.tangential_damping ? 1.0 : 0.0) * c.normal_damping_n_s_m;
  return c;
}

// The force of one touching linear contact (overlap > 0); branch-free, as
// hertz_mindlin_force_in_contact.
inline ContactForces linear_force_in_contact(const LinearPair& p, const ContactGeometry& g, Vec3& xi_m) noexcept {
  return spring_dashpot_force(linear_coefficients(p, g),
                              {p.friction, p.rolling_friction, p.coulomb_limit, p.limit_force}, g, xi_m);
}

// The force of one linear contact; the history is handled as in hertz_mindlin_force.
inline ContactForces linear_force(const LinearPair& p, const ContactGeometry& g, Vec3& xi_m) noexcept {
  if (!g.touching()) {
    xi_m = Vec3{};
    return {};
  }
  return linear_force_in_contact(p, g, xi_m);
}

// The law as the engines see it (contact/law.hpp; registered in contact/laws.hpp).
struct LinearLaw {
  static constexpr std::string_view name = "linear";
  struct Parameters {
    using law = LinearLaw;
    double normal_stiffness_n_m = 0.0;       // k_n, > 0
    double tangential_stiffness_n_m = -1.0;  // k_t; < 0: (2/7) k_n
  };
  static constexpr std::array<ParameterKey<Parameters>, 2> parameter_keys{
      {{"k_n", &Parameters::normal_stiffness_n_m, true}, {"k_t", &Parameters::tangential_stiffness_n_m, false}}};
  using Pair = LinearPair;

  static std::string validate(const Parameters& q) {
    if (!(q.normal_stiffness_n_m > 0.0) || !std::isfinite(q.normal_stiffness_n_m))
      return "the linear model needs linear_normal_stiffness_n_m > 0";
    return {};
  }
  static Pair make_pair(const Material& a, const Material& b, const Parameters& q, const LawOptions& o) noexcept {
    Pair p = make_linear_pair(a, b, q.normal_stiffness_n_m, q.tangential_stiffness_n_m, o.coulomb_limit);
    p.limit_force = o.limit_force;
    p.tangential_damping = o.tangential_damping;
    return p;
  }
  static ContactCoefficients coefficients(const Pair& p, const ContactGeometry& g) noexcept {
    return linear_coefficients(p, g);
  }
  static double elastic_force_n(const Pair& p, double, double overlap_m) noexcept {
    return p.normal_stiffness_n_m * overlap_m;
  }
  static double elastic_energy_j(const Pair& p, double, double overlap_m) noexcept {
    return 0.5 * p.normal_stiffness_n_m * overlap_m * overlap_m;
  }
  // The stiffness is k_n, not E: the guard takes a fraction of the undamped contact time
  // pi sqrt(m*/k_n) (a margin of about 3 to velocity Verlet's limit 2 sqrt(m*/k_n) at 0.2).
  static constexpr TimeStepBasis time_step_basis = TimeStepBasis::contact_time;
  static constexpr std::string_view contact_time_name = "linear contact time pi sqrt(m*/k_n)";
  static double contact_time_s(const Pair& p, double m_star_kg, double) noexcept {
    return std::numbers::pi * std::sqrt(m_star_kg / p.normal_stiffness_n_m);
  }
};

}  // namespace poresift::contact
