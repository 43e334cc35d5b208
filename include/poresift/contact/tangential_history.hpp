#pragma once
// The tangential spring ("shear history") of a contact: how the integrator updates it each step,
// and the spring-dashpot-slider force it produces with its Coulomb limit. Both the Hertz-Mindlin
// and the linear law use these; only their k_t and gamma_t differ. Pure inline functions.
//
// Conventions (docs/contact_laws.md): n is the unit contact normal from i to j; v_t is the
// tangential part of the velocity of i's surface relative to j's at the contact point; xi (the
// history, m) is the accumulated v_t dt, kept in the tangent plane; the spring force on i is
// -k_t xi, which opposes the accumulated slip of i.
#include <array>
#include <cmath>

#include "poresift/geometry/vec3.hpp"
#include "poresift/run/enum_names.hpp"

namespace poresift::contact {

// How the history follows a contact plane that turns during the step.
//
// standard: what LIGGGHTS 3.8 does (src/tangential_model_history.h, `tangential history`), and
//   LAMMPS's classic pair styles gran/hooke/history and gran/hertz/history: add v_t dt, with the
//   half-step velocity of velocity Verlet, then remove the component of xi along the full-step
//   normal (a projection; the magnitude is NOT restored):
//     xi <- xi + v_t dt;   xi <- xi - (xi.n) n.
//   A history turned by an angle theta keeps |xi| cos(theta) of its length.
//   (LAMMPS's newer pair granular, tangential linear_history/mindlin, instead first rotates xi
//   into the plane keeping |xi| -- rotate_into_plane below -- and then adds v_t dt. The two
//   differ by |xi| (1 - cos theta) ~ |xi| theta^2/2 per step.)
//
// synchronized: Vyas et al., "Synchronized velocity-Verlet ...", Comput. Phys. Commun. 310 (2025)
//   109524, merged in LAMMPS as the pair granular keyword `synchronized_verlet` (lammps/lammps PR
//   #4351, src/GRANULAR/gran_sub_mod_tangential.cpp). In velocity Verlet the forces at t+dt are
//   computed from positions at t+dt but velocities at t+dt/2, so the standard update adds a
//   half-step velocity in a full-step plane. The synchronized update works in the half-step
//   plane, with n_half the normal of x_j - x_i taken back half a step along the half-step
//   velocities, then turns the result into the full-step plane:
//     xi <- rotate_into_plane(xi, n_half);  xi <- xi + v_t dt  (v_t split against n_half);
//     xi <- rotate_into_plane(xi, n_full).
//   The tangential damping force then uses v_t turned into the full-step plane the same way.
enum class TangentialScheme { standard, synchronized };
inline constexpr std::array<run::NamedValue<TangentialScheme>, 2> kTangentialSchemeNames{
    {{"synchronized", TangentialScheme::synchronized}, {"standard", TangentialScheme::standard}}};

// Where the Coulomb limit |F_t| <= mu F_n is applied.
//
// spring_only: LIGGGHTS 3.8 (tangential_model_history.h). The spring force k_t |xi| alone is
//   compared with mu F_n. On slip the spring force is scaled down to mu F_n, the history set to
//   match it, xi = -F_t/k_t (i.e. xi is scaled by the same ratio), and the dashpot is dropped:
//   F_t = mu F_n exactly. While sticking, F_t = -k_t xi - gamma_t v_t; because the dashpot is
//   not limited, |F_t| can then exceed mu F_n (by at most gamma_t |v_t|).
// total_force: LAMMPS pair granular (gran_sub_mod_tangential.cpp, Luding 2008 Eq. 20): the total
//   -k_t xi - gamma_t v_t is compared with mu F_n and scaled down to it on slip, and the history
//   becomes the elastic part of the limited force, xi = -(F_t + gamma_t v_t)/k_t. Then
//   |F_t| <= mu F_n always.
enum class CoulombLimit { spring_only, total_force };

// Turns v into the plane normal to the unit vector n, keeping |v|: the LAMMPS helper
// GranSubMod::rotate_rescale_vec (Luding, Granular Matter 10 (2008) 235, Eq. 17, which LAMMPS
// applies as projection + rescaling). A v along n has no direction left in the plane: it
// becomes zero, as in LAMMPS.
// One square root and one division (of the squared lengths), not two norms: this runs up to three
// times per contact per step in the synchronized scheme. Branch-free, so that an engine can
// vectorise the contact law across contacts: a v already in the plane has after2 == before2 and
// is multiplied by exactly 1.
inline void rotate_into_plane(Vec3& v, const Vec3& n) noexcept {
  const double along = dot(v, n);
  const double before2 = norm2(v);
  v -= along * n;
  const double after2 = norm2(v);
  v *= after2 > 0.0 ? std::sqrt(before2 / after2) : 0.0;
}

// Component-wise choice, the form a vectorising compiler turns into a blend.
inline Vec3 select(bool condition, const Vec3& if_true, const Vec3& if_false) noexcept {
  return {condition ? if_true.x : if_false.x, condition ? if_true.y : if_false.y,
          condition ? if_true.z : if_false.z};
}

// The history update of one step, called by the integrator after the half-step kick and drift and
// before the force of the step. v_t_half: tangential relative velocity at the contact point, from
// half-step velocities, split against n_half (synchronized) or n_full (standard); n_half and
// n_full: unit normals at t + dt/2 and t + dt. The standard scheme does not use n_half.
// dt = 0 applies only the frame update.
inline void update_tangential_history(Vec3& xi, const Vec3& v_t_half, double dt_s, const Vec3& n_half,
                                      const Vec3& n_full, TangentialScheme scheme) noexcept {
  if (scheme == TangentialScheme::standard) {
    xi += dt_s * v_t_half;
    xi -= dot(xi, n_full) * n_full;
  } else {
    rotate_into_plane(xi, n_half);
    xi += dt_s * v_t_half;
    rotate_into_plane(xi, n_full);
  }
}

// The tangential force on i from a spring k_t (N/m), a dashpot gamma_t (N s/m), Coulomb friction
// mu against the normal force F_n (N; its magnitude is used, as in LIGGGHTS), and the history xi,
// which is rescaled on slip.
// v_t: tangential relative velocity in the plane of the force (the full-step plane).
struct TangentialForce {
  Vec3 force_on_i_n;
  bool sliding = false;
};

// The tangential force of one limit, branch-free (see rotate_into_plane), as a plain Vec3 (an
// aggregate with a flag is not split into registers inside a vectorised loop); the limit is a
// template parameter so that a vectorised loop over contacts has no choice of law left in it.
template <CoulombLimit kLimit>
inline Vec3 tangential_spring_force(double kt_n_m, double gamma_t_n_s_m, double friction, double normal_force_n,
                                    const Vec3& v_t_m_s, Vec3& xi_m, bool& sliding) noexcept {
  const double limit_n = friction * std::abs(normal_force_n);  // LIGGGHTS: xmu * fabs(Fn)
  Vec3 spring = -kt_n_m * xi_m;
  Vec3 total = spring - gamma_t_n_s_m * v_t_m_s;
  if constexpr (kLimit == CoulombLimit::spring_only) {
    // LIGGGHTS: Ft *= ratio; shear = -Ft/kt, i.e. xi *= ratio; no dashpot while sliding.
    // Squared magnitudes, so that the test itself needs no square root.
    const double spring2 = kt_n_m * kt_n_m * norm2(xi_m);
    sliding = spring2 > limit_n * limit_n;
    const double ratio = sliding ? limit_n / std::sqrt(spring2) : 1.0;
    xi_m *= ratio;
    return select(sliding, spring * ratio, total);
  } else {
    // The elastic part of the limited force becomes the history: -k_t xi = F_t + gamma_t v_t.
    const double total2 = norm2(total);
    sliding = total2 > limit_n * limit_n;
    Vec3 limited = total * (sliding ? limit_n / std::sqrt(total2) : 1.0);
    Vec3 limited_xi = select(kt_n_m > 0.0, (limited + gamma_t_n_s_m * v_t_m_s) * (-1.0 / kt_n_m), Vec3{});
    xi_m = select(sliding, limited_xi, xi_m);
    return limited;
  }
}

inline Vec3 tangential_spring_force(double kt_n_m, double gamma_t_n_s_m, double friction, double normal_force_n,
                                    const Vec3& v_t_m_s, Vec3& xi_m, CoulombLimit limit, bool& sliding) noexcept {
  if (limit == CoulombLimit::spring_only)
    return tangential_spring_force<CoulombLimit::spring_only>(kt_n_m, gamma_t_n_s_m, friction, normal_force_n, v_t_m_s,
                                                              xi_m, sliding);
  return tangential_spring_force<CoulombLimit::total_force>(kt_n_m, gamma_t_n_s_m, friction, normal_force_n, v_t_m_s,
                                                            xi_m, sliding);
}

inline TangentialForce tangential_force(double kt_n_m, double gamma_t_n_s_m, double friction,
                                        double normal_force_n, const Vec3& v_t_m_s, Vec3& xi_m,
                                        CoulombLimit limit) noexcept {
  TangentialForce t;
  t.force_on_i_n = tangential_spring_force(kt_n_m, gamma_t_n_s_m, friction, normal_force_n, v_t_m_s, xi_m, limit,
                                           t.sliding);
  return t;
}

}  // namespace poresift::contact
