#include "poresift/dem/timestep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <variant>

#include "poresift/contact/contact_geometry.hpp"
#include "poresift/contact/hertz.hpp"

namespace poresift::dem {

double rayleigh_time(double radius_m, const contact::Material& m) noexcept {
  const double shear_modulus_pa = m.youngs_modulus_pa / (2.0 * (1.0 + m.poisson_ratio));
  return std::numbers::pi * radius_m * std::sqrt(m.density_kg_m3 / shear_modulus_pa) /
         (0.1631 * m.poisson_ratio + 0.8766);
}

double hertz_contact_time(double effective_mass_kg, double effective_radius_m, double effective_modulus_pa,
                          double impact_speed_m_s) noexcept {
  return hertz_contact_time_constant *
         std::pow(effective_mass_kg * effective_mass_kg /
                      (effective_radius_m * effective_modulus_pa * effective_modulus_pa * impact_speed_m_s),
                  0.2);
}

double linear_contact_time(double effective_mass_kg, double normal_stiffness_n_m) noexcept {
  return std::numbers::pi * std::sqrt(effective_mass_kg / normal_stiffness_n_m);
}

namespace {

// contact_time(a, b, m*, r*): the law's contact time of a contact between materials a and b, or
// nothing (the Rayleigh basis).
template <class ContactTime>
TimeStepReport estimate(const Particles& particles, std::span<const contact::Material> materials,
                        std::span<const Wall> walls, double impact_speed_m_s, const ContactTime& contact_time) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  TimeStepReport r;
  r.impact_speed_m_s = impact_speed_m_s;
  r.rayleigh_time_s = inf;
  r.hertz_time_s = inf;
  r.contact_time_s = inf;
  const std::size_t m = materials.size();
  // The smallest sphere (radius, and its mass) of each material, moving and frozen apart.
  std::vector<double> min_r_moving(m, inf), mass_moving(m, 0.0), min_r_frozen(m, inf);
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const std::uint32_t k = particles.material[i];
    const double radius = particles.radius_m[i];
    if (particles.frozen(i)) {
      min_r_frozen[k] = std::min(min_r_frozen[k], radius);
      continue;
    }
    const double t = rayleigh_time(radius, materials[k]);
    if (t < r.rayleigh_time_s) {
      r.rayleigh_time_s = t;
      r.rayleigh_particle = i;
    }
    if (radius < min_r_moving[k]) {
      min_r_moving[k] = radius;
      mass_moving[k] = particles.mass_kg[i];
    }
  }
  auto consider = [&](std::size_t a, std::size_t b, double m_eff, double r_eff, double e_eff) {
    if (impact_speed_m_s > 0.0) r.hertz_time_s = std::min(r.hertz_time_s, hertz_contact_time(m_eff, r_eff, e_eff, impact_speed_m_s));
    r.contact_time_s = std::min(r.contact_time_s, contact_time(a, b, m_eff, r_eff));
  };
  for (std::size_t a = 0; a < m; ++a) {
    if (!std::isfinite(min_r_moving[a])) continue;
    const double ra = min_r_moving[a];
    const double ma = mass_moving[a];
    for (std::size_t b = 0; b < m; ++b) {
      const double e_eff = contact::effective_modulus(contact::elastic(materials[a]), contact::elastic(materials[b]));
      if (std::isfinite(min_r_moving[b])) {
        consider(a, b, contact::effective_mass(ma, mass_moving[b]), contact::effective_radius(ra, min_r_moving[b]), e_eff);
      }
      if (std::isfinite(min_r_frozen[b])) consider(a, b, ma, contact::effective_radius(ra, min_r_frozen[b]), e_eff);
    }
    for (const Wall& w : walls) {
      consider(a, w.material, ma, ra,
               contact::effective_modulus(contact::elastic(materials[a]), contact::elastic(materials[w.material])));
    }
  }
  return r;
}

// The law's basis and the name of its contact time (none on the Rayleigh basis).
template <class Law>
void set_basis(TimeStepReport& r) noexcept {
  r.basis = Law::time_step_basis;
  r.contact_time_name = Law::contact_time_name;
  if (r.basis == contact::TimeStepBasis::rayleigh) r.contact_time_s = 0.0;
}

}  // namespace

TimeStepReport estimate_time_step(const Particles& particles, std::span<const contact::Material> materials,
                                  std::span<const Wall> walls, double impact_speed_m_s) {
  TimeStepReport r = estimate(particles, materials, walls, impact_speed_m_s,
                              [](std::size_t, std::size_t, double, double) { return 0.0; });
  r.contact_time_s = 0.0;
  return r;
}

TimeStepReport estimate_time_step(const Particles& particles, std::span<const contact::Material> materials,
                                  std::span<const Wall> walls, double impact_speed_m_s,
                                  const contact::PairTables& laws) {
  return std::visit(
      [&](const auto& table) {
        using Law = typename std::decay_t<decltype(table)>::law;
        const std::size_t m = materials.size();
        TimeStepReport r = estimate(particles, materials, walls, impact_speed_m_s,
                                    [&](std::size_t a, std::size_t b, double m_eff, double r_eff) {
                                      return Law::contact_time_s(table.pairs[a * m + b], m_eff, r_eff);
                                    });
        set_basis<Law>(r);
        return r;
      },
      laws);
}

void apply_law_basis(TimeStepReport& report, const contact::PairTables& laws, std::span<const LawContact> contacts) {
  std::visit(
      [&](const auto& table) {
        using Law = typename std::decay_t<decltype(table)>::law;
        report.contact_time_s = std::numeric_limits<double>::infinity();
        for (const LawContact& c : contacts) {
          const double t = Law::contact_time_s(table.pairs[c.pair], c.effective_mass_kg, c.effective_radius_m);
          report.contact_time_s = std::min(report.contact_time_s, t);
        }
        set_basis<Law>(report);
      },
      laws);
}

double largest_safe_time_step(const TimeStepReport& report, double max_fraction) noexcept {
  return max_fraction *
         (report.basis == contact::TimeStepBasis::contact_time ? report.contact_time_s : report.rayleigh_time_s);
}

void check_time_step(double dt_s, const TimeStepReport& report, double max_fraction) {
  const double limit = largest_safe_time_step(report, max_fraction);
  if (dt_s > 0.0 && std::isfinite(dt_s) && !(dt_s > limit)) return;
  std::ostringstream s;
  s.precision(4);
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    s << "time step must be finite and > 0 s (got " << dt_s << ")";
  } else if (report.basis == contact::TimeStepBasis::contact_time) {
    s << "time step " << dt_s << " s is above the safe limit: the largest safe value is " << limit << " s ("
      << max_fraction << " x the smallest " << report.contact_time_name << " = " << report.contact_time_s << " s)";
  } else {
    s << "time step " << dt_s << " s is above the safe limit: the largest safe value is " << limit << " s ("
      << max_fraction << " x the smallest Rayleigh time " << report.rayleigh_time_s << " s, particle "
      << report.rayleigh_particle << ")";
  }
  throw std::invalid_argument(s.str());
}

}  // namespace poresift::dem
