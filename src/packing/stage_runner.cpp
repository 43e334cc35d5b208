#include "stage_runner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace poresift::packing::detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// How far a stage has come, in [0, 1): the larger of the simulated time over the expected time
// (capped at 0.9: a stage is not done until it is static) and the progress of the unbalanced-
// force ratio, on a log scale, from its first measured value to the threshold.
double stage_fraction(const StageSpec& spec, double t, double ufr_first, double ufr_now) {
  double f = 0.0;
  if (spec.expected_time_s > 0.0) f = std::min(0.9, t / spec.expected_time_s);
  const double thr = spec.criteria.unbalanced_force_ratio;
  if (std::isfinite(ufr_first) && std::isfinite(ufr_now) && ufr_first > thr && ufr_now > 0.0) {
    const double c = std::log(ufr_first / std::max(ufr_now, thr)) / std::log(ufr_first / thr);
    f = std::max(f, std::clamp(c, 0.0, 0.99));
  }
  return f;
}

}  // namespace

double wall_pressure(const dem::Simulation& sim, std::size_t w) {
  const dem::Wall& wall = sim.walls()[w];
  const double f = 0.0 - dot(sim.wall_force(w), dem::wall_normal(wall));
  return f / dem::wall_area(wall, sim.box());
}

StageOutcome run_stage(dem::Simulation& sim, const StageSpec& spec, std::size_t steps_done, FireState& fire,
                       const ProgressCallback& progress, std::vector<Vec3> check_reference) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const double dt = sim.config().dt_s;
  const std::size_t check_every =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(spec.criteria.check_interval_s / dt)));
  const std::size_t max_steps = static_cast<std::size_t>(std::ceil(spec.criteria.max_time_s / dt));
  const double target = spec.servo_wall ? sim.walls()[*spec.servo_wall].servo.target_pressure_pa : 0.0;

  StageOutcome out;
  out.steps = steps_done;
  std::vector<Vec3> previous = std::move(check_reference);  // positions at the last check
  double ufr_first = kNaN;
  double f_max = 0.0;
  ProtocolProgress report;
  report.stage = spec.name;
  report.stage_index = spec.index;
  report.stage_count = spec.count;
  report.kinetic_energy_ratio = kNaN;
  report.unbalanced_force_ratio = kNaN;
  report.mean_overlap_over_D = kNaN;
  report.wall_pressure_pa = kNaN;
  report.packing_fraction = kNaN;
  report.reduced_pressure = kNaN;

  const auto check = [&]() {
    const double pressure = spec.servo_wall ? wall_pressure(sim, *spec.servo_wall) : kNaN;
    const double e_ref =
        spec.energy == EnergyReference::lifting ? lifting_energy_j(sim, spec.reference_diameter_m) : sim.elastic_energy();
    out.last = check_static(sim, spec.criteria, e_ref, spec.reference_diameter_m, previous, pressure, target);
    previous = sim.particles().position_m;
    if (!std::isfinite(ufr_first)) ufr_first = out.last.measures.unbalanced_force_ratio;
    report.kinetic_energy_ratio = out.last.kinetic_energy_ratio;
    report.unbalanced_force_ratio = out.last.measures.unbalanced_force_ratio;
    report.mean_overlap_over_D = sim.contact_statistics().mean_overlap_over_d;
    report.wall_pressure_pa = pressure;
    return out.last.passed && static_cast<double>(out.steps) * dt >= spec.min_time_s;
  };
  const auto tell = [&]() -> bool {
    if (!progress) return true;
    report.steps = out.steps;
    report.simulated_time_s = static_cast<double>(out.steps) * dt;
    // Never backwards: the unbalanced force does not fall monotonically.
    f_max = std::max(f_max, stage_fraction(spec, report.simulated_time_s, ufr_first, report.unbalanced_force_ratio));
    const double f = f_max;
    report.fraction = spec.fraction_lo + f * (spec.fraction_hi - spec.fraction_lo);
    return progress(report);
  };

  const auto finish = [&] {
    out.check_reference = std::move(previous);
    out.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count();
    return out;
  };
  if (steps_done == 0 && check()) return finish();
  if (!tell()) {
    out.stopped = true;
    return finish();
  }
  // FIRE mixes the velocities after every step; `sim` is the simulation the observer is given.
  const dem::Simulation::Observer fire_step = [&](const dem::Simulation&) { fire_update(sim, spec.fire, fire); };
  while (true) {
    // The steps up to the next check, report or step limit in one call: a team of threads then
    // starts once per call rather than once per step (a parallel region's fork and join are two
    // system calls in libgomp). Nothing is tested between those boundaries, so this is the same
    // run as one step at a time.
    const std::size_t to_check = check_every - out.steps % check_every;
    const std::size_t to_report = spec.report_every_steps - out.steps % spec.report_every_steps;
    const std::size_t to_limit = out.steps < max_steps ? max_steps - out.steps : 1;
    const std::size_t chunk = std::min({to_check, to_report, to_limit});
    if (spec.relaxation == Relaxation::fire) sim.run(chunk, fire_step, 1);
    else sim.run(chunk);
    out.steps += chunk;
    if (out.steps % check_every == 0 && check()) break;
    if (out.steps % spec.report_every_steps == 0 && !tell()) {
      out.stopped = true;
      break;
    }
    if (out.steps >= max_steps) {
      std::ostringstream s;
      s.precision(3);
      s << spec.name << ": not static after " << spec.criteria.max_time_s << " s of simulated time (" << out.steps
        << " steps): kinetic-energy ratio " << out.last.kinetic_energy_ratio << " (limit "
        << spec.criteria.kinetic_energy_ratio << "), unbalanced-force ratio " << out.last.measures.unbalanced_force_ratio
        << " (limit " << spec.criteria.unbalanced_force_ratio << "), " << out.last.moving_fraction
        << " of the load-bearing particles moved more than " << spec.criteria.displacement_over_D
        << " D in the last check interval (limit " << spec.criteria.moving_fraction << "; largest "
        << out.last.max_displacement_over_D << " D)";
      if (spec.servo_wall) s << ", wall pressure error " << out.last.pressure_error << " (limit " << spec.criteria.pressure_tolerance << ")";
      s << "; raise max_time or relax the criteria";
      throw std::runtime_error(s.str());
    }
  }
  if (!out.stopped) tell();
  return finish();
}

dem::Particles particles_with_state(const dem::Particles& particles, const bed::Bed& state) {
  dem::Particles p = particles;
  p.position_m = state.position;
  p.velocity_m_s = state.velocity.empty() ? std::vector<Vec3>(p.size()) : state.velocity;
  p.angular_velocity_rad_s = state.angular_velocity.empty() ? std::vector<Vec3>(p.size()) : state.angular_velocity;
  return p;
}

}  // namespace poresift::packing::detail
