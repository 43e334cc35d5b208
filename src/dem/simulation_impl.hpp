#pragma once
// dem::Simulation's private half: its state and the declarations of the code that steps it
// (src/dem/simulation.cpp). Users see include/poresift/dem/simulation.hpp only; Simulation's
// public functions forward here, and everything a step does runs on these members directly.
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
// Cost model (why the loops look as they do): in a settling or percolating system most listed
// pairs and most (particle, wall) slots are not touching at any step. Those cost one distance
// test and no writes: a pair's history and outputs are cleared only on the step it separates,
// and nothing else reads an unflagged pair. The rebuild rule's displacement pass is folded into
// the drift.
//
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <utility>
#include <vector>

#include "poresift/dem/simulation.hpp"

namespace poresift::dem {

class Simulation::Impl {
 public:
  // Simulation's public functions, with the same meaning (simulation.hpp); run() also takes
  // the Simulation that observers are handed.
  Impl(Particles particles, std::vector<contact::Material> materials, std::vector<Wall> walls, bed::Box box,
       SimulationConfig config);

  void step();

  DynamicState dynamic_state() const;
  void restore(const DynamicState& state);
  void run(std::size_t n_steps, const Simulation::Observer& observer, std::size_t every, const Simulation& owner);

  const Particles& particles() const noexcept;
  std::span<Vec3> velocities_m_s() noexcept;
  std::span<Vec3> angular_velocities_rad_s() noexcept;
  Simulation::UnorderedKinematics unordered_kinematics() noexcept;
  void set_servo_target_pressure(std::size_t wall, double pressure_pa);
  const std::vector<Wall>& walls() const noexcept { return walls_; }
  const std::vector<contact::Material>& materials() const noexcept { return materials_; }
  const bed::Box& box() const noexcept { return box_; }
  const SimulationConfig& config() const noexcept { return config_; }
  const NeighborList& neighbor_list() const;
  std::span<const std::uint32_t> order() const noexcept { return order_; }
  std::size_t step_count() const noexcept { return step_; }
  std::size_t neighbor_build_count() const noexcept { return neighbors_.build_count(); }
  double time_s() const noexcept { return static_cast<double>(step_) * config_.dt_s; }
  const TimeStepReport& time_step_report() const noexcept { return time_report_; }

  KineticEnergy kinetic_energy() const noexcept;
  double elastic_energy() const noexcept;
  double elastic_normal_force_n(std::uint32_t material_a, std::uint32_t material_b, double r_star_m,
                                double overlap_m) const noexcept;
  Vec3 momentum() const noexcept;  // sum m v over moving particles
  ContactStatistics contact_statistics() const noexcept;
  Vec3 wall_force(std::size_t w) const noexcept;
  Tensor3 love_weber_stress(double volume_m3 = 0.0) const noexcept;
  double bounded_volume() const noexcept;

  // ---- the engine's own (was Simulation's private section) ----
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
  template <class Law>
  void pair_forces(const std::vector<typename Law::Pair>& table, double history_dt_s, bool kick);
  // Walls, the force and torque, the kick and the finiteness test of this thread's moving
  // particles, their pair sums complete.
  template <class Law>
  void finish_particles(const std::vector<typename Law::Pair>& table, double history_dt_s, bool kick);
  void resize_pair_arrays();
  void reset_thread_slots(int team);
  std::size_t first_non_finite() const noexcept;
  void update_servos();
  void check_energy();
  [[noreturn]] void throw_non_finite(std::size_t p) const;
  double energy_floor_j() const noexcept;
  int threads() const noexcept;

  SimulationConfig config_;
  simd::Isa isa_ = simd::Isa::baseline;  // config_.isa resolved (validate_and_prepare)
  bed::Box box_;
  Particles particles_;
  std::vector<contact::Material> materials_;
  std::vector<Wall> walls_;
  MinimumImage image_;
  NeighborList neighbors_;
  TimeStepReport time_report_;

  std::size_t material_count_ = 0;
  // The law's pairs, [material_i * M + material_j] (the law of config_.law); forces() visits it
  // once and runs the pair loops as templates on the law.
  contact::PairTables pair_table_;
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
  // wake, a system call (microseconds in a virtual machine), even when the other thread is spinning; this one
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
