#pragma once
// What a contact law is to the engines (docs/contact_laws.md, "How to add a contact law").
//
// A law is one struct in one header, with
//   name                  its name in scene files and messages ("hertz_mindlin")
//   Parameters            what a configuration sets beyond the materials (stiffnesses, ...),
//                         with `using law = TheLaw;` (so a configuration's choice finds its law), and
//   parameter_keys        their scene-file keys: {key, member, required}
//   Pair                  its coefficients for one pair of materials, computed once at setup; a
//                         Pair also carries the switches every law shares (friction,
//                         rolling_friction, coulomb_limit, limit_force, tangential_damping)
//   validate(parameters)  "" or what is wrong
//   make_pair(a, b, parameters, options)
//   coefficients(pair, geometry)           k_n, k_t, gamma_n, gamma_t at this overlap: the hot
//                                          loop's only law-specific call (branch-free, inline)
//   elastic_force_n(pair, r*, delta)       the elastic part of F_n (static checks)
//   elastic_energy_j(pair, r*, delta)      its integral over delta (diagnostics, blow-up check)
//   time_step_basis, contact_time_s(pair, m*, r*), contact_time_name
//                                          what the time-step guard takes its fraction of: the
//                                          Rayleigh time of the particles (elastic-wave laws) or
//                                          the law's own contact time (spring laws)
// and one registration line in contact/laws.hpp. Everything else (geometry, the tangential
// history, the dashpots, the Coulomb limit, rolling, the assembly of forces and torques) is
// spring_dashpot_force, shared by all laws.
//
// The engines hold one table of pairs per system, a std::variant over the registered laws'
// tables, and visit it once per force evaluation: inside, the pair loops are templates on the
// law, so the contact loop is the same straight-line code a hand-written engine for that law
// would have.
#include <array>
#include <concepts>
#include <cstddef>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::contact {

// What every law's pair takes from the engine's configuration.
struct LawOptions {
  CoulombLimit coulomb_limit = CoulombLimit::spring_only;
  bool limit_force = true;          // never attractive
  bool tangential_damping = true;   // gamma_t as the law says, or 0
};

// The time-step guard's reference time (dem/timestep.hpp).
enum class TimeStepBasis {
  rayleigh,      // the smallest Rayleigh time of the moving particles (waves in the solid: Hertz)
  contact_time,  // the smallest of the law's contact_time_s over the system's contacts
};

// One scene-file key of a law's Parameters (a double, > 0 when given).
template <class Parameters>
struct ParameterKey {
  std::string_view key;
  double Parameters::*member;
  bool required;
};

template <class L>
concept ContactLaw = requires(const typename L::Pair& p, const ContactGeometry& g, const Material& m,
                              const typename L::Parameters& q, const LawOptions& o, double x) {
  { L::name } -> std::convertible_to<std::string_view>;
  requires std::same_as<typename L::Parameters::law, L>;
  { L::parameter_keys.size() } -> std::convertible_to<std::size_t>;
  { L::validate(q) } -> std::convertible_to<std::string>;
  { L::make_pair(m, m, q, o) } -> std::same_as<typename L::Pair>;
  { L::coefficients(p, g) } noexcept -> std::same_as<ContactCoefficients>;
  { L::elastic_force_n(p, x, x) } noexcept -> std::same_as<double>;
  { L::elastic_energy_j(p, x, x) } noexcept -> std::same_as<double>;
  { L::time_step_basis } -> std::convertible_to<TimeStepBasis>;
  { L::contact_time_s(p, x, x) } noexcept -> std::same_as<double>;
  { L::contact_time_name } -> std::convertible_to<std::string_view>;
  { p.friction } -> std::convertible_to<double>;
  { p.rolling_friction } -> std::convertible_to<double>;
  { p.coulomb_limit } -> std::convertible_to<CoulombLimit>;
  { p.limit_force } -> std::convertible_to<bool>;
};

// The switches of spring_dashpot_force, as every law's pair carries them.
template <class Pair>
constexpr SpringDashpotSwitches switches(const Pair& p) noexcept {
  return {p.friction, p.rolling_friction, p.coulomb_limit, p.limit_force};
}

// The law whose parameters a configuration holds (for std::visit over contact::LawParameters).
template <class Parameters>
using law_of = typename Parameters::law;

// The force of one touching contact (overlap > 0) under law L; xi is its tangential history,
// already updated for this step (update_tangential_history). Branch-free.
template <ContactLaw L>
inline ContactForces force_in_contact(const typename L::Pair& p, const ContactGeometry& g, Vec3& xi_m) noexcept {
  return spring_dashpot_force(L::coefficients(p, g), switches(p), g, xi_m);
}

// The force of one contact, touching or not: a contact that does not touch exerts nothing and
// loses its history (LIGGGHTS surfacesClose zeroes the shear).
template <ContactLaw L>
inline ContactForces contact_force(const typename L::Pair& p, const ContactGeometry& g, Vec3& xi_m) noexcept {
  if (!g.touching()) {
    xi_m = Vec3{};
    return {};
  }
  return force_in_contact<L>(p, g, xi_m);
}

// The pipeline of one touching sphere pair, the one every engine runs: the geometry
// (sphere_sphere_geometry: branch = x_j - x_i, v_lin = v_i - v_j), the tangential history
// (update_tangential_history, xi in and out) and the force (spring_dashpot_force on the law's
// coefficients). The scheme, the Coulomb limit, limit_force and rolling are template parameters and
// everything is passed by value and always inlined, so that an engine's loop over a batch of
// contacts (dem's contact_batch, the fines engine's kernels) is straight-line code it vectorises.
template <class Law, TangentialScheme kScheme, CoulombLimit kLimit, bool kLimitForce, RollingResistance kRolling>
[[gnu::always_inline]] inline ContactForces pair_contact(const typename Law::Pair& law, const SpringDashpotSwitches& sw,
                                                         Vec3 branch, Vec3 v_lin, Vec3 w_i, Vec3 w_j, double r_i_m,
                                                         double r_j_m, double dt_s, double r_star_m, double m_star_kg,
                                                         Vec3& xi_m) noexcept {
  // Not const: GCC does not split a const aggregate into registers (SRA refuses "a store to a
  // read-only decl"), and an aggregate left in memory stops the vectoriser.
  ContactGeometry g = sphere_sphere_geometry(branch, v_lin, w_i, w_j, r_i_m, r_j_m, kScheme, dt_s, r_star_m, m_star_kg);
  update_tangential_history(xi_m, g.tangential_velocity_m_s, dt_s, g.velocity_normal, g.normal, kScheme);
  return spring_dashpot_force<kLimit, kLimitForce, kRolling>(Law::coefficients(law, g), sw, g, xi_m);
}

// The pipeline of one touching sphere-wall contact, the one every engine runs (dem's walls, the
// fines engine's floor): the geometry (sphere_wall_geometry), the tangential history
// (update_tangential_history with the engine's scheme; for a flat wall both schemes coincide) and
// the force (force_in_contact of the law). The caller has found the sphere touching the wall
// (its centre closer to the plane than its radius); xi is the contact's history, in and out.
template <ContactLaw Law>
inline ContactForces wall_contact(const typename Law::Pair& law, const SphereState& sphere, const PlaneWall& wall,
                                  TangentialScheme scheme, double dt_s, Vec3& xi_m) noexcept {
  const ContactGeometry g = sphere_wall_geometry(sphere, wall);
  update_tangential_history(xi_m, g.tangential_velocity_m_s, dt_s, g.velocity_normal, g.normal, scheme);
  return force_in_contact<Law>(law, g, xi_m);
}

// The registry's machinery (contact/laws.hpp lists the laws).
template <ContactLaw... Laws>
struct LawList {
  // A law's parameters, whichever law: what a configuration holds.
  using Parameters = std::variant<typename Laws::Parameters...>;
  // A system's table of pairs, [material_i * M + material_j], whichever law: what an engine holds.
  template <class Law>
  struct Table {
    using law = Law;
    std::vector<typename Law::Pair> pairs;
  };
  using Tables = std::variant<Table<Laws>...>;
  static constexpr std::array<std::string_view, sizeof...(Laws)> names{Laws::name...};
  static constexpr std::size_t size = sizeof...(Laws);
};

}  // namespace poresift::contact
