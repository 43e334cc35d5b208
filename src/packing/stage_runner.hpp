#pragma once
// One stage of a bed protocol: step a dem::Simulation until its state is static, with FIRE or
// with the contact law's own damping, reporting progress and stopping when asked. Private to
// src/packing (settling.cpp, compression.cpp).
#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "poresift/packing/equilibrium.hpp"
#include "poresift/packing/fire.hpp"
#include "poresift/packing/protocol.hpp"
#include "poresift/dem/simulation.hpp"

namespace poresift::packing::detail {

enum class EnergyReference { lifting, elastic };

struct StageSpec {
  std::string name;
  std::size_t index = 0;  // of the stage in the protocol
  std::size_t count = 1;  // stages in the protocol
  // The share of the whole protocol this stage spans, for ProtocolProgress::fraction.
  double fraction_lo = 0.0;
  double fraction_hi = 1.0;
  Relaxation relaxation = Relaxation::damped;
  FireOptions fire;
  StaticCriteria criteria;
  EnergyReference energy = EnergyReference::lifting;
  double reference_diameter_m = 0.0;
  std::optional<std::size_t> servo_wall;  // its pressure is reported and tested
  std::size_t report_every_steps = 100;
  // Simulated time the stage is expected to need (progress estimate only; 0: unknown).
  double expected_time_s = 0.0;
  // Do not declare the state static before this much simulated time (a bed at the top of its
  // fall is momentarily at rest).
  double min_time_s = 0.0;
};

struct StageOutcome {
  bool stopped = false;  // by the callback
  std::size_t steps = 0; // in the stage, resumed part included
  StaticCheck last;
  double wall_time_s = 0.0;
  std::vector<Vec3> check_reference;  // positions at the last check (for a checkpoint)
};

// The compressive pressure on wall w: the force the particles push it with along -normal / A.
double wall_pressure(const dem::Simulation& sim, std::size_t w);

// Runs sim from `steps_done` steps into the stage until static, stopped by the callback, or past
// criteria.max_time_s (std::runtime_error naming the stage and the last measures). A fresh stage
// (steps_done = 0) checks the state before its first step; a resumed one continues the check
// schedule with the reference positions of its last check (check_reference, from a checkpoint).
StageOutcome run_stage(dem::Simulation& sim, const StageSpec& spec, std::size_t steps_done, FireState& fire,
                       const ProgressCallback& progress, std::vector<Vec3> check_reference = {});

// The particles with the positions and velocities of a checkpoint's bed (every other array
// taken as it is).
dem::Particles particles_with_state(const dem::Particles& particles, const bed::Bed& state);

}  // namespace poresift::packing::detail
