#pragma once
// A dedicated engine for fines percolating through a frozen bed (Vyas et al., Secs. 2.2 and 3.x:
// single fine particles that touch the bed but not each other, Hertz-Mindlin or any other
// registered contact law (EngineConfig::law), gravity, a floor).
//
// It integrates each fine by exactly the fixed-step scheme of dem::Simulation, bit for bit: the
// same velocity-Verlet arithmetic (half kick, drift with the periodic wrap, forces at x(t+dt)
// with v(t+dt/2), half kick), the same contact geometry and law (contact::sphere_sphere_geometry,
// update_tangential_history, spring_dashpot_force through the law's coefficients; the floor
// through sphere_wall_geometry and contact::force_in_contact), with the bed sphere as i and
// the fine as j, and the pair forces summed in increasing bed-sphere index and then the floor,
// as the DEM's per-particle reduction does. tests/validation/test_percolation_vs_dem.cpp holds
// the two engines to identical trajectories, with limit_force on or off: both engines' vectorised
// kernels are compiled with -ffp-contract=off (no FMA contraction in any instruction-set variant),
// so every variant does the same IEEE operations in the same order.
//
// What it does not do that a general DEM must (and why the trajectory is unchanged):
//  * No neighbour search per step. The bed is static, so a BedIndex (bed_index.hpp) is built once;
//    a fine looks its cell up only when no sphere it is not already testing could have come into
//    contact otherwise. The DEM's touching test is |x_f - x_b|^2 < (r_b + r_f)^2; every bound below
//    keeps that test false for every untested sphere, so testing none of them changes nothing.
//  * In free flight (no contact), no test at all: the step is the DEM's arithmetic with the force
//    fixed at m g, vectorised across the free fines of a block (a few flops). The exact path of the
//    fixed-step scheme is then the parabola x_j = x + j dt v + j^2 dt a, so the number of steps
//    before anything could touch it is bounded in closed form (free_steps in fines_engine.cpp:
//    the index's clearance, each candidate sphere, the floor, the free surface, the periodic
//    faces); the fine is tested (looked up) only on that step. Stepping is not skipped, testing is:
//    the state is bit for bit the DEM's.
//  * In contact, the spheres it touches are tested every step and the contact law runs for them,
//    vectorised across the fines in contact of a block (the same inline law functions as
//    dem::Simulation's contact_batch): those touching bed spheres only are kept as a structure of
//    arrays ordered by their number of contacts, stepped slot by slot in dense passes; the rare
//    cases (the floor, a fine slowing to rest) one by one. Untouched candidates are covered by a
//    clearance (the smallest gap at the last lookup, shrunk by the distance moved since).
//  * Fixed points and cycles: a fine whose whole state (position, velocities, forces, torques,
//    contact set and tangential histories, bit for bit) returns to an earlier value repeats it for
//    ever (the step map is deterministic): Brent's cycle search finds these once a trapped fine's
//    damped motion has decayed into round-off, and the fine is frozen (exact: its state at any later
//    step is known; freeze_fixed_points).
//  * At rest for good (rest_window_steps): trapped fines whose last bits keep wandering without
//    repeating, with the position itself no longer changing; see EngineConfig.
//
// Each fine is independent, so fines are processed in blocks (block_size), blocks in parallel
// (OpenMP, dynamic schedule); no result depends on the number of threads or the blocking.
//
// Time step: dem::check_time_step's customary guard is 0.2 of the Rayleigh time, which refuses
// the paper's dt = 5e-6 s for R >= 6 (0.30 of the fines' Rayleigh time at R = 6, 0.355 at R = 7,
// 0.46 at R = 9). The Rayleigh criterion is about waves crossing a dense packing of moving
// spheres; a single fine against a frozen bed is a one-body contact, resolved here with about 8
// steps per Hertz contact at the largest impact speeds of the paper's runs (1 m/s) and 14 at
// 0.1 m/s (time_step_report). So the engine's guard is max_rayleigh_fraction = 0.5 by default:
// it admits the paper's and LIGGGHTS's dt up to R ~ 9.8.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/contact/hertz_mindlin.hpp"
#include "poresift/contact/laws.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/contact/tangential_history.hpp"
#include "poresift/geometry/vec3.hpp"
#include "poresift/percolation/bed_index.hpp"
#include "poresift/simd/isa.hpp"

namespace poresift::percolation {

// What happens when a fine reaches the floor (touches the plane z = floor_z_m):
//   remove:  counted as passed and taken out (the paper's statistics: passed fraction, exit times);
//   reenter: counted as passed and released again at a random point of the release layer, at rest;
//   wall:    the floor is a Hertz-Mindlin wall, as in the LIGGGHTS deck; the first touch is the
//            fine's exit time, and it stays.
enum class FloorMode { remove, reenter, wall };

// moving: integrated step by step. frozen: its whole state repeats exactly with some period (a
// fixed point, or a cycle in the last bits), so it is known for every later step without work.
// resting: at rest for good (see EngineConfig::rest_window_steps): its position no longer
// changes; not integrated any more. passed: reached the floor and taken out.
enum class FineStatus : std::uint8_t { moving = 0, frozen = 1, passed = 2, resting = 3 };

// The paper's material (Sec. 2.2): E = 5e7 Pa, nu = 0.4, e = 0.8, mu = 0.5, rho = 2500 kg/m^3.
inline constexpr contact::Material paper_material{5e7, 0.4, 0.8, 0.5, 2500.0};

// One fine at the start: centre, radius, and (usually zero) velocities.
struct Fine {
  Vec3 position_m;
  double radius_m = 0.0;
  Vec3 velocity_m_s{};
  Vec3 angular_velocity_rad_s{};
};

// Where fines are released (and re-released in FloorMode::reenter): centres uniformly random in
// [box.lo.x, box.hi.x) x [box.lo.y, box.hi.y) x [z_lo_m + r, z_hi_m - r], zero velocity.
struct ReleaseLayer {
  double z_lo_m = 0.0;
  double z_hi_m = 0.0;
  std::uint64_t seed = 1;
};

// Which vector instructions the engine's kernels use (simd/isa.hpp: x86-64 with GCC; elsewhere
// the baseline). Every choice gives the same bits; automatic takes the widest the processor has,
// and one it lacks is refused. The same choice as dem::SimulationConfig::isa.
using Vectorization = simd::Isa;

struct EngineConfig {
  double dt_s = 5e-6;
  Vec3 gravity_m_s2{0.0, 0.0, -9.81};
  contact::Material fine_material = paper_material;
  contact::Material bed_material = paper_material;
  contact::Material floor_material = paper_material;
  contact::TangentialScheme scheme = contact::TangentialScheme::synchronized;
  // The contact law (any registered in contact/laws.hpp), Hertz-Mindlin by default, as
  // dem::SimulationConfig::law; the Coulomb limit and the switches below apply to every law.
  contact::LawParameters law = contact::HertzMindlinLaw::Parameters{};
  contact::CoulombLimit coulomb_limit = contact::CoulombLimit::spring_only;  // LIGGGHTS 3.8
  bool limit_force = true;          // as dem::SimulationConfig
  bool tangential_damping = true;   // as dem::SimulationConfig
  FloorMode floor_mode = FloorMode::remove;
  double floor_z_m = std::numeric_limits<double>::quiet_NaN();  // NaN: the bed box's lo.z
  ReleaseLayer release;             // used by FloorMode::reenter
  // The time-step guard: dt <= this x the smallest fine's Rayleigh time, or x the law's contact
  // time for a law whose basis is its contact time (TimeStepReport::basis); +inf: off.
  double max_rayleigh_fraction = 0.5;
  // Engine (none of these changes a trajectory; they only move cost around). 0: the default.
  double skin_m = 0.0;       // BedIndex skin; default 0.2 D
  double cell_m = 0.0;       // BedIndex cell edge; default 0.3 D
  bool freeze_fixed_points = true;  // exact: fixed points and cycles of the whole state
  // At rest for good: a fine with at least rest_min_contacts contacts (bed spheres and floor),
  // slower than rest_speed_m_s, whose position has not changed by a single bit for
  // rest_window_steps consecutive steps. Its position is then that of the fixed-step trajectory
  // for good: the drift dt v is below half an ulp of the position, and the damped contacts of a
  // pocket keep v at round-off (~1e-19 m/s), a million times below what would move it. Its
  // velocities, forces and spring histories keep wandering in their last bits (round-off that
  // never repeats, so it is not a cycle), and are reported as they were when it came to rest.
  // 0 turns this off (every state is then exact).
  std::size_t rest_window_steps = 4000;
  std::uint32_t rest_min_contacts = 3;
  double rest_speed_m_s = 1e-12;
  std::size_t block_size = 256;
  int threads = 0;  // OpenMP threads; 0: omp_get_max_threads()
  // An engine that holds one share of a larger population (a rank's fines under MPI,
  // percolation/run.hpp): its fines are the population's numbers first_fine, first_fine + 1, ...
  // (the streams of their re-releases, release_point), and the time-step guard, its report and
  // the bed index's reach are those of the whole population's fine radii (0: this engine's own),
  // so that every share is stepped as the whole would be, and all shares refuse alike.
  std::size_t first_fine = 0;
  double population_min_radius_m = 0.0;
  double population_max_radius_m = 0.0;
  Vectorization vectorization = Vectorization::automatic;
};

// One fine as seen from outside.
struct FineState {
  Vec3 position_m;
  Vec3 velocity_m_s;
  Vec3 angular_velocity_rad_s;
  double radius_m = 0.0;
  FineStatus status = FineStatus::moving;
  std::uint32_t contacts = 0;      // bed spheres touching it (and the floor, in wall mode) now
  std::uint32_t passes = 0;        // times it reached the floor
  std::int64_t entry_step = -1;    // first step with its centre below the free surface
  std::int64_t first_exit_step = -1;
  std::int64_t frozen_step = -1;   // frozen: from this step on its state repeats
  std::uint32_t cycle = 0;         // frozen: the period of the repetition (1: a fixed point)
};

// Work done, summed over fines (integers, so the sums do not depend on the thread count).
struct EngineCounters {
  std::uint64_t fine_steps = 0;           // steps of fines present (moving or frozen)
  std::uint64_t integrated_steps = 0;     // fine-steps integrated (moving fines)
  std::uint64_t frozen_steps = 0;         // fine-steps of frozen fines (no work)
  std::uint64_t contact_steps = 0;        // integrated fine-steps in contact (contact law evaluated)
  std::uint64_t pair_evaluations = 0;     // fine-sphere contact laws evaluated
  std::uint64_t floor_evaluations = 0;
  std::uint64_t rescans = 0;              // cell lookups
  std::uint64_t rescan_candidates = 0;    // spheres tested in them
  std::uint64_t fixed_points = 0;         // fines frozen (fixed points and cycles)
  std::uint64_t rested = 0;               // fines found at rest for good
};

// Counters of two shares of the fines as one.
inline EngineCounters& operator+=(EngineCounters& to, const EngineCounters& c) noexcept {
  to.fine_steps += c.fine_steps;
  to.integrated_steps += c.integrated_steps;
  to.frozen_steps += c.frozen_steps;
  to.contact_steps += c.contact_steps;
  to.pair_evaluations += c.pair_evaluations;
  to.floor_evaluations += c.floor_evaluations;
  to.rescans += c.rescans;
  to.rescan_candidates += c.rescan_candidates;
  to.fixed_points += c.fixed_points;
  to.rested += c.rested;
  return to;
}

struct TimeStepReport {
  double rayleigh_time_s = 0.0;           // of the smallest fine
  double rayleigh_fraction = 0.0;         // dt / that
  double hertz_time_1m_s_s = 0.0;         // Hertz contact time of the smallest fine on a bed sphere at 1 m/s
  double steps_per_contact_1m_s = 0.0;
  double hertz_time_01m_s_s = 0.0;        // at 0.1 m/s
  double steps_per_contact_01m_s = 0.0;
  // What the guard takes EngineConfig::max_rayleigh_fraction of, as the law says
  // (contact::ContactLaw::time_step_basis, as dem::Simulation's guard): the smallest fine's
  // Rayleigh time (Hertz-Mindlin), or the smallest of the law's contact times (contact_time_s,
  // named contact_time_name) of the smallest fine on the smallest bed sphere and on the floor.
  contact::TimeStepBasis basis = contact::TimeStepBasis::rayleigh;
  double contact_time_s = 0.0;            // 0 on the Rayleigh basis
  std::string_view contact_time_name;
  double basis_fraction = 0.0;            // dt / the basis's time (= rayleigh_fraction on the Rayleigh basis)
  double largest_safe_dt_s = 0.0;         // max_rayleigh_fraction x the basis's time
};

class FinesEngine {
 public:
  // Validates (materials, fines: finite, radius > 0, above the floor; dt and the guard; the box:
  // periodic in x and y) and throws std::invalid_argument with the first problem. Fines are
  // wrapped into the box on x and y; the forces at t = 0 are computed (no kick), as
  // dem::Simulation's constructor does.
  FinesEngine(const bed::Bed& bed, std::vector<Fine> fines, const EngineConfig& config);
  ~FinesEngine();
  FinesEngine(FinesEngine&&) noexcept;
  FinesEngine& operator=(FinesEngine&&) noexcept;

  // Advances every fine by n_steps steps.
  void run(std::size_t n_steps);

  std::size_t step_count() const noexcept;
  double time_s() const noexcept;
  std::size_t size() const noexcept;
  FineState fine(std::size_t i) const;
  std::vector<FineState> fines() const;
  const EngineCounters& counters() const noexcept;
  const EngineConfig& config() const noexcept;  // with the defaults filled in
  const BedIndex& index() const noexcept;
  double reference_diameter_m() const noexcept;  // the bed's D
  double free_surface_z_m() const noexcept;      // max(z + r) of the bed
  double floor_z_m() const noexcept;
  const TimeStepReport& time_step_report() const noexcept;

  // The whole state (every fine, the step, the counters) as bytes, and back: a restored engine
  // continues bit for bit as the one saved. load_state throws std::invalid_argument for bytes
  // that were not saved by an engine of this build with the same fines and configuration.
  std::vector<std::uint8_t> save_state() const;
  void load_state(std::span<const std::uint8_t> bytes);

  // The states of consecutive shares of one population (their save_state, in order) as the
  // state of one engine holding them all (the counters summed), and a share of such a state back
  // (fines [first, first + count); the counters go with the share that starts at 0, so that the
  // shares' sums stay the whole's). A state saved by N shares is thus the state one engine saves,
  // byte for byte, and any split restores it. Both throw std::invalid_argument for bytes that are
  // not saved states, or shares of another step or time step.
  static std::vector<std::uint8_t> join_states(std::span<const std::vector<std::uint8_t>> shares);
  static std::vector<std::uint8_t> share_of_state(std::span<const std::uint8_t> whole, std::size_t first,
                                                  std::size_t count);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The cost of the contact law alone: the yardstick of a run's arithmetic limit (bench_percolate
// --law; docs/percolation.md). The engine's own batched kernel (the instruction set
// config.vectorization picks, the scheme, Coulomb limit and limit_force of config; the law of
// config's bed and fine materials) runs `repetitions` times over one batch of `batch` fine-sphere
// contacts (fine radius fine_radius_m on bed spheres of bed_radius_m, overlaps of 1e-4 to 1e-3 of
// the fine's radius, speeds up to 0.1 m/s: a fine in a pocket), on the calling thread, data in
// L1/L2. Returns wall seconds per evaluation (geometry, history update, force and torque of one
// contact), without the gathering and scattering around it that the engine also pays.
// Throws std::invalid_argument for batch == 0 or repetitions == 0.
double contact_law_seconds_per_evaluation(const EngineConfig& config, double bed_radius_m, double fine_radius_m,
                                          std::size_t batch, std::size_t repetitions);

// N fines of the given radii (one per fine) released at rest at uniformly random points of the
// layer: x, y over the box, centres in [z_lo + r, z_hi - r] (LIGGGHTS insert/pack all_in). Fine i
// draws from its own stream (seed, i), so the layout does not depend on anything but these.
std::vector<Fine> release_fines(const bed::Box& box, const ReleaseLayer& layer, std::span<const double> radii_m);

// The stream of fine i for draw k (k = 0: the release; k = p: its p-th re-release), shared by
// release_fines and FloorMode::reenter. Returns a point of the layer for a fine of radius r.
Vec3 release_point(const bed::Box& box, const ReleaseLayer& layer, std::size_t fine, std::uint64_t draw,
                   double radius_m) noexcept;

}  // namespace poresift::percolation
