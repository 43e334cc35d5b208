#include "poresift/packing/compression.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "poresift/bed/contacts.hpp"
#include "poresift/packing/ls_growth.hpp"
#include "poresift/contact/hertz.hpp"
#include "poresift/dem/timestep.hpp"
#include "stage_runner.hpp"

namespace poresift::packing {

namespace {

constexpr double kLsShare = 0.6;  // of the progress bar, when the packing is grown here

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument("compress_bed: " + what); }

bool finite_positive(double x) { return std::isfinite(x) && x > 0.0; }

}  // namespace

void validate(const CompressionOptions& o) {
  validate(o.distribution);
  if (o.particles < 2) refuse("particles must be >= 2");
  if (!finite_positive(o.side_over_D)) refuse("side_over_D must be finite and > 0");
  if (!finite_positive(o.ls_growth_rate)) refuse("ls_growth_rate must be finite and > 0");
  if (!(o.ls_box_packing_fraction > 0.0 && o.ls_box_packing_fraction < 0.74))
    refuse("ls_box_packing_fraction must lie in (0, 0.74)");
  if (!finite_positive(o.ls_jamming_pressure)) refuse("ls_jamming_pressure must be finite and > 0");
  if (const std::string p = contact::validate_material(o.material); !p.empty()) refuse("material: " + p);
  if (!std::isfinite(o.material.youngs_modulus_pa)) refuse("material: Young's modulus must be finite");
  if (o.target_mean_overlap > 0.0) {
    if (!(o.target_mean_overlap < 0.134)) refuse("target_mean_overlap must lie in (0, 0.134) (0.134: every throat sealed)");
    if (!finite_positive(o.overlap_tolerance)) refuse("overlap_tolerance must be finite and > 0");
    if (o.max_overlap_iterations < 1) refuse("max_overlap_iterations must be >= 1");
    if (!(o.pressure_pa >= 0.0) || !std::isfinite(o.pressure_pa)) refuse("pressure_pa must be finite and >= 0");
  } else if (!finite_positive(o.pressure_pa)) {
    refuse("pressure_pa must be finite and > 0 (or give target_mean_overlap)");
  }
  if (!(o.time_step_fraction > 0.0 && o.time_step_fraction <= 0.3)) refuse("time_step_fraction must lie in (0, 0.3]");
  if (!finite_positive(o.servo_time_crossings)) refuse("servo_time_crossings must be finite and > 0");
  if (!finite_positive(o.estimate_coordination) || !(o.estimate_packing_fraction > 0.0 && o.estimate_packing_fraction < 1.0))
    refuse("estimate_coordination must be > 0 and estimate_packing_fraction in (0, 1)");
  if (!finite_positive(o.skin_over_D)) refuse("skin_over_D must be finite and > 0");
  const auto& c = o.criteria;
  if (!(c.kinetic_energy_ratio > 0.0) || !(c.unbalanced_force_ratio > 0.0) || !(c.check_interval_s > 0.0) ||
      !(c.max_time_s > 0.0))
    refuse("criteria: kinetic_energy_ratio, unbalanced_force_ratio, check_interval_s and max_time_s must be > 0");
  if (o.report_every_steps < 1) refuse("report_every_steps must be >= 1");
}

namespace {

double effective_modulus_of(const contact::Material& m) {
  return contact::effective_modulus(contact::elastic(m), contact::elastic(m));
}

// The vertical strain of an affine oedometric compression whose contacts carry the estimated
// stress: a contact at angle theta to z overlaps by eps D cos^2 theta, and with contact normals
// spread evenly sigma_zz = (3 z phi / (pi D^2)) (4/3) E* sqrt(D/4) (eps D)^(3/2) <cos^5> with
// <cos^5 theta> = 1/6 over the sphere: eps = (2 pi D^2 P / (z phi k_H))^(2/3) / D,
// k_H = (4/3) E* sqrt(D/4); that is 2^(2/3) times the overlap of the mean contact force.
double strain_estimate(double pressure_pa, const CompressionOptions& o, double D) {
  return std::cbrt(4.0) * force_balance_overlap_over_D(pressure_pa, o.material, D, o.estimate_coordination,
                                                       o.estimate_packing_fraction);
}

// The servo of the file comment for the pressure P at strain eps of a bed of height H.
dem::ServoControl servo_for(double pressure_pa, double eps, double height_m, double area_m2, double density,
                            double packing_fraction, double crossings) {
  const double modulus = 1.5 * pressure_pa / eps;
  const double wave_speed = std::sqrt(modulus / (packing_fraction * density));
  const double tau = crossings * height_m / wave_speed;
  dem::ServoControl s;
  s.target_pressure_pa = pressure_pa;
  s.gain_m_s_n = height_m / (modulus * area_m2 * tau);
  s.max_speed_m_s = 10.0 * eps * height_m / tau;
  s.area_m2 = 0.0;  // the box's cross-section
  return s;
}

// The time step of the file comment, at the estimated mean overlap.
double compression_time_step(const CompressionOptions& o, double d_min, double mean_overlap_over_D, double D) {
  const double r_min = 0.5 * d_min;
  const double r_star = 0.5 * r_min;
  const double m_star = 0.5 * dem::sphere_mass(r_min, o.material.density_kg_m3);
  const double delta = 5.0 * mean_overlap_over_D * D;
  const double k = 2.0 * effective_modulus_of(o.material) * std::sqrt(r_star * delta);
  return o.time_step_fraction * dem::linear_contact_time(m_star, k);
}

double mean_pair_overlap_over_D(const dem::Simulation& sim, double D, std::vector<double>* all = nullptr) {
  const bed::Bed b = simulation_bed(sim, {}, D, false);
  const auto contacts = find_contacts(b, 0.0);
  double sum = 0.0;
  std::size_t n = 0;
  for (const auto& c : contacts) {
    if (!(c.overlap_m > 0.0)) continue;
    sum += c.overlap_m / D;
    ++n;
    if (all) all->push_back(c.overlap_m / D);
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

std::string stage_name(double pressure_pa, std::size_t iteration, bool target) {
  std::ostringstream s;
  s.precision(4);
  s << "compress to P = " << pressure_pa << " Pa";
  if (target) s << " (overlap search " << iteration + 1 << ")";
  return s.str();
}

// The LS growth of step 1: the diameters drawn from the seed, the box between the walls.
LsOptions ls_options(const CompressionOptions& o, double D) {
  std::mt19937_64 rng(o.seed);
  const bed::BedDiameters d = draw_diameters(o.distribution, o.particles, rng);
  LsOptions ls;
  ls.relative_diameters.resize(d.diameter_m.size());
  for (std::size_t i = 0; i < d.diameter_m.size(); ++i) ls.relative_diameters[i] = d.diameter_m[i] / D;
  ls.box = box_for_packing_fraction(ls.relative_diameters, {D, o.side_over_D, o.ls_box_packing_fraction, true});
  ls.growth_rate = o.ls_growth_rate;
  ls.jamming_pressure = o.ls_jamming_pressure;
  ls.seed = o.seed;
  ls.output_reference_diameter_m = D;
  return ls;
}

// The pressure of the first relaxation: P, or with a target overlap and no first guess the
// estimate's inverse (delta/D ~ P^(2/3)).
double first_pressure(const CompressionOptions& o) {
  double pressure = o.pressure_pa;
  if (o.target_mean_overlap > 0.0 && !(pressure > 0.0)) {
    const double D = reference_diameter(o.distribution);
    const double at_1pa = force_balance_overlap_over_D(1.0, o.material, D, o.estimate_coordination, o.estimate_packing_fraction);
    pressure = std::pow(o.target_mean_overlap / at_1pa, 1.5);
  }
  return pressure;
}

// Step 2's set-up for a bed `source` (the packing, or a checkpoint's state) between the walls at
// its box's lo.z and hi.z, at pressure P; its bed left empty (compression_start fills it).
CompressionStart start_geometry(const CompressionOptions& o, const bed::Bed& source, double pressure) {
  const bed::Box& pbox = source.box;
  if (!(pbox.periodic[0] && pbox.periodic[1]) || pbox.periodic[2]) refuse("the packing must be periodic in x and y, bounded in z");
  const double D = reference_diameter(o.distribution);
  CompressionStart g;
  g.pressure_pa = pressure;
  g.floor_z_m = pbox.lo.z;
  g.area_m2 = pbox.length(0) * pbox.length(1);
  double d_min = std::numeric_limits<double>::infinity();
  for (double r : source.radius) {
    d_min = std::min(d_min, 2.0 * r);
    g.solid_volume_m3 += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  g.height0_m = pbox.length(2);
  g.mean_overlap_estimate =
      force_balance_overlap_over_D(pressure, o.material, D, o.estimate_coordination, o.estimate_packing_fraction);
  g.strain = strain_estimate(pressure, o, D);
  g.lid_z_m = g.floor_z_m + g.height0_m * (1.0 - g.strain);
  g.servo = servo_for(pressure, g.strain, g.height0_m, g.area_m2, o.material.density_kg_m3, o.estimate_packing_fraction,
                      o.servo_time_crossings);
  g.time_step_s = compression_time_step(o, d_min, g.mean_overlap_estimate, D);
  return g;
}

}  // namespace

bed::Bed grow_compression_packing(const CompressionOptions& o) {
  validate(o);
  LsPacker packer(ls_options(o, reference_diameter(o.distribution)));
  return packer.run().bed;
}

CompressionStart compression_start(const CompressionOptions& o, const bed::Bed& packing) {
  validate(o);
  CompressionStart s = start_geometry(o, packing, first_pressure(o));
  s.bed = packing;
  for (Vec3& x : s.bed.position) x.z = s.compressed_z(x.z);
  return s;
}

bed::SizeDistribution CompressionOptions::monodisperse_4mm() {
  bed::SizeDistribution d;
  d.kind = bed::SizeDistributionKind::monodisperse;
  d.diameter_m = 4e-3;
  return d;
}

StaticCriteria CompressionOptions::default_criteria() {
  StaticCriteria c;
  c.kinetic_energy_ratio = 1e-6;   // KE / elastic energy
  c.unbalanced_force_ratio = 1e-4;
  c.displacement_over_D = -1.0;    // overlaps are ~1e-4 D: KE and UFR are the sharper tests
  c.pressure_tolerance = 1e-3;
  c.check_interval_s = 2e-4;
  c.max_time_s = 5.0;
  return c;
}

double mean_contact_force_estimate(double pressure_pa, double diameter_m, double coordination, double packing_fraction) {
  return std::numbers::pi * diameter_m * diameter_m * pressure_pa / (coordination * packing_fraction);
}

double hertz_overlap_over_D(double force_n, double effective_modulus_pa, double diameter_m) {
  return std::cbrt(std::pow(1.5 * force_n / (effective_modulus_pa * diameter_m * diameter_m), 2.0));
}

double force_balance_overlap_over_D(double pressure_pa, const contact::Material& m, double D, double z, double phi) {
  return hertz_overlap_over_D(mean_contact_force_estimate(pressure_pa, D, z, phi), effective_modulus_of(m), D);
}

std::string describe(const CompressionOptions& o) {
  std::ostringstream s;
  s.precision(4);
  s << "Lubachevsky-Stillinger packing (gamma = " << o.ls_growth_rate << "), Hertz-Mindlin E = " << o.material.youngs_modulus_pa
    << " Pa, nu = " << o.material.poisson_ratio << ", e = " << o.material.restitution << ", mu = " << o.material.friction
    << ", no gravity, servo top wall to ";
  if (o.target_mean_overlap > 0.0) s << "the pressure giving mean delta/D = " << o.target_mean_overlap;
  else s << "P = " << o.pressure_pa << " Pa";
  s << ", relaxation " << name(o.relaxation);
  return s.str();
}

CompressionOptions with_particles(const CompressionOptions& o, std::size_t n) {
  CompressionOptions c = o;
  c.side_over_D *= std::cbrt(static_cast<double>(n) / static_cast<double>(o.particles));
  c.particles = n;
  return c;
}

CompressionResult compress_bed(const CompressionOptions& o, const ProgressCallback& progress,
                               const ProtocolCheckpoint* resume, const bed::Bed* packing_in) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  validate(o);
  CompressionResult result;
  ProtocolResult& pr = result.protocol;
  pr.protocol = describe(o);
  const double D = reference_diameter(o.distribution);
  const bool target = o.target_mean_overlap > 0.0;
  if (resume != nullptr && (resume->seed != o.seed || resume->n_particles != o.particles))
    refuse("the checkpoint is of another run (seed or particle count differ)");
  const bool resume_dem = resume != nullptr && resume->state.size() > 0;
  const double ls_share = packing_in == nullptr ? kLsShare : 0.0;
  const auto finish_time = [&] { pr.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count(); };

  // 1. The packing.
  bed::Bed packing;
  if (packing_in != nullptr) {
    packing = *packing_in;
  } else if (!resume_dem) {
    LsOptions ls = ls_options(o, D);
    const auto t_ls = clock::now();
    LsPacker packer = resume != nullptr && resume->packing ? LsPacker(ls, *resume->packing) : LsPacker(ls);
    ProtocolProgress report;
    report.stage = "Lubachevsky-Stillinger growth";
    report.stage_count = 2;
    report.kinetic_energy_ratio = std::numeric_limits<double>::quiet_NaN();
    report.unbalanced_force_ratio = std::numeric_limits<double>::quiet_NaN();
    report.mean_overlap_over_D = std::numeric_limits<double>::quiet_NaN();
    report.wall_pressure_pa = std::numeric_limits<double>::quiet_NaN();
    const double log_jam = std::log(std::max(o.ls_jamming_pressure, 10.0));
    const LsResult ls_result = packer.run([&](const LsProgress& p) {
      if (!progress) return true;
      report.steps = static_cast<std::size_t>(p.events);
      report.packing_fraction = p.packing_fraction;
      report.reduced_pressure = p.reduced_pressure;
      const double f = std::clamp(std::log(std::max(p.reduced_pressure, 1.0)) / log_jam, 0.0, 0.99);
      report.fraction = ls_share * f;
      return progress(report);
    });
    if (ls_result.stop_reason == LsStopReason::callback) {
      ProtocolCheckpoint& c = pr.checkpoint;
      c.stage = 0;
      c.packing = packer.state();
      c.seed = o.seed;
      c.n_particles = o.particles;
      finish_time();
      return result;
    }
    packing = ls_result.bed;
    result.packing = packing;
    StageReport r;
    r.name = "Lubachevsky-Stillinger growth";
    r.steps = static_cast<std::size_t>(ls_result.events);
    r.wall_time_s = std::chrono::duration<double>(clock::now() - t_ls).count();
    pr.stages.push_back(r);
  }

  // 2. The DEM bed: floor at the packing's lo.z, servo wall at its hi.z, pre-compressed.
  std::size_t iteration = 0;
  double prev_p = 0.0, prev_overlap = 0.0;
  if (resume_dem) {
    iteration = resume->overlap_search_step;
    prev_p = resume->previous_pressure_pa;
    prev_overlap = resume->previous_mean_overlap;
  }
  const bed::Bed& source = resume_dem ? resume->state : packing;
  const CompressionStart start = start_geometry(o, source, resume_dem ? resume->pressure_pa : first_pressure(o));
  const double floor_z = start.floor_z_m;
  const double area = start.area_m2;
  const double solid = start.solid_volume_m3;
  double pressure = start.pressure_pa;
  result.ls_packing_fraction = resume_dem ? std::numeric_limits<double>::quiet_NaN() : solid / (area * start.height0_m);

  dem::Particles particles;
  particles.reserve(source.size());
  for (std::size_t i = 0; i < source.size(); ++i) {
    Vec3 x = source.position[i];
    if (!resume_dem) x.z = start.compressed_z(x.z);
    const double r = source.radius[i];
    particles.add(x, r, dem::sphere_mass(r, o.material.density_kg_m3), 0);
  }
  if (resume_dem) particles = detail::particles_with_state(particles, resume->state);
  std::vector<dem::Wall> walls;
  if (resume_dem) {
    walls = resume->walls;
  } else {
    walls.push_back(dem::fixed_wall(2, true, floor_z, 0));
    dem::Wall top;
    top.axis = 2;
    top.normal_positive = false;
    top.position_m = start.lid_z_m;
    top.material = 0;
    top.motion = dem::WallMotion::servo;
    top.servo = start.servo;
    walls.push_back(top);
  }
  dem::SimulationConfig config;
  config.dt_s = start.time_step_s;
  config.law = contact::HertzMindlinLaw::Parameters{};
  config.skin_m = o.skin_over_D * D;
  config.max_time_step_fraction = std::numeric_limits<double>::infinity();
  config.threads = o.threads;
  bed::Box box = source.box;
  box.hi.z = floor_z + start.height0_m;
  dem::Simulation sim(particles, std::vector<contact::Material>{o.material}, walls, box, config);
  std::vector<Vec3> check_reference;
  if (resume_dem && resume->dynamics) {
    sim.restore(*resume->dynamics);
    check_reference = resume->check_reference;
  }

  FireState fire;
  fire.alpha = o.fire.alpha_start;
  std::size_t steps_done = 0;
  if (resume_dem) {
    fire = resume->fire;
    steps_done = resume->stage_steps;
  }
  while (true) {
    detail::StageSpec spec;
    spec.name = stage_name(pressure, iteration, target);
    spec.index = 1;
    spec.count = 2;
    const double span = 1.0 - ls_share;
    const double per = target ? span / static_cast<double>(std::min<std::size_t>(o.max_overlap_iterations, 3)) : span;
    spec.fraction_lo = std::min(0.99, ls_share + per * static_cast<double>(iteration));
    spec.fraction_hi = std::min(1.0, spec.fraction_lo + per);
    spec.relaxation = o.relaxation;
    spec.fire = o.fire;
    spec.criteria = o.criteria;
    spec.energy = detail::EnergyReference::elastic;
    spec.reference_diameter_m = D;
    spec.servo_wall = 1;
    spec.report_every_steps = o.report_every_steps;
    detail::StageOutcome out = detail::run_stage(sim, spec, steps_done, fire, progress, std::move(check_reference));
    steps_done = 0;
    check_reference.clear();
    if (out.stopped) {
      ProtocolCheckpoint& c = pr.checkpoint;
      c.stage = 1;
      c.stage_steps = out.steps;
      c.state = simulation_bed(sim, {}, D, true);
      c.state.box = box;
      c.walls = sim.walls();
      c.dynamics = sim.dynamic_state();
      c.check_reference = std::move(out.check_reference);
      c.fire = fire;
      c.pressure_pa = pressure;
      c.overlap_search_step = iteration;
      c.previous_pressure_pa = prev_p;
      c.previous_mean_overlap = prev_overlap;
      c.seed = o.seed;
      c.n_particles = o.particles;
      result.pressure_pa = pressure;
      finish_time();
      return result;
    }
    pr.stages.push_back({spec.name, out.steps, config.dt_s, static_cast<double>(out.steps) * config.dt_s, out.wall_time_s,
                         out.last, sim.neighbor_build_count()});
    if (!target) break;
    const double mean = mean_pair_overlap_over_D(sim, D);
    ++iteration;
    if (std::abs(mean / o.target_mean_overlap - 1.0) < o.overlap_tolerance) break;
    if (iteration >= o.max_overlap_iterations) {
      std::ostringstream s;
      s << "compress_bed: the mean overlap " << mean << " is not within " << o.overlap_tolerance << " of the target "
        << o.target_mean_overlap << " after " << iteration << " pressures (last P = " << pressure << " Pa)";
      throw std::runtime_error(s.str());
    }
    // The next pressure: the Hertz scaling delta ~ P^(2/3) from one point, then the secant of
    // log delta against log P through the last two.
    double exponent = 2.0 / 3.0;
    if (prev_p > 0.0 && prev_overlap > 0.0 && pressure != prev_p && mean != prev_overlap) {
      const double slope = std::log(mean / prev_overlap) / std::log(pressure / prev_p);
      if (slope > 0.2 && slope < 2.0) exponent = slope;
    }
    prev_p = pressure;
    prev_overlap = mean;
    pressure *= std::pow(o.target_mean_overlap / mean, 1.0 / exponent);
    // The servo's gain and speed limit stay those of the first pressure (dem::Simulation sets
    // only the target): the gain varies as P^(-1/6), the wall then needs a few more time constants.
    sim.set_servo_target_pressure(1, pressure);
    fire = FireState{};
    fire.alpha = o.fire.alpha_start;
  }
  for (Vec3& v : sim.velocities_m_s()) v = Vec3{};  // frozen
  for (Vec3& w : sim.angular_velocities_rad_s()) w = Vec3{};

  pr.completed = true;
  pr.summary = summarize_bed(sim, D, floor_z, std::size_t{1});
  pr.bed = simulation_bed(sim, {}, D, false);
  pr.bed.box = box;
  pr.bed.box.hi.z = sim.walls()[1].position_m;
  result.pressure_pa = pressure;
  result.overlap_iterations = target ? iteration : 0;
  (void)mean_pair_overlap_over_D(sim, D, &result.overlaps_over_D);
  // The estimate at the bed's own coordination (pair contacts per sphere) and packing fraction.
  const double z = 2.0 * static_cast<double>(pr.summary.contacts) / static_cast<double>(pr.summary.n_particles);
  const double phi = solid / (area * (sim.walls()[1].position_m - floor_z));
  result.force_balance_overlap_over_D = force_balance_overlap_over_D(pressure, o.material, D, z, phi);
  const auto& s = pr.summary.stress_pa;
  const double p_mean = (s[0][0] + s[1][1] + s[2][2]) / 3.0;
  result.force_balance_overlap_trace_over_D = force_balance_overlap_over_D(p_mean, o.material, D, z, phi);
  finish_time();
  return result;
}

}  // namespace poresift::packing
