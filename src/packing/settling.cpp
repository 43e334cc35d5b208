#include "poresift/packing/settling.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "poresift/packing/lattice_release.hpp"
#include "poresift/dem/timestep.hpp"
#include "stage_runner.hpp"

namespace poresift::packing {

namespace {

[[noreturn]] void refuse(const std::string& what) { throw std::invalid_argument("settle_bed: " + what); }

}  // namespace

void validate(const SettlingOptions& o) {
  validate(o.distribution);
  if (o.particles < 1) refuse("particles must be >= 1");
  if (!(o.side_x_over_D > 0.0 && o.side_y_over_D > 0.0 && std::isfinite(o.side_x_over_D) && std::isfinite(o.side_y_over_D)))
    refuse("side_x_over_D and side_y_over_D must be finite and > 0");
  if (const std::string p = contact::validate_material(o.material); !p.empty()) refuse("material: " + p);
  if (!(o.gravity_m_s2 > 0.0 && std::isfinite(o.gravity_m_s2))) refuse("gravity_m_s2 must be finite and > 0");
  if (!(o.skin_over_D > 0.0 && std::isfinite(o.skin_over_D))) refuse("skin_over_D must be finite and > 0");
  if (o.stages.empty()) refuse("at least one stage is needed");
  for (std::size_t s = 0; s < o.stages.size(); ++s) {
    const auto& st = o.stages[s];
    const std::string w = "stages[" + std::to_string(s) + "].";
    if (!(st.normal_stiffness_n_m > 0.0 && std::isfinite(st.normal_stiffness_n_m))) refuse(w + "normal_stiffness_n_m must be finite and > 0");
    if (!(st.time_step_fraction > 0.0 && st.time_step_fraction <= 0.3))
      refuse(w + "time_step_fraction must lie in (0, 0.3] (velocity Verlet on a network of springs)");
    const auto& c = st.criteria;
    if (!(c.kinetic_energy_ratio > 0.0) || !(c.unbalanced_force_ratio > 0.0))
      refuse(w + "criteria: kinetic_energy_ratio and unbalanced_force_ratio must be > 0");
    if (!(c.check_interval_s > 0.0) || !(c.max_time_s > 0.0)) refuse(w + "criteria: check_interval_s and max_time_s must be > 0");
  }
  if (o.report_every_steps < 1) refuse("report_every_steps must be >= 1");
}

namespace {

std::string stage_name(const SettlingStage& s, std::size_t index) {
  std::ostringstream o;
  o.precision(3);
  o << (index == 0 ? "settle" : "relax") << ", k_n = " << s.normal_stiffness_n_m << " N/m (" << name(s.relaxation) << ")";
  return o.str();
}

}  // namespace

std::vector<SettlingStage> SettlingOptions::default_settling_stages() {
  // Stage 1 only has to bring the bed to rest in its final structure: loose criteria. Stage 2
  // makes it static at the stiff spring. KE / E_ref < 1e-4 (an rms speed of ~3 mm/s, with the
  // displacement test holding 99.9 % of the load-bearing spheres to 0.5 mm/s): at w = 0.5 the
  // damped stage ran another 0.84 s (84,000 steps) from there to 1e-6 and changed nothing
  // (15,000 spheres: phi 0.6667596 vs 0.6667597, 142,989 vs 142,986 throats, R at P_p = 0.999
  // 11.485 vs 11.488; 287 s instead of 433 s on 2 threads; docs/beds.md).
  SettlingStage soft;
  soft.normal_stiffness_n_m = 1e4;
  soft.relaxation = Relaxation::damped;
  soft.criteria.kinetic_energy_ratio = 1e-4;
  soft.criteria.unbalanced_force_ratio = 1e-2;
  soft.criteria.displacement_over_D = 1e-3;
  soft.criteria.moving_fraction = 1e-3;
  soft.criteria.pressure_tolerance = -1.0;
  soft.criteria.check_interval_s = 0.01;
  soft.criteria.max_time_s = 10.0;
  SettlingStage stiff = soft;
  stiff.normal_stiffness_n_m = 2e5;
  stiff.relaxation = Relaxation::fire;
  stiff.criteria.kinetic_energy_ratio = 1e-6;
  stiff.criteria.unbalanced_force_ratio = 1e-4;
  stiff.criteria.displacement_over_D = 1e-4;
  stiff.criteria.check_interval_s = 0.002;
  stiff.criteria.max_time_s = 2.0;
  return {soft, stiff};
}

std::string describe(const SettlingOptions& o) {
  std::ostringstream s;
  s.precision(3);
  s << "lattice release, gravity settling:";
  for (std::size_t i = 0; i < o.stages.size(); ++i)
    s << (i == 0 ? " " : " -> ") << "k_n = " << o.stages[i].normal_stiffness_n_m << " N/m (" << name(o.stages[i].relaxation)
      << ")";
  s << "; e = " << o.material.restitution << ", mu = " << o.material.friction;
  return s.str();
}

SettlingOptions with_particles(const SettlingOptions& o, std::size_t n) {
  SettlingOptions s = o;
  const double f = std::cbrt(static_cast<double>(n) / static_cast<double>(o.particles));
  s.particles = n;
  s.side_x_over_D *= f;
  s.side_y_over_D *= f;
  return s;
}

double settling_time_step(const SettlingOptions& o, const SettlingStage& stage) {
  const auto classes = size_classes(o.distribution);
  const double d_min = classes.front().diameter_m;
  const double m_star = 0.5 * dem::sphere_mass(0.5 * d_min, o.material.density_kg_m3);
  return stage.time_step_fraction * dem::linear_contact_time(m_star, stage.normal_stiffness_n_m);
}

LatticeBed settling_release(const SettlingOptions& o) {
  validate(o);
  std::mt19937_64 rng(o.seed);
  const bed::BedDiameters diameters = draw_diameters(o.distribution, o.particles, rng);
  const double D = diameters.reference_diameter_m;
  LatticeRelease release;
  release.side_x_m = o.side_x_over_D * D;
  release.side_y_m = o.side_y_over_D * D;
  release.gap = o.lattice_gap;
  release.jitter = o.lattice_jitter;
  release.reference_diameter_m = D;
  return release_on_lattice(diameters.diameter_m, release, rng);
}

ProtocolResult settle_bed(const SettlingOptions& o, const ProgressCallback& progress, const ProtocolCheckpoint* resume) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  validate(o);
  const LatticeBed lattice = settling_release(o);
  const double D = lattice.bed.reference_diameter_m;

  dem::Particles particles;
  particles.reserve(lattice.bed.size());
  for (std::size_t i = 0; i < lattice.bed.size(); ++i) {
    const double r = lattice.bed.radius[i];
    particles.add(lattice.bed.position[i], r, dem::sphere_mass(r, o.material.density_kg_m3), 0);
  }
  const std::vector<std::int32_t>& type = lattice.bed.type;
  bed::Box box = lattice.bed.box;
  const std::vector<dem::Wall> walls{dem::fixed_wall(2, true, 0.0, 0)};

  ProtocolResult result;
  result.protocol = describe(o);
  std::size_t first = 0, steps_done = 0;
  FireState fire;
  fire.alpha = o.fire.alpha_start;
  if (resume != nullptr) {
    if (resume->seed != o.seed || resume->n_particles != o.particles || resume->state.size() != particles.size())
      refuse("the checkpoint is of another run (seed or particle count differ)");
    if (resume->stage >= o.stages.size()) refuse("the checkpoint's stage is past the protocol's last");
    for (std::size_t i = 0; i < particles.size(); ++i)
      if (resume->state.radius[i] != particles.radius_m[i]) refuse("the checkpoint's radii differ from this run's");
    first = resume->stage;
    steps_done = resume->stage_steps;
    fire = resume->fire;
    particles = detail::particles_with_state(particles, resume->state);
  }

  std::optional<dem::Simulation> sim;
  // The dynamic state to restore into the next simulation: a checkpoint's, then each stage's.
  std::optional<dem::DynamicState> dynamics;
  std::vector<Vec3> check_reference;
  if (resume != nullptr) {
    dynamics = resume->dynamics;
    check_reference = resume->check_reference;
  }
  for (std::size_t s = first; s < o.stages.size(); ++s) {
    const SettlingStage& stage = o.stages[s];
    dem::SimulationConfig config;
    config.dt_s = settling_time_step(o, stage);
    config.gravity_m_s2 = {0.0, 0.0, -o.gravity_m_s2};
    config.law = contact::LinearLaw::Parameters{.normal_stiffness_n_m = stage.normal_stiffness_n_m};
    config.skin_m = o.skin_over_D * D;
    config.max_time_step_fraction = 1.001 * stage.time_step_fraction;
    config.threads = o.threads;
    sim.emplace(particles, std::vector<contact::Material>{o.material}, walls, box, config);
    if (dynamics) sim->restore(*dynamics);

    detail::StageSpec spec;
    spec.name = stage_name(stage, s);
    spec.index = s;
    spec.count = o.stages.size();
    // The settling stage does most of the work (a fall of ~10 D, then the collisions).
    const double share = o.stages.size() > 1 ? 0.7 : 1.0;
    spec.fraction_lo = s == 0 ? 0.0 : share + (1.0 - share) * static_cast<double>(s - 1) / static_cast<double>(o.stages.size() - 1);
    spec.fraction_hi = s == 0 ? share : share + (1.0 - share) * static_cast<double>(s) / static_cast<double>(o.stages.size() - 1);
    spec.relaxation = stage.relaxation;
    spec.fire = o.fire;
    spec.criteria = stage.criteria;
    spec.energy = detail::EnergyReference::lifting;
    spec.reference_diameter_m = D;
    spec.report_every_steps = o.report_every_steps;
    if (s == 0) {
      // The fall of the lattice's top, then a few times as long to come to rest.
      const double t_fall = std::sqrt(2.0 * lattice.top_m / o.gravity_m_s2);
      spec.expected_time_s = 4.0 * t_fall;
      spec.min_time_s = t_fall;
    }
    detail::StageOutcome out = detail::run_stage(*sim, spec, steps_done, fire, progress, std::move(check_reference));
    steps_done = 0;
    check_reference.clear();
    if (out.stopped) {
      ProtocolCheckpoint& c = result.checkpoint;
      c.stage = s;
      c.stage_steps = out.steps;
      c.state = simulation_bed(*sim, type, D, true);
      c.walls = sim->walls();
      c.dynamics = sim->dynamic_state();
      c.check_reference = std::move(out.check_reference);
      c.fire = fire;
      c.seed = o.seed;
      c.n_particles = o.particles;
      result.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count();
      return result;
    }
    result.stages.push_back({spec.name, out.steps, config.dt_s, static_cast<double>(out.steps) * config.dt_s,
                             out.wall_time_s, out.last, sim->neighbor_build_count()});
    // The next stage starts from rest in this one's static configuration, with its springs.
    particles = sim->particles();
    for (auto& v : particles.velocity_m_s) v = Vec3{};
    for (auto& w : particles.angular_velocity_rad_s) w = Vec3{};
    dynamics = sim->dynamic_state();
    fire = FireState{};
    fire.alpha = o.fire.alpha_start;
  }
  result.completed = true;
  result.summary = summarize_bed(*sim, D, 0.0, std::nullopt);
  result.bed = simulation_bed(*sim, type, D, false);
  result.bed.box.lo.z = 0.0;
  result.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count();
  return result;
}

}  // namespace poresift::packing
