#pragma once
// The geometry and kinematics of one contact, computed once per pair per step and then read by
// every part of the contact law (normal, tangential, rolling), as in the LAMMPS GRANULAR refactor
// (GranularModel::calculate_forces computes them once; each sub-model adds its force).
//
// Conventions (docs/contact_laws.md):
//  - n is the unit normal from i to j (LIGGGHTS and LAMMPS store e_n = -n, from j to i).
//  - overlap delta = r_i + r_j - |x_j - x_i| (> 0 in contact), the total approach (hertz.hpp).
//  - The contact point lies at distance r_i - delta/2 from i's centre along n and r_j - delta/2
//    from j's along -n: the middle of the overlap lens (LIGGGHTS surface_model_default.h,
//    cri = radi - 0.5 deltan; LAMMPS uses the same arms for torques). For a wall, LIGGGHTS uses
//    r_i - delta/2 too, and so does poresift (LAMMPS's wall uses r_i).
//  - v_rel = (v_i - v_j) + (c_i w_i + c_j w_j) x n, with c = r - delta/2: the velocity of i's
//    surface relative to j's at the contact point. It equals LIGGGHTS's
//    vtr = v_t - (c_i w_i + c_j w_j) x e_n (surface_model_default.h) with e_n = -n.
//  - v_n = v_rel . n is the rate of compression d(delta)/dt: > 0 approaching, < 0 separating
//    (LIGGGHTS's vn has the opposite sign). v_t = v_rel - v_n n.
//  - Infinite mass (a frozen sphere, a wall): m* = the other mass (LIGGGHTS pair_gran: a frozen
//    partner gives meff = the free particle's mass). Two infinite masses give m* = +inf; such a
//    pair exerts nothing useful and the caller should skip it.
//  - Velocities are those the integrator has when it computes forces: in velocity Verlet the
//    positions are at t + dt and the velocities at t + dt/2.
#include <algorithm>
#include <cmath>
#include <limits>

#include "poresift/contact/hertz.hpp"
#include "poresift/contact/rolling.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::contact {

// What the contact law needs to know of one sphere.
struct SphereState {
  Vec3 position_m;
  Vec3 velocity_m_s;
  Vec3 angular_velocity_rad_s;
  double radius_m = 0.0;
  double mass_kg = 0.0;  // +inf for a frozen (fixed) sphere
};

// A plane wall: a point on it, its unit normal pointing to the side where spheres are, and its
// rigid translational velocity (a wall does not rotate here). Infinite radius, infinite mass.
struct PlaneWall {
  Vec3 point_m;
  Vec3 normal;  // unit, towards the spheres
  Vec3 velocity_m_s;
};

// m* = m_i m_j / (m_i + m_j), with an infinite mass leaving the other.
constexpr double effective_mass(double m_i_kg, double m_j_kg) noexcept {
  if (m_j_kg == std::numeric_limits<double>::infinity()) return m_i_kg;
  if (m_i_kg == std::numeric_limits<double>::infinity()) return m_j_kg;
  return m_i_kg * m_j_kg / (m_i_kg + m_j_kg);
}

struct ContactGeometry {
  Vec3 normal;                     // n, unit, from i to j, at the current (full-step) positions
  Vec3 velocity_normal;            // the normal v_rel was split against: n, or n_half (synchronized)
  double distance_m = 0.0;         // |x_j - x_i| (for a wall: distance from the centre to the plane)
  double overlap_m = 0.0;          // delta; <= 0: no contact
  double effective_radius_m = 0.0; // r* (hertz.hpp effective_radius; r_i for a wall)
  double effective_mass_kg = 0.0;  // m*
  double contact_arm_i_m = 0.0;    // c_i = r_i - delta/2
  double contact_arm_j_m = 0.0;    // c_j = r_j - delta/2 (0 for a wall)
  Vec3 relative_velocity_m_s;      // v_rel at the contact point, i relative to j
  double normal_velocity_m_s = 0.0;  // v_n = v_rel . velocity_normal = d(delta)/dt
  Vec3 tangential_velocity_m_s;    // v_t = v_rel - v_n velocity_normal
  Vec3 relative_angular_velocity_rad_s;  // w_i - w_j (for rolling resistance)

  [[nodiscard]] bool touching() const noexcept { return overlap_m > 0.0; }
};

namespace detail {
inline void split_velocity(ContactGeometry& g, const Vec3& v_lin, const Vec3& w_arm) noexcept {
  const Vec3& n = g.velocity_normal;
  g.relative_velocity_m_s = v_lin + cross(w_arm, n);
  g.normal_velocity_m_s = dot(g.relative_velocity_m_s, n);
  g.tangential_velocity_m_s = g.relative_velocity_m_s - g.normal_velocity_m_s * n;
}
}  // namespace detail

// Sphere i against sphere j. With scheme == synchronized the relative velocity is split against
// the half-step normal n_half = unit((x_j - x_i) - (dt/2)(v_j - v_i)), the direction of the
// centre line at t + dt/2 when the drift was x(t+dt) = x(t) + dt v(t+dt/2) (LAMMPS
// synchronized_verlet, PR #4351); the normal, the overlap and the arms stay at t + dt.
// Coincident centres have no normal; the result then has overlap > 0 and a NaN normal, and the
// caller must not let that happen (it means an overlap of a whole radius).
// The same from the kinematic quantities alone: branch = x_j - x_i, v_lin = v_i - v_j, the two
// angular velocities and radii, and r* = effective_radius(r_i, r_j), m* = effective_mass(m_i,
// m_j), which an engine computes once per listed pair rather than once per step. Plain values,
// no aggregates by reference: an engine runs this across a batch of contacts as one vectorised
// loop.
inline ContactGeometry sphere_sphere_geometry(Vec3 branch, Vec3 v_lin, Vec3 w_i, Vec3 w_j, double r_i_m, double r_j_m,
                                              TangentialScheme scheme, double dt_s, double r_star_m,
                                              double m_star_kg) noexcept {
  // Every field computed first and the result built in one initialiser: a default-initialised
  // ContactGeometry that is then overwritten leaves block copies the vectoriser cannot follow.
  const double distance = norm(branch);
  Vec3 normal = branch * (1.0 / distance);
  const double overlap = r_i_m + r_j_m - distance;
  const double arm_i = r_i_m - 0.5 * overlap;
  const double arm_j = r_j_m - 0.5 * overlap;
  Vec3 velocity_normal = normal;
  if (scheme == TangentialScheme::synchronized) {
    Vec3 half = branch + (0.5 * dt_s) * v_lin;  // (x_j - x_i) - (dt/2)(v_j - v_i)
    velocity_normal = half * (1.0 / norm(half));
  }
  Vec3 relative_velocity = v_lin + cross(arm_i * w_i + arm_j * w_j, velocity_normal);
  const double normal_velocity = dot(relative_velocity, velocity_normal);
  return ContactGeometry{.normal = normal,
                         .velocity_normal = velocity_normal,
                         .distance_m = distance,
                         .overlap_m = overlap,
                         .effective_radius_m = r_star_m,
                         .effective_mass_kg = m_star_kg,
                         .contact_arm_i_m = arm_i,
                         .contact_arm_j_m = arm_j,
                         .relative_velocity_m_s = relative_velocity,
                         .normal_velocity_m_s = normal_velocity,
                         .tangential_velocity_m_s = relative_velocity - normal_velocity * velocity_normal,
                         .relative_angular_velocity_rad_s = w_i - w_j};
}

inline ContactGeometry sphere_sphere_geometry(const SphereState& i, const SphereState& j,
                                              TangentialScheme scheme = TangentialScheme::standard,
                                              double dt_s = 0.0) noexcept {
  return sphere_sphere_geometry(j.position_m - i.position_m, i.velocity_m_s - j.velocity_m_s,
                                i.angular_velocity_rad_s, j.angular_velocity_rad_s, i.radius_m, j.radius_m, scheme,
                                dt_s, effective_radius(i.radius_m, j.radius_m), effective_mass(i.mass_kg, j.mass_kg));
}

// Sphere i against a plane wall (infinite radius and mass): n = -wall.normal, delta = r_i - d
// with d the signed distance of the centre from the plane, r* = r_i, m* = m_i. A flat wall's
// normal does not turn, so both tangential schemes see n_half = n.
inline ContactGeometry sphere_wall_geometry(const SphereState& i, const PlaneWall& wall) noexcept {
  ContactGeometry g;
  g.distance_m = dot(i.position_m - wall.point_m, wall.normal);
  g.normal = -wall.normal;
  g.velocity_normal = g.normal;
  g.overlap_m = i.radius_m - g.distance_m;
  g.effective_radius_m = i.radius_m;  // effective_radius(r_i, +inf)
  g.effective_mass_kg = i.mass_kg;    // effective_mass(m_i, +inf)
  g.contact_arm_i_m = i.radius_m - 0.5 * g.overlap_m;
  g.contact_arm_j_m = 0.0;
  g.relative_angular_velocity_rad_s = i.angular_velocity_rad_s;
  detail::split_velocity(g, i.velocity_m_s - wall.velocity_m_s, g.contact_arm_i_m * i.angular_velocity_rad_s);
  return g;
}

// The stiffnesses and damping coefficients of a contact at its current overlap: what a law's
// force uses, and what a time-step estimate needs.
struct ContactCoefficients {
  double normal_stiffness_n_m = 0.0;      // k_n
  double tangential_stiffness_n_m = 0.0;  // k_t
  double normal_damping_n_s_m = 0.0;      // gamma_n >= 0
  double tangential_damping_n_s_m = 0.0;  // gamma_t >= 0
};

// What a contact law returns. The force on j is -force_on_i_n (Newton's third law); for a wall
// the torque on j is meaningless and is left as computed.
struct ContactForces {
  Vec3 force_on_i_n;
  Vec3 torque_on_i_n_m;
  Vec3 torque_on_j_n_m;
  double normal_force_n = 0.0;   // F_n, pushing i along -n; >= 0 unless a law's limit_force is off
  Vec3 tangential_force_on_i_n;  // F_t, in the full-step tangent plane
  bool sliding = false;          // the Coulomb limit was reached this step
};

// Forces and torques of one contact from its normal force magnitude, its tangential force on i
// and a rolling-resistance torque on i. The tangential force acts at the contact point:
// torque on i = (c_i n) x F_t; on j, the force -F_t at arm -c_j n gives (c_j n) x F_t. This is
// LIGGGHTS's torque_i = -cri (e_n x F_t), torque_j = -crj (e_n x F_t) with e_n = -n
// (tangential_model_history.h), and LAMMPS's -(R - delta/2) n x F_t (pair granular doc).
inline ContactForces assemble_contact_forces(const ContactGeometry& g, double normal_force_n,
                                             const Vec3& tangential_force_on_i_n, bool sliding,
                                             const Vec3& rolling_torque_on_i_n_m) noexcept {
  ContactForces f;
  f.normal_force_n = normal_force_n;
  f.tangential_force_on_i_n = tangential_force_on_i_n;
  f.sliding = sliding;
  f.force_on_i_n = tangential_force_on_i_n - normal_force_n * g.normal;
  Vec3 n_x_ft = cross(g.normal, tangential_force_on_i_n);
  f.torque_on_i_n_m = g.contact_arm_i_m * n_x_ft + rolling_torque_on_i_n_m;
  f.torque_on_j_n_m = g.contact_arm_j_m * n_x_ft - rolling_torque_on_i_n_m;
  return f;
}

// The tangential velocity in the plane of the force: v_t itself, or, when it was split against
// the half-step normal (synchronized), v_t turned into the full-step plane keeping its magnitude
// (LAMMPS synchronized_verlet: "Rotating vtr for damping term in nx direction").
inline Vec3 tangential_velocity_in_force_plane(const ContactGeometry& g) noexcept {
  Vec3 turned = g.tangential_velocity_m_s;
  rotate_into_plane(turned, g.normal);
  // One comparison of a double (zero exactly when the two normals are equal), not a combined
  // bool: the form a vectoriser turns into a blend.
  const double differs = std::abs(g.velocity_normal.x - g.normal.x) + std::abs(g.velocity_normal.y - g.normal.y) +
                         std::abs(g.velocity_normal.z - g.normal.z);
  return select(differs > 0.0, turned, g.tangential_velocity_m_s);
}

// What every law does once it knows its coefficients at this overlap (hertz_mindlin.hpp,
// linear.hpp): F_n = k_n delta + gamma_n v_n, never attractive if limit_force, the tangential
// spring-dashpot-slider on the (already updated) history, rolling resistance on the elastic
// normal force, and the forces and torques on both spheres. The contact must be touching.
struct SpringDashpotSwitches {
  double friction = 0.0;
  double rolling_friction = 0.0;
  CoulombLimit coulomb_limit = CoulombLimit::spring_only;
  bool limit_force = true;
};

// Whether a law has rolling resistance (mu_r > 0). Without it the torque is zero and need not be
// computed: a square root and a division per contact in a loop whose cost is its square roots
// and divisions (the engines choose `off` when mu_r = 0; `on` with mu_r = 0 gives the same forces).
enum class RollingResistance { off, on };

constexpr RollingResistance rolling_of(double rolling_friction) noexcept {
  return rolling_friction != 0.0 ? RollingResistance::on : RollingResistance::off;
}
constexpr RollingResistance rolling_of(const SpringDashpotSwitches& law) noexcept {
  return rolling_of(law.rolling_friction);
}

// The Coulomb limit, limit_force and rolling as template parameters: a vectorised loop over
// contacts must not contain a choice between laws (law.coulomb_limit and law.limit_force are then
// not read, nor law.rolling_friction with RollingResistance::off; the overload below reads them and
// dispatches).
template <CoulombLimit kLimit, bool kLimitForce, RollingResistance kRolling = RollingResistance::on>
inline ContactForces spring_dashpot_force(const ContactCoefficients& c, const SpringDashpotSwitches& law,
                                          const ContactGeometry& g, Vec3& xi_m) noexcept {
  const double elastic_n = c.normal_stiffness_n_m * g.overlap_m;
  const double damped_n = elastic_n + c.normal_damping_n_s_m * g.normal_velocity_m_s;
  double normal_n = damped_n;
  if constexpr (kLimitForce) normal_n = std::max(damped_n, 0.0);  // never attractive
  Vec3 v_t = tangential_velocity_in_force_plane(g);
  bool sliding = false;
  Vec3 tangential = tangential_spring_force<kLimit>(c.tangential_stiffness_n_m, c.tangential_damping_n_s_m,
                                                    law.friction, normal_n, v_t, xi_m, sliding);
  Vec3 rolling{};
  if constexpr (kRolling == RollingResistance::on)
    rolling = rolling_resistance_torque(law.rolling_friction, g.effective_radius_m, elastic_n,
                                        g.relative_angular_velocity_rad_s, g.normal);
  return assemble_contact_forces(g, normal_n, tangential, sliding, rolling);
}

inline ContactForces spring_dashpot_force(const ContactCoefficients& c, const SpringDashpotSwitches& law,
                                          const ContactGeometry& g, Vec3& xi_m) noexcept {
  const bool spring_only = law.coulomb_limit == CoulombLimit::spring_only;
  if (law.limit_force)
    return spring_only ? spring_dashpot_force<CoulombLimit::spring_only, true>(c, law, g, xi_m)
                       : spring_dashpot_force<CoulombLimit::total_force, true>(c, law, g, xi_m);
  return spring_only ? spring_dashpot_force<CoulombLimit::spring_only, false>(c, law, g, xi_m)
                     : spring_dashpot_force<CoulombLimit::total_force, false>(c, law, g, xi_m);
}

}  // namespace poresift::contact
