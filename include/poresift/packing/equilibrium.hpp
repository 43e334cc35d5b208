#pragma once
// When is a DEM packing static? Measures of a dem::Simulation's state that the bed protocols
// (settling.hpp, compression.hpp) stop on, and the criteria they compare them with.
//
// Unbalanced-force ratio (the "mean force ratio" of ITASCA PFC; Ng, Granular Matter 8 (2006) 1):
//   UFR = <|F_i|>_i / <|f_c|>_c,
// F_i the resultant force on moving particle i at the last force evaluation (contacts, walls,
// gravity), f_c the elastic normal force of contact c (particle pairs and particle-wall contacts)
// at its current overlap: k_n delta (linear) or (4/3) E* sqrt(r*) delta^(3/2) (Hertz). A packing
// in static equilibrium has UFR = 0; a dynamic one has UFR ~ 1. The dashpot and tangential
// forces are left out of f_c: they vanish at rest, and the elastic normal force is what holds the
// packing up.
//
// Kinetic-energy ratio: KE / E_ref, with E_ref chosen by the protocol:
//   settling under gravity: E_ref = sum_i m_i |g| D (lifting every sphere by one diameter), so
//     that 1e-7 is an rms speed of sqrt(2e-7 |g| D) ~ 0.1 mm/s at D = 5 mm;
//   compression without gravity: E_ref = the elastic energy stored in the contacts.
//
// Displacement: the minimum-image displacement of each moving particle since a reference
// configuration (the previous check), over D: the paper's "positions have remained unchanged".
// The test passes when at most a fraction moving_fraction (default 1e-3) of the load-bearing
// particles moved more than displacement_over_D. Not the largest displacement: in a bed of 10^4
// spheres under gravity a handful that sit on two or three contacts keep creeping into their
// pockets at ~1e-3 D per 0.01 s long after the rest is still (measured with FIRE and with damped
// dynamics), which would put off the freeze indefinitely while changing nothing else.
//
// Rattlers: particles with fewer than two contacts carry no load, and one resting on the floor
// alone (or caged and spinning) can roll or spin for ever, since the contact law has no rolling
// resistance unless asked for. They are left out of the kinetic-energy and displacement tests
// (not of the unbalanced force), so that a bed whose load-bearing skeleton is at rest is static.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "poresift/dem/simulation.hpp"
#include "poresift/geometry/vec3.hpp"

namespace poresift::packing {

struct EquilibriumMeasures {
  double kinetic_energy_j = 0.0;       // all moving particles
  double skeleton_kinetic_energy_j = 0.0;  // rattlers left out
  std::size_t rattlers = 0;            // moving particles with fewer than 2 contacts
  double elastic_energy_j = 0.0;      // dem::Simulation::elastic_energy()
  std::size_t contacts = 0;           // pairs and wall contacts with delta > 0
  double mean_contact_force_n = 0.0;  // <|f_c|>, elastic normal force
  double max_contact_force_n = 0.0;
  double mean_unbalanced_force_n = 0.0;  // <|F_i|> over moving particles
  double max_unbalanced_force_n = 0.0;
  // mean_unbalanced / mean_contact; +inf when there is no contact (a particle in free flight is
  // as unbalanced as it gets).
  double unbalanced_force_ratio = std::numeric_limits<double>::infinity();
};

// Serial, in a fixed order (independent of the thread count). O(pairs + particles x walls).
EquilibriumMeasures measure_equilibrium(const dem::Simulation& sim);

// sum_i m_i |g| D over the moving particles (the settling reference energy above).
double lifting_energy_j(const dem::Simulation& sim, double reference_diameter_m);

// |x_i - reference_i| (minimum image on periodic axes) of the moving particles that are not
// rattlers (fewer than 2 contacts now): the largest, and the fraction of them beyond limit_m.
// reference must have one entry per particle.
struct Displacements {
  double max_m = 0.0;
  double fraction_beyond = 0.0;
};
Displacements displacements(const dem::Simulation& sim, const std::vector<Vec3>& reference, double limit_m);

// Contacts (pairs and walls, delta > 0) of each particle.
std::vector<std::uint32_t> contact_counts(const dem::Simulation& sim);

// Thresholds of a static state; a state is static when every test that applies passes.
struct StaticCriteria {
  double kinetic_energy_ratio = 1e-7;    // KE (rattlers left out) / E_ref < this
  double unbalanced_force_ratio = 1e-3;  // UFR < this
  // Displacement over one check interval, over D (< 0: not tested), and the fraction of the
  // load-bearing particles that may exceed it.
  double displacement_over_D = 1e-4;
  double moving_fraction = 1e-3;
  // |wall pressure - target| / target for servo walls (< 0: not tested).
  double pressure_tolerance = 1e-3;
  // Simulated time between two checks (s); the displacement test spans this interval.
  double check_interval_s = 0.01;
  // Give up (throw std::runtime_error) after this much simulated time in one stage (s).
  double max_time_s = 10.0;
};

// What a check found, and whether it passes.
struct StaticCheck {
  EquilibriumMeasures measures;
  double kinetic_energy_ratio = 0.0;
  double max_displacement_over_D = 0.0;
  double moving_fraction = 0.0;  // of the load-bearing particles, beyond displacement_over_D
  double pressure_error = 0.0;  // relative, 0 without a servo wall
  bool passed = false;
};

// Compares the measures with the criteria. reference_energy_j is E_ref; previous the positions
// at the previous check (empty: the displacement test is not passed yet); target_pressure_pa <= 0
// skips the pressure test.
StaticCheck check_static(const dem::Simulation& sim, const StaticCriteria& criteria, double reference_energy_j,
                         double reference_diameter_m, const std::vector<Vec3>& previous, double wall_pressure_pa,
                         double target_pressure_pa);

}  // namespace poresift::packing
