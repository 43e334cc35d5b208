#pragma once
// Gravity settling of a packed bed (Vyas et al., Sec. 2.1): spheres released from a cubic lattice
// (lattice_release.hpp) fall under gravity in a box periodic in x and y onto a floor, and the bed
// is frozen once it is static.
//
// The paper's contact is a linear spring of k_n = 1e12 N/m, "to ensure that bed particles overlap
// by less than 0.1 %". Its contact time pi sqrt(m*/k_n) is 28 ns for D = 5 mm, rho = 2500: about
// 2e8 steps per simulated second, out of reach. The overlap of a static bed is set by its weight
// alone: the mean contact force is about pi D^2 p / (z phi) (p the local pressure, z ~ 6 contacts,
// Love-Weber), p <= rho phi g H at the floor (~2 kPa for the paper's 28 D bed), so that
// delta / D = f / (k_n D) < 1e-3 needs only k_n > ~1e4 N/m on average and ~1e5 N/m at the floor.
//
// The protocol here is therefore a list of stages (SettlingStage), each run until static:
//   1. settle with a soft spring (default k_n = 1e4 N/m, damped dynamics): the whole fall and the
//      collisions at a time step of 2.8e-5 s (1000 times the paper's spring's), until the bed is
//      at rest in its final structure (loose criteria: the next stage finishes the job);
//   2. stiffen (default k_n = 2e5 N/m, FIRE): the soft overlaps (~5e-4 D mean) relax to stiff
//      ones (~2e-5 D mean, ~3e-4 D max for 15,000 spheres) while the structure stays as it was
//      (the bulk phi changes by < 1e-4); FIRE makes the bed static in ~7000 steps.
// Measured (5000 spheres, w = 0): the FIRE stage's steps grow as sqrt(k_n) (5400 at 1e5, 7600 at
// 2e5, 10800 at 3e5, 24000 at 1e6): the last spheres to settle creep into their pockets on a
// physical time scale, which a stiffer spring resolves with more steps.
// A single stage at the paper's k_n is the same list with one entry (and ~1e9 steps). The
// validation test and the report compare the throat statistics of the two-stage protocol with a
// one-stage settle at the final stiffness.
//
// Time step: a stage's time_step_fraction x pi sqrt(m*_min / k_n) (the linear contact time of
// the two smallest spheres, dem/timestep.hpp); 0.1 by default. Near 0.2 (the engine's guard) a
// dense bed never comes to rest: with every sphere in several contacts the dashpot-damped
// network is at the edge of velocity Verlet's stability and keeps ~1e-4 of its potential energy
// as jitter (unbalanced-force ratio stuck at 0.4-0.5 for 10 s at 0.2; a w = 0 bed at 0.14 stuck
// at 0.08, 15,000 spheres, and 0.17 stalls a w = 0.5 bed's FIRE stage at 2.3e-3). The fraction
// is of the smallest pair's contact time, so a wide distribution, where few contacts are
// between two of its smallest spheres, can settle with a larger one: studies/beds/settled-w0.5.toml
// sets 0.14 for its settle (29 % fewer steps, the same beds within their seed-to-seed scatter)
// and 0.12 for its FIRE stage (21 % fewer steps from the same settled bed, the same bed to 2e-7
// in phi; docs/beds.md).
// Skin: skin_over_D x D.
//
// Static (equilibrium.hpp), the stages' defaults:
//   settle:  KE / (sum m g D) < 1e-4, unbalanced-force ratio < 1e-2, at most 0.1 % of the
//            load-bearing spheres moving more than 1e-3 D in 0.01 s;
//   stiffen: KE / (sum m g D) < 1e-6 (rms speed ~0.3 mm/s), unbalanced-force ratio < 1e-4, at
//            most 0.1 % moving more than 1e-4 D in 0.002 s.
// The frozen bed is the last stage's positions with the velocities dropped.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "poresift/packing/equilibrium.hpp"
#include "poresift/packing/fire.hpp"
#include "poresift/packing/lattice_release.hpp"
#include "poresift/packing/protocol.hpp"
#include "poresift/bed/size_distribution.hpp"
#include "poresift/contact/material.hpp"

namespace poresift::packing {

struct SettlingStage {
  double normal_stiffness_n_m = 1e4;  // linear k_n (k_t = 2/7 k_n)
  Relaxation relaxation = Relaxation::damped;
  StaticCriteria criteria;
  double time_step_fraction = 0.1;  // of pi sqrt(m*_min / k_n), in (0, 0.3]
};

struct SettlingOptions {
  bed::SizeDistribution distribution;  // D and the sizes (the paper's uniform-by-volume, bidisperse, ...)
  std::size_t particles = 15000;
  double side_x_over_D = 20.0;  // the periodic box, in units of D
  double side_y_over_D = 20.0;
  // The spheres' and the floor's material: density, restitution and friction are used; the
  // linear law ignores E and nu. The paper states neither e nor mu for its settling; mu = 0.04
  // gives its phi = 0.624 for w = 0 (measured with 5000 spheres: 0.620 at mu = 0.05, 0.629 at
  // 0.02, 0.641 frictionless, 0.609 at 0.1), e = 0.5 damps the fall.
  contact::Material material{5e7, 0.4, 0.5, 0.04, 2500.0, 0.0};
  double gravity_m_s2 = 9.81;
  double lattice_gap = 0.05;    // lattice_release.hpp
  double lattice_jitter = 0.5;
  double skin_over_D = 0.2;
  std::vector<SettlingStage> stages = default_settling_stages();
  FireOptions fire;
  std::uint64_t seed = 1;  // diameters (draw_diameters) and lattice jitter, one stream
  int threads = 0;         // dem::SimulationConfig::threads
  std::size_t report_every_steps = 100;

  static std::vector<SettlingStage> default_settling_stages();
};

// The state the stages start from: the recipe's diameters (drawn from its seed) on the release
// lattice, at rest, floor at z = 0 (what settle_bed releases; io/lammps_deck.hpp writes it for
// LAMMPS). bed.reference_diameter_m is D. Validates first.
LatticeBed settling_release(const SettlingOptions& options);
// Validates (std::invalid_argument naming the field), then runs the stages. A checkpoint from an
// earlier call with the same options continues it.
ProtocolResult settle_bed(const SettlingOptions& options, const ProgressCallback& progress = {},
                          const ProtocolCheckpoint* resume = nullptr);

// Throws std::invalid_argument naming the first field out of range (settle_bed calls it first).
void validate(const SettlingOptions& options);

// The same bed with n particles: the box's sides scale by (n / particles)^(1/3), so that the
// bed keeps its aspect ratio (side / height) and size distribution (--particles).
SettlingOptions with_particles(const SettlingOptions& options, std::size_t n);

// The stages in words, e.g. "settle k_n = 1e+04 N/m (damped) -> k_n = 1e+06 N/m (fire)".
std::string describe(const SettlingOptions& options);

// The linear contact time step of a stage: its fraction x pi sqrt(m*_min / k_n), m*_min of the
// two smallest spheres of the distribution at the material's density.
double settling_time_step(const SettlingOptions& options, const SettlingStage& stage);

}  // namespace poresift::packing
