#include "poresift/packing/scene_run.hpp"

#include <chrono>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

namespace poresift::packing {
namespace {

// One row of the series: the values of scene_series_columns, in its order.
std::vector<double> series_values(const SceneConfig& s, const dem::Simulation& sim, std::size_t step) {
  std::vector<double> r;
  const double dt = sim.config().dt_s;
  for (auto q : s.output.timeseries) {
    switch (q) {
      case SeriesQuantity::time: r.insert(r.end(), {static_cast<double>(step), static_cast<double>(step) * dt}); break;
      case SeriesQuantity::kinetic_energy: {
        const auto ke = sim.kinetic_energy();
        r.insert(r.end(), {ke.translational_j, ke.rotational_j, ke.total()});
        break;
      }
      case SeriesQuantity::contacts: {
        const auto c = sim.contact_statistics();
        r.insert(r.end(), {static_cast<double>(c.pair_contacts), static_cast<double>(c.wall_contacts)});
        break;
      }
      case SeriesQuantity::overlap: {
        const auto c = sim.contact_statistics();
        r.insert(r.end(), {c.mean_overlap_over_d, c.max_overlap_over_d});
        break;
      }
      case SeriesQuantity::walls:
        for (std::size_t w = 0; w < sim.walls().size(); ++w) {
          const auto& wall = sim.walls()[w];
          // Compressive force: what the particles push against the wall, along -normal.
          const double f = 0.0 - dot(sim.wall_force(w), dem::wall_normal(wall));  // 0.0 -: no "-0" in the file
          r.insert(r.end(), {wall.position_m, f, f / dem::wall_area(wall, sim.box())});
        }
        break;
      case SeriesQuantity::stress: {
        const auto t = sim.love_weber_stress();
        r.insert(r.end(), {t[0][0], t[1][1], t[2][2], t[0][1], t[0][2], t[1][2]});
        break;
      }
    }
  }
  return r;
}

dem::Simulation build(const SceneConfig& c) {
  return dem::Simulation(c.particles, c.materials, c.walls, c.box, c.config);
}

}  // namespace

std::vector<std::string> scene_series_columns(const SceneConfig& s) {
  std::vector<std::string> h;
  for (auto q : s.output.timeseries) {
    switch (q) {
      case SeriesQuantity::time: h.insert(h.end(), {"step", "time_s"}); break;
      case SeriesQuantity::kinetic_energy:
        h.insert(h.end(), {"kinetic_energy_translational_j", "kinetic_energy_rotational_j", "kinetic_energy_j"});
        break;
      case SeriesQuantity::contacts: h.insert(h.end(), {"pair_contacts", "wall_contacts"}); break;
      case SeriesQuantity::overlap: h.insert(h.end(), {"mean_overlap_over_d", "max_overlap_over_d"}); break;
      case SeriesQuantity::walls:
        for (std::size_t w = 0; w < s.walls.size(); ++w) {
          h.push_back(fmt::format("wall{}_position_m", w));
          h.push_back(fmt::format("wall{}_force_n", w));
          h.push_back(fmt::format("wall{}_pressure_pa", w));
        }
        break;
      case SeriesQuantity::stress:
        h.insert(h.end(), {"sigma_xx_pa", "sigma_yy_pa", "sigma_zz_pa", "sigma_xy_pa", "sigma_xz_pa", "sigma_yz_pa"});
        break;
    }
  }
  return h;
}

struct SceneRun::Impl {
  SceneConfig config;
  std::optional<dem::Simulation> sim;
  std::size_t step = 0, resumed_from = 0, stepped = 0;
  double wall_s = 0.0;
  bool observed_start = false;  // step `resumed_from` sampled (a restored run's was, by the run it resumes)
  std::vector<SceneSample> series;
  std::vector<TrackSample> tracks;

  void observe(SceneObserver* observer) {
    const SceneOutput& out = config.output;
    const dem::Simulation& s = *sim;
    if (out.timeseries_every > 0 && step % out.timeseries_every == 0 &&
        (!out.timeseries.empty() || !out.track.empty())) {
      const SceneSample* row = nullptr;
      if (!out.timeseries.empty()) {
        series.push_back({step, series_values(config, s, step)});
        row = &series.back();
      }
      const std::size_t first = tracks.size();
      const auto& p = s.particles();
      const double t = static_cast<double>(step) * config.config.dt_s;
      for (const std::size_t i : out.track)
        tracks.push_back({step, t, i, p.position_m[i], p.velocity_m_s[i], p.angular_velocity_rad_s[i], p.force_n[i]});
      if (observer != nullptr) observer->sampled(row, std::span<const TrackSample>(tracks).subspan(first));
    }
    if (out.vtk_every > 0 && step % out.vtk_every == 0 && observer != nullptr) observer->snapshot(step, s);
  }
};

SceneRun::SceneRun(SceneConfig config) : impl_(std::make_unique<Impl>()) {
  config = place_particles(std::move(config));
  for (const std::size_t i : config.output.track)
    if (i >= config.particles.size())
      throw std::invalid_argument(fmt::format("tracked particle {} is not in 0 ... {} (the scene has {} particles)", i,
                                              config.particles.size() == 0 ? 0 : config.particles.size() - 1,
                                              config.particles.size()));
  impl_->sim.emplace(build(config));
  impl_->config = std::move(config);
}

SceneRun::~SceneRun() = default;
SceneRun::SceneRun(SceneRun&&) noexcept = default;
SceneRun& SceneRun::operator=(SceneRun&&) noexcept = default;

run::Outcome SceneRun::run(const run::ProgressCallback& progress, const run::StopToken& stop, SceneObserver* observer) {
  Impl& m = *impl_;
  dem::Simulation& sim = *m.sim;
  const std::size_t total = m.config.steps;
  const double dt = m.config.config.dt_s;
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const double wall_before = m.wall_s;
  const std::size_t stepped_before = m.stepped;
  if (!m.observed_start) {
    m.observe(observer);
    m.observed_start = true;
  }
  while (m.step < total && !stop.requested()) {
    sim.step();
    ++m.step;
    ++m.stepped;
    m.observe(observer);
    if (progress && ((m.stepped - stepped_before - 1) & 63) == 0) {
      const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
      const double rate = static_cast<double>(m.stepped - stepped_before) / elapsed;  // steps/s
      progress({static_cast<double>(m.step) / static_cast<double>(total),
                fmt::format("t = {:.4g} / {:.4g} s  {:.3g} steps/s", static_cast<double>(m.step) * dt,
                            static_cast<double>(total) * dt, rate)});
    }
  }
  m.wall_s = wall_before + std::chrono::duration<double>(clock::now() - t0).count();
  return m.step >= total ? run::Outcome::finished : run::Outcome::stopped;
}

SceneCheckpoint SceneRun::checkpoint() const {
  const Impl& m = *impl_;
  const dem::Particles& p = m.sim->particles();
  SceneCheckpoint c;
  c.step = m.step;
  c.radius_m = p.radius_m;
  c.group = p.group;
  c.position_m = p.position_m;
  c.velocity_m_s = p.velocity_m_s;
  c.angular_velocity_rad_s = p.angular_velocity_rad_s;
  c.state = m.sim->dynamic_state();
  return c;
}

void SceneRun::restore(const SceneCheckpoint& c) {
  Impl& m = *impl_;
  const std::size_t n = m.config.particles.size();
  if (c.radius_m.size() != n || c.group.size() != n || c.position_m.size() != n || c.velocity_m_s.size() != n ||
      c.angular_velocity_rad_s.size() != n)
    throw std::invalid_argument(fmt::format("the checkpoint has {} particles (with velocities), the scene {}: not this "
                                            "scene's checkpoint", c.position_m.size(), n));
  if (c.state.wall_position_m.size() != m.config.walls.size() || c.state.wall_velocity_m_s.size() != m.config.walls.size())
    throw std::invalid_argument("the checkpoint's walls do not match the scene's");
  if (c.state.step != c.step)
    throw std::invalid_argument(fmt::format("the checkpoint is at step {}, its state at step {}", c.step, c.state.step));
  if (c.step > m.config.steps)
    throw std::invalid_argument(
        fmt::format("the checkpoint is at step {}, past the run's {} steps", c.step, m.config.steps));
  // The simulation rebuilt from the checkpoint's particles and walls, as the uninterrupted run has
  // them at that step; then its forces, springs and internal order.
  SceneConfig at = m.config;
  dem::Particles& p = at.particles;
  for (std::size_t i = 0; i < n; ++i) {
    if (c.radius_m[i] != p.radius_m[i] || c.group[i] != p.group[i])
      throw std::invalid_argument(fmt::format("particle {} differs in radius or group from the scene's", i + 1));
    p.position_m[i] = c.position_m[i];
    p.velocity_m_s[i] = c.velocity_m_s[i];
    p.angular_velocity_rad_s[i] = c.angular_velocity_rad_s[i];
  }
  for (std::size_t w = 0; w < at.walls.size(); ++w) {
    at.walls[w].position_m = c.state.wall_position_m[w];
    at.walls[w].velocity_m_s = c.state.wall_velocity_m_s[w];
  }
  dem::Simulation sim = build(at);
  sim.restore(c.state);
  m.sim.emplace(std::move(sim));
  m.step = c.step;
  m.resumed_from = c.step;
  m.stepped = 0;
  m.wall_s = 0.0;
  m.observed_start = true;
  m.series.clear();
  m.tracks.clear();
}

SceneResult SceneRun::result() const {
  const Impl& m = *impl_;
  const dem::Simulation& sim = *m.sim;
  SceneResult r;
  r.particles = sim.particles().size();
  r.step = m.step;
  r.steps = m.stepped;
  r.resumed_from_step = m.resumed_from;
  r.simulated_time_s = static_cast<double>(m.step) * m.config.config.dt_s;
  r.wall_time_s = m.wall_s;
  r.particle_steps_per_second = static_cast<double>(r.particles) * static_cast<double>(m.stepped) / m.wall_s;
  r.kinetic_energy = sim.kinetic_energy();
  r.contacts = sim.contact_statistics();
  r.neighbor_builds = sim.neighbor_list().build_count();
  r.series_columns = scene_series_columns(m.config);
  r.series = m.series;
  r.tracks = m.tracks;
  return r;
}

bool SceneRun::finished() const noexcept { return impl_->step >= impl_->config.steps; }
std::size_t SceneRun::step() const noexcept { return impl_->step; }
const SceneConfig& SceneRun::config() const noexcept { return impl_->config; }
const dem::Simulation& SceneRun::simulation() const noexcept { return *impl_->sim; }

}  // namespace poresift::packing
