#pragma once
// FIRE, the fast inertial relaxation engine (Bitzek, Koskinen, Gähler, Moseler & Gumbsch,
// Phys. Rev. Lett. 97 (2006) 170201; FIRE 2.0: Guénolé et al., Comput. Mater. Sci. 175 (2020)
// 109584), as a driver of dem::Simulation: the engine integrates (velocity Verlet, contacts,
// walls, servo), and after each step FIRE rewrites the velocities:
//   P = sum_i F_i . v_i + T_i . w_i                    (power of the forces and torques)
//   P > 0:  v <- (1 - alpha) v + alpha |v| F / |F|     (the same for w with T; global norms)
//           after delay_steps such steps in a row, alpha <- alpha * alpha_decay
//   P <= 0: v <- 0, w <- 0, alpha <- alpha_start       (uphill: quench and restart)
// so that the system runs downhill with its inertia, is steered towards the force, and stops
// the moment it starts climbing. It reaches the static state of a damped-MD run (a local energy
// minimum; with friction, a state with the same contact network) in far fewer steps, since it
// removes kinetic energy at every overshoot instead of dissipating it slowly in the dashpots.
//
// The velocities are rewritten through dem::Simulation::velocities_m_s() and
// angular_velocities_rad_s(), between steps. Not done here, for want of an interface:
//   * the adaptive time step of FIRE (dt <- min(dt f_inc, dt_max) / dt f_dec): dem::Simulation
//     has a fixed dt, so dt stays at the protocol's value (FIRE 2.0 with f_inc = f_dec = 1);
//   * FIRE 2.0's half-step position correction on P <= 0 (positions are the engine's).
#include <cstddef>
#include <span>

#include "poresift/dem/simulation.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::packing {

struct FireOptions {
  double alpha_start = 0.1;   // Bitzek et al.'s value
  double alpha_decay = 0.99;  // f_alpha
  std::size_t delay_steps = 5;  // N_min: positive steps before alpha starts to shrink
  bool rotations = true;      // mix and quench angular velocities with the torques too
};

struct FireState {
  double alpha = 0.1;
  std::size_t positive_steps = 0;  // steps with P > 0 since the last quench
  std::size_t quenches = 0;        // P <= 0 events so far
};

// The kernel, on plain arrays (equal lengths; w and t may be empty when rotations are off):
// returns P and updates v, w and the state. Particles with F = 0 and v = 0 (frozen ones) stay at
// rest. Serial and in index order, so the result does not depend on the thread count.
double fire_mix(std::span<Vec3> v, std::span<const Vec3> f, std::span<Vec3> w, std::span<const Vec3> t,
                const FireOptions& options, FireState& state) noexcept;

// One FIRE update of sim's velocities after a step (the forces of that step's evaluation).
double fire_update(dem::Simulation& sim, const FireOptions& options, FireState& state);

}  // namespace poresift::packing
