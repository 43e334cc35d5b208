#pragma once
// The DEM engine: spheres, plane walls, a periodic or bounded box, contacts by any law registered
// in contact/laws.hpp, integrated by velocity Verlet with rotations.
//
// One step (LAMMPS/LIGGGHTS fix nve/sphere + pair gran, HOOMD "small operations"):
//   1. half kick    v += (dt/2) F/m,  w += (dt/2) T/I          (moving particles only)
//   2. drift        x += dt v, wrapped into the box on periodic axes; walls move by dt v_wall
//   3. neighbours   rebuilt when two particles may have closed in by more than the skin
//                   since the last build (the rule in neighbor_list.hpp)
//   4. forces       at x(t+dt) with v(t+dt/2): pairs, walls, gravity. Each contact's history is
//                   first advanced by contact::update_tangential_history with the configured
//                   scheme; contact::sphere_sphere_geometry supplies the half-step normal
//                   n_half = unit((x_j - x_i) - (dt/2)(v_j - v_i)) and splits v_rel against it
//                   for the synchronized scheme (Vyas et al., CPC 310 (2025) 109524).
//   5. half kick    v += (dt/2) F/m,  w += (dt/2) T/I
//   6. servo walls  new velocity from the force just computed (walls.hpp)
//   7. blow-up check (below)
// Spheres are isotropic, so w' = T/I has no gyroscopic term.
//
// Threads (OpenMP): one parallel region per step; each particle's force is summed in a fixed
// order on one thread, so results are bit-identical for any number of threads. Inside, the moving
// particles are kept in a spatial order that is part of the checkpoint (DynamicState::order).
// How the team splits, meets and balances a step: src/dem/simulation_impl.hpp.
//
// Everything public speaks the given order: particles(), velocities_m_s(), neighbor_list(),
// dynamic_state()/restore(), error messages. particles() and neighbor_list() return a copy in
// that order, refreshed when they are called after a step (O(N), O(pairs log pairs)); while the
// particles are in the given order (small systems) they return the engine's own arrays.
//
// Blow-up detection: after each step every moving particle's position and velocity must be
// finite; every blowup_window_steps steps the kinetic energy must not exceed
// blowup_energy_factor x the reference of the window's start, max(KE, normal elastic energy,
// floor), where the floor (automatic unless set) is sum 1/2 m (|g| t_w + max |v_wall|)^2, the
// kinetic energy gravity and walls could give particles from rest over the window t_w. Gravity
// alone can at most quadruple the reference over a window (KE_end <= 2 KE + 2 floor), so the
// default factor of 100 fires only on a genuine instability. Either failure throws
// std::runtime_error naming the step, the particle and the value.
#include <array>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/laws.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/dem/neighbor_list.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/timestep.hpp"
#include "poresift/dem/walls.hpp"
#include "poresift/geometry/vec3.hpp"
#include "poresift/simd/isa.hpp"

namespace poresift::dem {

struct SimulationConfig {
  double dt_s = 0.0;
  Vec3 gravity_m_s2{};
  contact::TangentialScheme scheme = contact::TangentialScheme::synchronized;
  // The contact law and its parameters: any law registered in contact/laws.hpp, e.g.
  // contact::LinearLaw::Parameters{k_n, k_t}. Hertz-Mindlin by default.
  contact::LawParameters law = contact::HertzMindlinLaw::Parameters{};
  double skin_m = 0.0;                            // Verlet skin, > 0
  bool limit_force = true;  // never attractive (docs/contact_laws.md: raises the effective e at low e)
  contact::CoulombLimit coulomb_limit = contact::CoulombLimit::spring_only;  // LIGGGHTS 3.8
  bool tangential_damping = true;                                           // LIGGGHTS default
  // Time-step guard: dt <= fraction x the law's reference time (the smallest Rayleigh time, or
  // the smallest contact time of a spring law); timestep.hpp. +inf disables it.
  double max_time_step_fraction = 0.2;
  double impact_speed_m_s = 1.0;  // for the Hertz contact time in time_step_report()
  // Blow-up detection (see above). window 0 disables the energy test (NaN is always checked).
  std::size_t blowup_window_steps = 1000;
  double blowup_energy_factor = 100.0;
  double blowup_energy_floor_j = -1.0;  // < 0: automatic
  int threads = 0;                      // OpenMP threads; 0: omp_get_max_threads()
  // Spatial sort (src/dem/simulation_impl.hpp): every this many steps (0: never), for systems
  // with at least this many moving particles.
  std::size_t spatial_sort_period_steps = 1000;
  std::size_t spatial_sort_min_particles = 512;
  // Which vector instructions the contact batch runs with (simd/isa.hpp; picked once, at
  // construction). Every choice gives the same bits; automatic takes the widest the processor
  // has, and one it lacks is refused.
  simd::Isa isa = simd::Isa::automatic;
};

struct KineticEnergy {
  double translational_j = 0.0;
  double rotational_j = 0.0;
  double total() const noexcept { return translational_j + rotational_j; }
};

struct ContactStatistics {
  std::size_t pair_contacts = 0;  // particle pairs with overlap > 0
  std::size_t wall_contacts = 0;
  // delta / D with D = r_i + r_j (the diameter for equal spheres; 2 r_i for a wall)
  double mean_overlap_over_d = 0.0;
  double max_overlap_over_d = 0.0;
};

using Tensor3 = std::array<std::array<double, 3>, 3>;

// What a checkpoint needs beyond the particles' positions and velocities for a resumed run to be
// bit-identical to an uninterrupted one: the forces and torques of the last evaluation (the next
// half kick uses them; recomputing them from full-step velocities would change the damping
// terms), every non-zero tangential spring, the walls' state and the step count. The neighbour
// list is not needed: its content does not change any force (neighbor_list.hpp). The engine's
// internal particle order is (it sets the order of the force sums): order[a] = the particle at
// internal slot a; empty: the given order. Everything else is in the given order.
struct PairHistory {
  std::uint32_t i = 0, j = 0;  // i < j
  Vec3 history_m;
};
struct WallHistory {
  std::uint32_t particle = 0, wall = 0;
  Vec3 history_m;
};
struct DynamicState {
  std::size_t step = 0;
  std::vector<Vec3> force_n;     // per particle
  std::vector<Vec3> torque_n_m;  // per particle
  std::vector<PairHistory> pair_histories;  // non-zero springs, in (i, j) order
  std::vector<WallHistory> wall_histories;  // non-zero springs, in (particle, wall) order
  std::vector<double> wall_position_m;
  std::vector<double> wall_velocity_m_s;
  std::vector<std::uint32_t> order;  // internal slot -> particle; empty: identity
};

class Simulation {
 public:
  using Observer = std::function<void(const Simulation&)>;

  // Validates everything (materials, indices, radii, masses, walls, skin, box against the cutoff,
  // the time step) and throws std::invalid_argument with the first problem. Wraps positions on
  // periodic axes, sets frozen particles' velocities to zero, builds the neighbour list and
  // computes the forces at t = 0.
  Simulation(Particles particles, std::vector<contact::Material> materials, std::vector<Wall> walls, bed::Box box,
             SimulationConfig config);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;
  Simulation(const Simulation& other);  // an independent copy of the whole state
  Simulation& operator=(const Simulation& other);

  void step();

  // The state a checkpoint saves (see DynamicState), and its restoration into a simulation built
  // from the checkpoint's particles (positions, velocities, angular velocities) and the same
  // scene. restore() throws std::invalid_argument if the state does not fit this simulation (sizes,
  // indices, a spring between particles that are not neighbours, a frozen particle's state, an
  // order that is not a permutation).
  DynamicState dynamic_state() const;
  void restore(const DynamicState& state);
  // n_steps steps; observer(*this) after every `every`-th of them (every = 0: never).
  void run(std::size_t n_steps, const Observer& observer = {}, std::size_t every = 0);

  // The particles in the given order. The reference stays valid for the simulation's life; its
  // contents are those of the last call (call again after stepping).
  const Particles& particles() const noexcept;
  // Between steps, for relaxation drivers (FIRE, velocity rescaling): velocities may be changed
  // and take effect in the next half kick and dashpots exactly as if the integrator had produced
  // them. Frozen particles' entries must stay zero (they are never integrated). The span is
  // particles()'s array: write through it before the next step.
  std::span<Vec3> velocities_m_s() noexcept;
  std::span<Vec3> angular_velocities_rad_s() noexcept;
  // The same for drivers whose arithmetic does not depend on which particle is which (FIRE's
  // sums and mixing): the velocities, angular velocities, forces and torques in the engine's own
  // order (order()), without the copies into the given order that particles() makes. Writes take
  // effect as those through velocities_m_s() do; use one of the two between two steps, not both.
  // (Those copies are O(N) per call: a noticeable share of a FIRE step on a large bed.)
  struct UnorderedKinematics {
    std::span<Vec3> velocity_m_s, angular_velocity_rad_s;
    std::span<const Vec3> force_n, torque_n_m;
  };
  UnorderedKinematics unordered_kinematics() noexcept;
  // A servo wall's target pressure (Pa, finite, >= 0), read afresh at every step. Throws
  // std::invalid_argument for another kind of wall or a bad value.
  void set_servo_target_pressure(std::size_t wall, double pressure_pa);
  const std::vector<Wall>& walls() const noexcept;
  const std::vector<contact::Material>& materials() const noexcept;
  const bed::Box& box() const noexcept;
  const SimulationConfig& config() const noexcept;
  // In the given order (see particles()).
  const NeighborList& neighbor_list() const;
  // The internal order: order()[a] = the particle at internal slot a (diagnostics, tests).
  std::span<const std::uint32_t> order() const noexcept;
  std::size_t step_count() const noexcept;
  std::size_t neighbor_build_count() const noexcept;
  double time_s() const noexcept;
  const TimeStepReport& time_step_report() const noexcept;

  // Diagnostics, computed on demand from the current state (serial, fixed order).
  KineticEnergy kinetic_energy() const noexcept;
  // Normal elastic energy of the contacts, as the law gives it (elastic_energy_j: Hertz
  // (8/15) E* sqrt(r*) delta^(5/2), linear k_n delta^2 / 2). Tangential springs are not included.
  double elastic_energy() const noexcept;
  // The law's elastic normal force at overlap delta > 0 of a contact between materials a and b
  // (a wall's material for a wall) with effective radius r* (static checks; packing/equilibrium).
  double elastic_normal_force_n(std::uint32_t material_a, std::uint32_t material_b, double r_star_m,
                                double overlap_m) const noexcept;
  Vec3 momentum() const noexcept;  // sum m v over moving particles
  ContactStatistics contact_statistics() const noexcept;
  // The force the particles exert on wall w (N), from the last force evaluation.
  Vec3 wall_force(std::size_t w) const noexcept;
  // The Love-Weber stress of the packing, compression positive (Pa):
  //   sigma_ab = (1/V) [ sum_pairs f_a l_b + sum_wall contacts f_a l_b ],
  // pairs: f = force exerted by i on j, l = x_j - x_i (minimum image); wall contacts: f = force
  // exerted by the particle on the wall, l = x_contact - x_i (the contact point at r_i - delta/2).
  // Static equilibrium makes this sum_p sum_c (x_c - x_p) (x) (-f_c on p) / V, the average
  // stress in V. volume_m3 <= 0: bounded_volume(). The wall contact point lies delta/2 inside the
  // wall plane, so against V between the walls sigma exceeds the wall pressure by O(delta/H).
  Tensor3 love_weber_stress(double volume_m3 = 0.0) const noexcept;
  // The box volume with each bounded axis that has a wall on both sides measured between the walls.
  double bounded_volume() const noexcept;

 private:
  // The engine's state and the per-step code (src/dem/simulation_impl.hpp): thread splits, the
  // team barrier, per-thread clocks, the internal order. The steps run inside Impl on its members
  // directly; the only indirection is this pointer, once per call.
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace poresift::dem
