#pragma once
// The DEM engine: spheres, plane walls, a periodic or bounded box, Hertz-Mindlin or linear
// contacts (poresift::contact), integrated by velocity Verlet with rotations.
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
// Threads (OpenMP): one parallel region per step runs the phases (HOOMD's one kernel per phase,
// without a fork and join per phase). The particles are split into contiguous ranges of rows of
// the neighbour list, one a thread (prepare_split: cut where an estimate of the work, corrected
// by how long each thread took over its last share, is equal: rebalance);
// a thread drifts, sums, integrates and finishes only its own particles, and evaluates its rows'
// pairs. A pair of its rows whose j belongs to another thread is evaluated by that thread as well,
// from its own copy of the tangential spring (LAMMPS across processors with `newton off`): the
// two copies see the same inputs and run the same code, so they never differ. Each particle's
// sum is then gravity, its pairs in (i, j) order (first those where it is j, then those where it
// is i), then its walls in wall order, on one thread, whatever the team size: no atomics, no
// reduction whose order depends on the thread count, results bit-identical for any number of
// threads. The drift's half kick goes to arrays of its own (half-step v and w), which the pair
// loops and the walls read, since the owners kick v and w as soon as their particles are
// finished while another thread may still read them. The neighbour rebuild runs between the
// drift and the forces, on the steps that need it, in an `omp single` whose barrier lets the
// other threads take the rebuild's tasks (NeighborList's size classes); the walls move before the
// region.
//
// Spatial order (LAMMPS `atom_modify sort`, HOOMD SFCPackTuner): inside the engine the moving
// particles are kept in the order of a grid of cells one cutoff (2 r_max + skin) wide, the longest
// extent slowest (z for a settling column), re-sorted every spatial_sort_period_steps steps
// (steps that are multiples of it, and at construction). Why: a thread's static share of the
// particle and pair loops is then one slab of space, so the pairs it gathers were written by
// itself, not by the other core in the same step (a coherence miss per pair in insertion order;
// two threads were slower than one), and the pairs that two threads share are few (one plane).
// Frozen particles come first, in their given relative order: they are never written, and a
// moving particle's contacts with them are summed in increasing frozen index, as
// percolation::FinesEngine does. The order is a function of the positions at
// those steps (ties by given index), so it does not depend on the thread count, and it is part of
// the DynamicState. A sort renames the neighbour list (NeighborList::relabel); it does not
// rebuild it. Systems with fewer moving particles than spatial_sort_min_particles are not
// sorted: they run on one thread and fit in cache.
//
// Everything public speaks the given order: particles(), velocities_m_s(), neighbor_list(),
// dynamic_state()/restore(), error messages. particles() and neighbor_list() return a copy in
// that order, refreshed when they are called after a step (O(N), O(pairs log pairs)); while the
// particles are in the given order (small systems) they return the engine's own arrays.
//
// Cost model (why the loops look as they do): in a settling or percolating system most listed
// pairs and most (particle, wall) slots are not touching at any step. Those cost one distance
// test and no writes: a pair's history and outputs are cleared only on the step it separates,
// and nothing else reads an unflagged pair. The rebuild rule's displacement pass is folded into
// the drift.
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
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <span>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/hertz_mindlin.hpp"
#include "poresift/contact/linear.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/dem/neighbor_list.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/timestep.hpp"
#include "poresift/dem/walls.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::dem {

enum class ContactModel { hertz_mindlin, linear };

struct SimulationConfig {
  double dt_s = 0.0;
  Vec3 gravity_m_s2{};
  contact::TangentialScheme scheme = contact::TangentialScheme::synchronized;
  ContactModel model = ContactModel::hertz_mindlin;
  double linear_normal_stiffness_n_m = 0.0;       // k_n (linear model only; > 0)
  double linear_tangential_stiffness_n_m = -1.0;  // k_t; < 0: (2/7) k_n (linear.hpp)
  double skin_m = 0.0;                            // Verlet skin, > 0
  bool limit_force = true;  // never attractive (docs/contact_laws.md: raises the effective e at low e)
  contact::CoulombLimit coulomb_limit = contact::CoulombLimit::spring_only;  // LIGGGHTS 3.8
  bool tangential_damping = true;                                           // LIGGGHTS default
  // Time-step guard: dt <= fraction x smallest Rayleigh time (linear model: x smallest linear
  // contact time); timestep.hpp. +inf disables it.
  double max_time_step_fraction = 0.2;
  double impact_speed_m_s = 1.0;  // for the Hertz contact time in time_step_report()
  // Blow-up detection (see above). window 0 disables the energy test (NaN is always checked).
  std::size_t blowup_window_steps = 1000;
  double blowup_energy_factor = 100.0;
  double blowup_energy_floor_j = -1.0;  // < 0: automatic
  int threads = 0;                      // OpenMP threads; 0: omp_get_max_threads()
  // Spatial sort (above): every this many steps (0: never), for systems with at least this many
  // moving particles.
  std::size_t spatial_sort_period_steps = 1000;
  std::size_t spatial_sort_min_particles = 512;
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
  // (FIRE at 15,000 spheres spent about a fifth of its step in those copies.)
  struct UnorderedKinematics {
    std::span<Vec3> velocity_m_s, angular_velocity_rad_s;
    std::span<const Vec3> force_n, torque_n_m;
  };
  UnorderedKinematics unordered_kinematics() noexcept;
  // A servo wall's target pressure (Pa, finite, >= 0), read afresh at every step. Throws
  // std::invalid_argument for another kind of wall or a bad value.
  void set_servo_target_pressure(std::size_t wall, double pressure_pa);
  const std::vector<Wall>& walls() const noexcept { return walls_; }
  const std::vector<contact::Material>& materials() const noexcept { return materials_; }
  const bed::Box& box() const noexcept { return box_; }
  const SimulationConfig& config() const noexcept { return config_; }
  // In the given order (see particles()).
  const NeighborList& neighbor_list() const;
  // The internal order: order()[a] = the particle at internal slot a (diagnostics, tests).
  std::span<const std::uint32_t> order() const noexcept { return order_; }
  std::size_t step_count() const noexcept { return step_; }
  std::size_t neighbor_build_count() const noexcept { return neighbors_.build_count(); }
  double time_s() const noexcept { return static_cast<double>(step_) * config_.dt_s; }
  const TimeStepReport& time_step_report() const noexcept { return time_report_; }

  // Diagnostics, computed on demand from the current state (serial, fixed order).
  KineticEnergy kinetic_energy() const noexcept;
  // Normal elastic energy of the contacts: Hertz (8/15) E* sqrt(r*) delta^(5/2) (the integral of
  // hertz_force), linear k_n delta^2 / 2. Tangential springs are not included.
  double elastic_energy() const noexcept;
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
  void validate_and_prepare();
  // Spatial order: the sorted order of the current state; moving the internal arrays to an order.
  std::vector<std::uint32_t> spatial_order() const;
  void apply_order(const std::vector<std::uint32_t>& order);
  // Copies the velocities written through velocities_m_s() into the internal arrays.
  void take_user_velocities();
  // The phases of a step. Each is an orphaned OpenMP worksharing loop: called inside the step's
  // parallel region it is shared by the team, called outside (the constructor) it runs serially.
  void drift();
  // step() in pieces, for run()'s one parallel region: begin_step and end_step on one thread,
  // team_phases (drift, neighbours, forces) on the whole team.
  int step_team() const noexcept;
  void begin_step(int team);
  void team_phases(std::exception_ptr& failure);
  void end_step();
  bool sort_due() const noexcept;
  bool rebuild_due() const noexcept;  // after the drift
  void refresh_neighbours();          // one thread (and the rebuild's tasks): sort, rebuild
  void forces(double history_dt_s, bool kick);
  // The pair loops of this thread (its incoming pairs, its rows), then its particles finished.
  template <class Pair>
  void pair_forces(const std::vector<Pair>& table, double history_dt_s, bool kick);
  // Walls, the force and torque, the kick and the finiteness test of this thread's moving
  // particles, their pair sums complete.
  template <class Pair>
  void finish_particles(const std::vector<Pair>& table, double history_dt_s, bool kick);
  void resize_pair_arrays();
  void reset_thread_slots(int team);
  std::size_t first_non_finite() const noexcept;
  void update_servos();
  void check_energy();
  [[noreturn]] void throw_non_finite(std::size_t p) const;
  double energy_floor_j() const noexcept;
  int threads() const noexcept;

  SimulationConfig config_;
  bed::Box box_;
  Particles particles_;
  std::vector<contact::Material> materials_;
  std::vector<Wall> walls_;
  MinimumImage image_;
  NeighborList neighbors_;
  TimeStepReport time_report_;

  std::size_t material_count_ = 0;
  std::vector<contact::HertzMindlinPair> hertz_pairs_;  // [material_i * M + material_j]
  std::vector<contact::LinearPair> linear_pairs_;
  std::vector<std::uint32_t> mobile_;  // indices of particles that move
  std::vector<double> contact_mass_;   // m, +inf for frozen
  std::vector<double> inv_mass_;
  std::vector<double> inv_inertia_;

  // Per pair (neighbour-list order): force on i, valid where pair_touching_ is set (the pair
  // touched at the last evaluation; right after a rebuild: its history may be non-zero).
  std::vector<Vec3> pair_force_;
  std::vector<std::uint8_t> pair_touching_;
  // Per particle: gravity plus the pair forces and torques summed in pair order (pair_forces),
  // reset to gravity alone when the particle is finished.
  std::vector<Vec3> accumulated_force_;
  std::vector<Vec3> accumulated_torque_;
  // How a team splits a step (prepare_split, for split_team_ threads; 0: stale after a rebuild,
  // a sort or a restore). Thread t owns the particles [row_cut_[t], row_cut_[t + 1]) (their
  // moving ones are mobile_[mobile_cut_[t] ... mobile_cut_[t + 1])), evaluates their rows of
  // pairs [pair_cut_[t], pair_cut_[t + 1]), and sums and integrates only its own particles. A
  // pair of its rows whose j another thread owns is evaluated by that thread too, from its own
  // copy of the spring: incoming_[incoming_cut_[t'] ...] (pair indices, increasing), with
  // incoming_history_ and incoming_touching_ beside them. Both copies see the same inputs and
  // run the same code, so they stay equal bit for bit.
  std::vector<std::uint32_t> row_cut_;
  std::vector<std::size_t> pair_cut_;
  std::vector<std::size_t> mobile_cut_;
  std::vector<std::uint32_t> incoming_;
  std::vector<std::size_t> incoming_cut_;
  std::vector<Vec3> incoming_history_;
  std::vector<std::uint8_t> incoming_touching_;
  // v and w at the half step (the drift's half kick; a frozen particle's velocity), what the pair
  // loops and the walls read: so the owners of particles can kick v and w while another thread
  // still reads them.
  std::vector<Vec3> half_step_velocity_;
  std::vector<Vec3> half_step_angular_velocity_;
  int split_team_ = 0;
  void prepare_split(int team);
  // The measured side of the cut: each thread's share of the estimated work (work_share_, summing
  // to 1), corrected at each split by how long each thread took over its last share (busy_), so
  // that what the estimate misses (the cores' speeds, the walls, another process on the machine)
  // is balanced too. A split changes who does what, never a result.
  struct alignas(64) BusyClock {
    std::int64_t ns = 0;
  };
  std::vector<BusyClock> busy_;
  std::vector<double> work_share_;
  void rebalance(std::size_t team);
  // This thread's moving particles, as slots of mobile_.
  std::pair<std::size_t, std::size_t> mobile_share() const noexcept;
  // Per pair: r* and m* (contact_geometry.hpp), fixed between rebuilds.
  std::vector<double> pair_effective_radius_;
  std::vector<double> pair_effective_mass_;
  // Per (particle, wall), index p * walls + w: tangential history and force on the particle
  // (zero when not touching).
  std::vector<Vec3> wall_history_;
  std::vector<Vec3> wall_force_on_particle_;
  std::vector<std::uint8_t> wall_touching_;
  // Per-thread results of a step's loops, combined in thread order by one thread (max and min
  // only, so the result does not depend on the team size). Padded against false sharing.
  struct alignas(64) ThreadSlot {
    DisplacementBound displacement;  // of the thread's movers since the last build
    std::size_t first_non_finite = 0;
  };
  std::vector<ThreadSlot> slots_;
  // The barrier between a step's phases (team_barrier()): libgomp's `omp barrier` ends in a futex
  // wake, a system call of ~1 us in this VM, even when the other thread is spinning; this one
  // spins briefly and sleeps in std::atomic::wait, which libstdc++ wakes only if someone sleeps.
  // Sense counting (generation). Copies are fresh barriers.
  class TeamBarrier {
   public:
    TeamBarrier() = default;
    TeamBarrier(const TeamBarrier&) noexcept {}
    TeamBarrier& operator=(const TeamBarrier&) noexcept { return *this; }
    void wait(int team) noexcept;

   private:
    alignas(64) std::atomic<int> arrived_{0};
    alignas(64) std::atomic<std::uint32_t> generation_{0};
  };
  TeamBarrier barrier_;
  void team_barrier() noexcept;  // barrier_.wait() inside a team; nothing on one thread
  std::vector<contact::PlaneWall> planes_;
  bool has_servo_ = false;

  std::size_t step_ = 0;
  double window_reference_j_ = 0.0;

  // Internal order (see above): order_[a] = given index of internal slot a, rank_ its inverse.
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> rank_;
  bool sorting_ = false;   // this system is sorted (size, period)
  bool permuted_ = false;  // order_ is not the identity
  // The given-order copies that particles() and neighbor_list() return while permuted_.
  mutable Particles user_;
  mutable bool user_stale_ = true;
  bool user_velocities_written_ = false;
  bool internal_velocities_written_ = false;  // through unordered_kinematics()
  mutable NeighborList user_neighbors_;
  mutable bool user_neighbors_stale_ = true;
};

}  // namespace poresift::dem
