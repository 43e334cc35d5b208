#pragma once
// What the bed protocols (settling.hpp, compression.hpp) share: how a stage relaxes, the
// progress they report, the checkpoint they stop with, and the summary of the bed they make.
//
// A protocol is a list of stages; each stage is one dem::Simulation run until the state is
// static (equilibrium.hpp's StaticCriteria). Between stages the contact law changes (a stiffer
// spring), so the next stage builds a new Simulation from the last one's particles and restores
// into it the last one's dynamic state (dem::Simulation::restore: forces of the last evaluation,
// tangential springs, walls): at a static state the forces balance the weight whatever the
// stiffness, and each tangential spring keeps its stretch (its force scales with k_t, Coulomb-
// limited as always).
//
// Interruption and resume: every report_every_steps steps the protocol calls the progress
// callback; when it returns false the protocol stops after that step and returns a
// ProtocolCheckpoint. Passing it back (resume) continues the stage where it stopped, with the
// same positions, velocities, dynamic state (springs, forces, walls), FIRE state and reference
// positions of the displacement test: the resumed run is bit-identical to one that never stopped
// (tests/validation/test_bed_generation.cpp checks it).
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "poresift/bed/bed.hpp"
#include "poresift/packing/equilibrium.hpp"
#include "poresift/packing/fire.hpp"
#include "poresift/packing/ls_growth.hpp"
#include "poresift/dem/simulation.hpp"
#include "poresift/dem/walls.hpp"

namespace poresift::packing {

// How a stage gets rid of its kinetic energy.
enum class Relaxation {
  damped,  // the contact law's own dashpots (restitution e) and friction: physical dynamics
  fire,    // FIRE (fire.hpp) on top of the same dynamics: a quasi-static path to a static state
};
std::string_view name(Relaxation relaxation) noexcept;
std::optional<Relaxation> parse_relaxation(std::string_view text) noexcept;

struct ProtocolProgress {
  std::string stage;             // what the stage does, e.g. "settle, k_n = 1e4 N/m"
  std::size_t stage_index = 0;   // 0-based
  std::size_t stage_count = 0;
  double fraction = 0.0;         // of the whole protocol, an estimate in [0, 1] (for an ETA)
  std::size_t steps = 0;         // in this stage
  double simulated_time_s = 0.0; // in this stage
  // From the last static check (NaN before the first).
  double kinetic_energy_ratio = 0.0;
  double unbalanced_force_ratio = 0.0;
  double mean_overlap_over_D = 0.0;  // pairs and walls, delta / (r_i + r_j)
  double wall_pressure_pa = 0.0;     // NaN without a servo wall
  // Lubachevsky-Stillinger growth only (NaN otherwise): the packing fraction and the reduced
  // pressure p = PV/(NkT) of the last window (jammed at ls_jamming_pressure).
  double packing_fraction = 0.0;
  double reduced_pressure = 0.0;
};
// Return false to stop (the protocol then returns a checkpoint).
using ProgressCallback = std::function<bool(const ProtocolProgress&)>;

// Everything a protocol needs to go on from where it stopped.
struct ProtocolCheckpoint {
  std::size_t stage = 0;        // the stage in progress
  std::size_t stage_steps = 0;  // steps done in it
  // The particles (centres, radii, velocities, angular velocities; ids are indices) and the box.
  // Empty while a packing is still being grown (compression, `packing` below).
  bed::Bed state;
  std::vector<dem::Wall> walls;  // positions, velocities, servo targets
  std::optional<dem::DynamicState> dynamics;  // forces, tangential springs, walls, step count
  std::vector<Vec3> check_reference;  // positions at the stage's last static check (may be empty)
  FireState fire;
  double pressure_pa = 0.0;        // the servo target (compression), possibly adjusted
  std::size_t overlap_search_step = 0;  // target-overlap search: pressures tried so far
  double previous_pressure_pa = 0.0;    // and the last one's result, for the secant step
  double previous_mean_overlap = 0.0;
  std::optional<LsState> packing;  // a Lubachevsky-Stillinger run in progress (compression)
  std::uint64_t seed = 0;          // of the run, checked on resume
  std::size_t n_particles = 0;     // likewise
};

// The summary of a bed in a dem::Simulation, as `poresift bed` reports it.
struct BedSummary {
  std::size_t n_particles = 0;
  double reference_diameter_m = 0.0;  // D
  // Bulk packing fraction: bed::packing_fraction over the slab [bottom + 2 D, top - 2 D], the
  // slab the throat study analyses (throats::AnalysisOptions' default bands).
  double packing_fraction = 0.0;
  double bulk_z_lo_m = 0.0;
  double bulk_z_hi_m = 0.0;
  // (top - floor) / D: top the highest sphere's top (free surface) or the top wall.
  double height_over_D = 0.0;
  // Particle pairs with delta > 0: delta / D (D the reference diameter, docs/conventions.md).
  std::size_t contacts = 0;
  double mean_overlap_over_D = 0.0;
  double max_overlap_over_D = 0.0;
  std::size_t wall_contacts = 0;
  // Mean number of pair contacts (delta > 0) per sphere centred in the bulk slab.
  double coordination = 0.0;
  // Love-Weber stress of the contacts (compression positive), over the volume between the floor
  // and the top wall or the free surface.
  dem::Tensor3 stress_pa{};
  double wall_pressure_pa = 0.0;  // compressive force on the servo wall / its area; NaN if none
  double kinetic_energy_j = 0.0;
  double unbalanced_force_ratio = 0.0;
};

// The summary of sim's state. floor_z_m: the floor's plane; top_wall: index of the top wall in
// sim.walls(), or none for a free surface.
BedSummary summarize_bed(const dem::Simulation& sim, double reference_diameter_m, double floor_z_m,
                         std::optional<std::size_t> top_wall);

// What one stage did.
struct StageReport {
  std::string name;
  std::size_t steps = 0;
  double time_step_s = 0.0;
  double simulated_time_s = 0.0;
  double wall_time_s = 0.0;
  StaticCheck final_check;
  // Neighbour-list builds of the stage's simulation (dem::NeighborList's rebuild rule; a resumed
  // stage counts from the resume). What a stage's wall time depends on besides its steps.
  std::size_t neighbor_builds = 0;
};

struct ProtocolResult {
  bool completed = false;         // false: stopped by the callback; see checkpoint
  ProtocolCheckpoint checkpoint;  // when stopped
  bed::Bed bed;                        // the frozen bed (completed): centres, radii, no velocities
  BedSummary summary;
  std::vector<StageReport> stages;  // of this call (a resumed run reports the stages it ran)
  std::string protocol;             // the stages in words
  double wall_time_s = 0.0;         // of this call
};

// The particles of a simulation as a bed (id = index, type as given per particle), velocities
// included when with_velocities.
bed::Bed simulation_bed(const dem::Simulation& sim, const std::vector<std::int32_t>& type, double reference_diameter_m,
                   bool with_velocities);

}  // namespace poresift::packing
