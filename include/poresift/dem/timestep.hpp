#pragma once
// Time-step estimates for the DEM engine and the guard that refuses an unsafe step.
//
// Rayleigh time (Li, Xu & Thornton, Powder Technol. 160 (2005) 219; LIGGGHTS
// fix check/timestep/gran): the time a Rayleigh surface wave takes to cross a sphere,
//   T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766),  G = E / (2 (1 + nu)).
// In a dense packing energy travels by these waves, so dt is taken as a fraction of the
// smallest T_R of the particles that move (a frozen particle is never integrated).
// Customary fractions: 0.2-0.3 (LIGGGHTS warns above 0.2); poresift refuses above
// max_fraction (default 0.2) unless told otherwise.
//
// Hertz contact time (Johnson, Contact Mechanics, 1985, Sec. 11.4; docs/contact_laws.md) of an
// elastic impact at speed v:
//   t_c = 2.8683 (m*^2 / (r* E*^2 v))^(1/5).
// Linear spring (no damping): t_c = pi sqrt(m* / k_n).
//
// Which of these the guard takes its fraction of is the contact law's choice
// (contact::ContactLaw::time_step_basis): the Rayleigh time for a law whose stiffness comes from
// E (Hertz-Mindlin), or the law's own contact time (contact_time_s) for a spring law whose
// stiffness is given (linear: dt <= max_fraction * pi sqrt(m*_min / k_n), a stability margin of
// about 3 to the velocity-Verlet limit dt < 2 sqrt(m*/k_n) with the default fraction).
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "poresift/contact/laws.hpp"
#include "poresift/contact/material.hpp"
#include "poresift/dem/particles.hpp"
#include "poresift/dem/walls.hpp"

namespace poresift::dem {

// The constant of the Hertz contact time, 2 (15/16)^(2/5) (2/5) B(2/5, 1/2).
inline constexpr double hertz_contact_time_constant = 2.8683;

double rayleigh_time(double radius_m, const contact::Material& m) noexcept;
double hertz_contact_time(double effective_mass_kg, double effective_radius_m, double effective_modulus_pa,
                          double impact_speed_m_s) noexcept;
double linear_contact_time(double effective_mass_kg, double normal_stiffness_n_m) noexcept;

struct TimeStepReport {
  double rayleigh_time_s = 0.0;        // smallest T_R of the moving particles
  std::size_t rayleigh_particle = 0;   // which particle
  double hertz_time_s = 0.0;           // smallest Hertz t_c at the given impact speed (pairs and walls)
  double impact_speed_m_s = 0.0;
  // What the guard uses, as the law says: the Rayleigh time above, or the smallest of the law's
  // contact times (contact_time_s, named contact_time_name) over the contacts considered.
  contact::TimeStepBasis basis = contact::TimeStepBasis::rayleigh;
  double contact_time_s = 0.0;
  std::string_view contact_time_name;
};

// The estimates for the particles present. Hertz times: for each pair of materials of moving
// particles (and each material with each wall's material, and a moving material with a frozen
// one), the contact of the smallest spheres of each: t_c grows with r (t_c ~ r at a given v),
// so these are the smallest. The law's contact times are taken over the same contacts, from the
// pairs of `laws` ([material_i * M + material_j], the engine's table); without it, the guard's
// basis is the Rayleigh time (Hertz-Mindlin).
TimeStepReport estimate_time_step(const Particles& particles, std::span<const contact::Material> materials,
                                  std::span<const Wall> walls, double impact_speed_m_s);
TimeStepReport estimate_time_step(const Particles& particles, std::span<const contact::Material> materials,
                                  std::span<const Wall> walls, double impact_speed_m_s,
                                  const contact::PairTables& laws);

// The law's part of a report, for contacts that are not those of a dem::Particles system (the fines
// engine's: a fine on a bed sphere, a fine on the floor): sets report.basis and
// report.contact_time_name from the law of `laws`, and report.contact_time_s to the smallest
// Law::contact_time_s(laws' pairs[c.pair], c.effective_mass_kg, c.effective_radius_m) over the
// contacts (0 on the Rayleigh basis, as estimate_time_step). report.rayleigh_time_s is the
// caller's.
struct LawContact {
  std::size_t pair = 0;  // index into the table's pairs
  double effective_mass_kg = 0.0;
  double effective_radius_m = 0.0;
};
void apply_law_basis(TimeStepReport& report, const contact::PairTables& laws, std::span<const LawContact> contacts);

// The largest dt the guard accepts: max_fraction * (the report's basis: T_R or the law's t_c).
double largest_safe_time_step(const TimeStepReport& report, double max_fraction) noexcept;

// Throws std::invalid_argument if dt > largest_safe_time_step, with a message giving dt, the
// limit, and what it comes from.
void check_time_step(double dt_s, const TimeStepReport& report, double max_fraction);

}  // namespace poresift::dem
