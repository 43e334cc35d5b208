#include "poresift/packing/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "poresift/bed/contacts.hpp"
#include "poresift/bed/statistics.hpp"
#include "stage_runner.hpp"

namespace poresift::packing {

std::string_view name(Relaxation relaxation) noexcept {
  return relaxation == Relaxation::fire ? "fire" : "damped";
}

std::optional<Relaxation> parse_relaxation(std::string_view text) noexcept {
  if (text == "damped") return Relaxation::damped;
  if (text == "fire") return Relaxation::fire;
  return std::nullopt;
}

bed::Bed simulation_bed(const dem::Simulation& sim, const std::vector<std::int32_t>& type, double reference_diameter_m,
                   bool with_velocities) {
  const auto& p = sim.particles();
  bed::Bed b;
  b.box = sim.box();
  b.reference_diameter_m = reference_diameter_m;
  b.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    b.add(static_cast<std::int64_t>(i), i < type.size() ? type[i] : 1, p.position_m[i], p.radius_m[i]);
  if (with_velocities) {
    b.velocity = p.velocity_m_s;
    b.angular_velocity = p.angular_velocity_rad_s;
  }
  // The box's bounded axes must hold every centre (the bed format refuses one outside); the
  // engine lets particles leave a bounded axis that has no wall (the free surface).
  for (int a = 0; a < 3; ++a) {
    if (b.box.periodic[static_cast<std::size_t>(a)]) continue;
    for (const Vec3& x : b.position) {
      bed::coordinate(b.box.lo, a) = std::min(bed::coordinate(b.box.lo, a), bed::coordinate(x, a));
      bed::coordinate(b.box.hi, a) = std::max(bed::coordinate(b.box.hi, a), bed::coordinate(x, a));
    }
  }
  return b;
}

BedSummary summarize_bed(const dem::Simulation& sim, double D, double floor_z_m, std::optional<std::size_t> top_wall) {
  BedSummary s;
  const bed::Bed bed = simulation_bed(sim, {}, D, false);
  s.n_particles = bed.size();
  s.reference_diameter_m = D;
  const double sphere_top = bed_top(bed), sphere_bottom = bed_bottom(bed);
  const double top = top_wall ? sim.walls()[*top_wall].position_m : sphere_top;
  s.height_over_D = (top - floor_z_m) / D;
  s.bulk_z_lo_m = sphere_bottom + 2.0 * D;
  s.bulk_z_hi_m = sphere_top - 2.0 * D;
  if (s.bulk_z_hi_m > s.bulk_z_lo_m) s.packing_fraction = packing_fraction(bed, s.bulk_z_lo_m, s.bulk_z_hi_m);
  else s.packing_fraction = std::numeric_limits<double>::quiet_NaN();

  std::vector<bed::Contact> contacts = find_contacts(bed, 0.0);
  std::erase_if(contacts, [](const bed::Contact& c) { return !(c.overlap_m > 0.0); });
  s.contacts = contacts.size();
  double sum = 0.0;
  for (const bed::Contact& c : contacts) {
    sum += c.overlap_m / D;
    s.max_overlap_over_D = std::max(s.max_overlap_over_D, c.overlap_m / D);
  }
  if (!contacts.empty()) s.mean_overlap_over_D = sum / static_cast<double>(contacts.size());
  s.coordination = s.bulk_z_hi_m > s.bulk_z_lo_m ? coordination(bed, contacts, s.bulk_z_lo_m, s.bulk_z_hi_m).mean
                                                  : std::numeric_limits<double>::quiet_NaN();
  s.wall_contacts = sim.contact_statistics().wall_contacts;

  const auto& box = sim.box();
  const double area = box.length(0) * box.length(1);
  s.stress_pa = sim.love_weber_stress(area * (top - floor_z_m));
  s.wall_pressure_pa = top_wall ? detail::wall_pressure(sim, *top_wall) : std::numeric_limits<double>::quiet_NaN();
  const EquilibriumMeasures m = measure_equilibrium(sim);
  s.kinetic_energy_j = m.kinetic_energy_j;
  s.unbalanced_force_ratio = m.unbalanced_force_ratio;
  return s;
}

}  // namespace poresift::packing
