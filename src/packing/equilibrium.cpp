#include "poresift/packing/equilibrium.hpp"

#include <algorithm>
#include <cmath>

#include "poresift/contact/material.hpp"

namespace poresift::packing {

namespace {

// The elastic normal force of the simulation's law at overlap delta > 0 (the law says it).
struct ElasticLaw {
  const dem::Simulation& sim;
  double force(std::uint32_t mat_i, std::uint32_t mat_j, double r_star, double delta) const noexcept {
    return sim.elastic_normal_force_n(mat_i, mat_j, r_star, delta);
  }
};

}  // namespace

std::vector<std::uint32_t> contact_counts(const dem::Simulation& sim) {
  const auto& p = sim.particles();
  const auto& x = p.position_m;
  const auto& r = p.radius_m;
  const dem::MinimumImage image(sim.box());
  const auto& nl = sim.neighbor_list();
  const auto pi = nl.first();
  const auto pj = nl.neighbors();
  std::vector<std::uint32_t> n(p.size(), 0);
  for (std::size_t k = 0; k < nl.pair_count(); ++k) {
    const std::uint32_t i = pi[k], j = pj[k];
    if (r[i] + r[j] - norm(image(x[j] - x[i])) > 0.0) {
      ++n[i];
      ++n[j];
    }
  }
  for (std::size_t i = 0; i < p.size(); ++i)
    for (const dem::Wall& w : sim.walls())
      if (r[i] - dot(x[i] - dem::plane_of(w).point_m, dem::wall_normal(w)) > 0.0) ++n[i];
  return n;
}

EquilibriumMeasures measure_equilibrium(const dem::Simulation& sim) {
  EquilibriumMeasures e;
  e.kinetic_energy_j = sim.kinetic_energy().total();
  e.elastic_energy_j = sim.elastic_energy();
  const ElasticLaw law{sim};
  const auto& p = sim.particles();
  const auto& x = p.position_m;
  const auto& r = p.radius_m;
  const dem::MinimumImage image(sim.box());
  const auto& nl = sim.neighbor_list();
  const auto pi = nl.first();
  const auto pj = nl.neighbors();
  double sum_f = 0.0;
  for (std::size_t k = 0; k < nl.pair_count(); ++k) {
    const std::uint32_t i = pi[k], j = pj[k];
    const double delta = r[i] + r[j] - norm(image(x[j] - x[i]));
    if (!(delta > 0.0)) continue;
    const double f = law.force(p.material[i], p.material[j], contact::effective_radius(r[i], r[j]), delta);
    ++e.contacts;
    sum_f += f;
    e.max_contact_force_n = std::max(e.max_contact_force_n, f);
  }
  const auto& walls = sim.walls();
  const std::vector<std::uint32_t> counts = contact_counts(sim);
  double sum_unbalanced = 0.0;
  std::size_t moving = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (const dem::Wall& w : walls) {
      const double delta = r[i] - dot(x[i] - dem::plane_of(w).point_m, dem::wall_normal(w));
      if (!(delta > 0.0)) continue;
      const double f = law.force(p.material[i], w.material, r[i], delta);
      ++e.contacts;
      sum_f += f;
      e.max_contact_force_n = std::max(e.max_contact_force_n, f);
    }
    if (p.frozen(i)) continue;
    if (counts[i] < 2) {
      ++e.rattlers;
    } else {
      e.skeleton_kinetic_energy_j += 0.5 * p.mass_kg[i] * norm2(p.velocity_m_s[i]) +
                                     0.5 * p.inertia_kg_m2[i] * norm2(p.angular_velocity_rad_s[i]);
    }
    const double u = norm(p.force_n[i]);
    ++moving;
    sum_unbalanced += u;
    e.max_unbalanced_force_n = std::max(e.max_unbalanced_force_n, u);
  }
  if (e.contacts > 0) e.mean_contact_force_n = sum_f / static_cast<double>(e.contacts);
  if (moving > 0) e.mean_unbalanced_force_n = sum_unbalanced / static_cast<double>(moving);
  if (e.mean_contact_force_n > 0.0) e.unbalanced_force_ratio = e.mean_unbalanced_force_n / e.mean_contact_force_n;
  return e;
}

double lifting_energy_j(const dem::Simulation& sim, double reference_diameter_m) {
  const auto& p = sim.particles();
  const double g = norm(sim.config().gravity_m_s2);
  double m = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.frozen(i)) m += p.mass_kg[i];
  return m * g * reference_diameter_m;
}

Displacements displacements(const dem::Simulation& sim, const std::vector<Vec3>& reference, double limit_m) {
  const auto& p = sim.particles();
  const dem::MinimumImage image(sim.box());
  const std::vector<std::uint32_t> counts = contact_counts(sim);
  Displacements d;
  double d2 = 0.0;
  std::size_t skeleton = 0, beyond = 0;
  for (std::size_t i = 0; i < p.size() && i < reference.size(); ++i) {
    if (p.frozen(i) || counts[i] < 2) continue;
    const double x2 = norm2(image(p.position_m[i] - reference[i]));
    ++skeleton;
    if (x2 > limit_m * limit_m) ++beyond;
    d2 = std::max(d2, x2);
  }
  d.max_m = std::sqrt(d2);
  d.fraction_beyond = skeleton > 0 ? static_cast<double>(beyond) / static_cast<double>(skeleton) : 0.0;
  return d;
}

StaticCheck check_static(const dem::Simulation& sim, const StaticCriteria& c, double reference_energy_j,
                         double reference_diameter_m, const std::vector<Vec3>& previous, double wall_pressure_pa,
                         double target_pressure_pa) {
  StaticCheck s;
  s.measures = measure_equilibrium(sim);
  s.kinetic_energy_ratio =
      reference_energy_j > 0.0 ? s.measures.skeleton_kinetic_energy_j / reference_energy_j : std::numeric_limits<double>::infinity();
  bool ok = s.kinetic_energy_ratio < c.kinetic_energy_ratio && s.measures.unbalanced_force_ratio < c.unbalanced_force_ratio;
  if (c.displacement_over_D >= 0.0) {
    if (previous.size() != sim.particles().size()) {
      s.max_displacement_over_D = std::numeric_limits<double>::infinity();
      s.moving_fraction = 1.0;
      ok = false;
    } else {
      const Displacements d = displacements(sim, previous, c.displacement_over_D * reference_diameter_m);
      s.max_displacement_over_D = d.max_m / reference_diameter_m;
      s.moving_fraction = d.fraction_beyond;
      ok = ok && d.fraction_beyond <= c.moving_fraction;
    }
  }
  if (target_pressure_pa > 0.0) {
    s.pressure_error = std::abs(wall_pressure_pa - target_pressure_pa) / target_pressure_pa;
    if (c.pressure_tolerance >= 0.0) ok = ok && s.pressure_error < c.pressure_tolerance;
  }
  s.passed = ok;
  return s;
}

}  // namespace poresift::packing
