#include "poresift/percolation/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "poresift/bed/size_distribution.hpp"

namespace poresift::percolation {
namespace {

// The seed of the fines' size draws: a stream of its own, apart from the release positions'.
constexpr std::uint64_t kSizeSeedSalt = 0x5eedf17e5ULL;

std::vector<double> fine_radii(const PercolationConfig& c, double D) {
  const double d_f = D / c.R;
  if (c.sizes == FineSizes::monodisperse) return std::vector<double>(c.n_fines, 0.5 * d_f);
  bed::SizeDistribution dist;
  dist.basis = bed::FractionBasis::number;
  dist.diameter_m = d_f;
  switch (c.sizes) {
    case FineSizes::uniform:
      dist.kind = bed::SizeDistributionKind::uniform;
      dist.half_width = c.size_width;
      break;
    case FineSizes::normal:
      dist.kind = bed::SizeDistributionKind::normal;
      dist.sigma_m = c.size_width * d_f;
      break;
    default:
      dist.kind = bed::SizeDistributionKind::log_normal;
      dist.log_sigma = c.size_width;
      break;
  }
  std::mt19937_64 rng(c.seed ^ kSizeSeedSalt);
  const bed::BedDiameters drawn = bed::draw_diameters(dist, c.n_fines, rng);
  std::vector<double> radii(drawn.diameter_m.size());
  for (std::size_t i = 0; i < radii.size(); ++i) radii[i] = 0.5 * drawn.diameter_m[i];
  return radii;
}

double bed_top(const bed::Bed& bed) {
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < bed.size(); ++i) top = std::max(top, bed.position[i].z + bed.radius[i]);
  return top;
}

void validate(const bed::Bed& bed, const PercolationConfig& c) {
  check_bed(bed);
  if (!(c.time_s > 0.0) || !std::isfinite(c.time_s)) throw std::invalid_argument("time_s must be positive and finite");
  if (!(c.dt_s > 0.0) || !std::isfinite(c.dt_s)) throw std::invalid_argument("dt_s must be positive and finite");
  if (!(c.sample_interval_s > 0.0)) throw std::invalid_argument("sample_interval_s must be positive");
  if (!(c.release_layer_over_D > 0.0)) throw std::invalid_argument("release_layer_over_D must be positive");
  if (!(c.depth_bin_over_D > 0.0)) throw std::invalid_argument("depth_bin_over_D must be positive");
  for (const auto& [name, m] : {std::pair{"fine_material", &c.fine_material}, std::pair{"bed_material", &c.bed_material}})
    if (const std::string problem = contact::validate_material(*m); !problem.empty())
      throw std::invalid_argument(fmt::format("{}: {}", name, problem));
  if (c.fines.empty()) {
    if (!(c.R >= 1.0) || !std::isfinite(c.R)) throw std::invalid_argument(fmt::format("R = {} must be >= 1", c.R));
    if (c.n_fines == 0) throw std::invalid_argument("n_fines must be positive");
    if (c.sizes != FineSizes::monodisperse && !(c.size_width > 0.0))
      throw std::invalid_argument("size_width must be > 0 for a size distribution other than monodisperse");
  }
}

}  // namespace

void check_bed(const bed::Bed& bed) {
  if (bed.size() == 0) throw std::invalid_argument("the bed has no spheres");
  if (!bed.box.periodic[0] || !bed.box.periodic[1] || bed.box.periodic[2])
    throw std::invalid_argument(fmt::format(
        "the bed must be periodic in x and y and bounded in z (the paper's bed); it is periodic in '{}'",
        bed::periodic_axes_name(bed.box.periodic)));
}

std::vector<Fine> fines_from_bed(const bed::Bed& bed) {
  std::vector<Fine> fines(bed.size());
  for (std::size_t i = 0; i < bed.size(); ++i) {
    fines[i].position_m = bed.position[i];
    fines[i].radius_m = bed.radius[i];
    if (!bed.velocity.empty()) fines[i].velocity_m_s = bed.velocity[i];
  }
  return fines;
}

contact::Material bed_material_from(const contact::Material& fines, std::optional<double> youngs_modulus_pa,
                                    std::optional<double> poisson_ratio) {
  contact::Material bed = fines;
  if (youngs_modulus_pa) bed.youngs_modulus_pa = *youngs_modulus_pa;
  if (poisson_ratio) bed.poisson_ratio = *poisson_ratio;
  return bed;
}

std::vector<double> snapshot_times(const PercolationConfig& config) {
  std::vector<double> t = config.snapshot_times_s;
  if (t.empty()) {
    for (double x : {0.5, 1.0, 1.5})
      if (x < config.time_s) t.push_back(x);
  } else {
    for (double x : t)
      if (!(x > 0.0) || x > config.time_s * (1 + 1e-12))
        throw std::invalid_argument(fmt::format("snapshot time {} is not in (0, time = {}]", x, config.time_s));
  }
  t.push_back(config.time_s);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(), [](double a, double b) { return std::abs(a - b) < 1e-12; }), t.end());
  return t;
}

struct PercolationRun::Impl {
  bed::Bed bed;
  PercolationConfig config;
  std::optional<FinesEngine> engine;
  std::optional<PercolationRecorder> recorder;
  std::size_t total_steps = 0, sample_steps = 1, step = 0, resumed_from = 0;
  std::set<std::size_t> snapshot_steps;
  std::vector<PercolationSnapshot> snapshots;
  double wall_s = 0.0;             // stepping time of earlier parts (a checkpoint's) and of this one
  std::uint64_t fine_steps = 0;    // likewise
};

PercolationRun::PercolationRun(const bed::Bed& bed, PercolationConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  validate(bed, config);
  m.bed = bed;
  const double D = m.bed.reference_diameter();
  const double top = bed_top(m.bed);
  const ReleaseLayer layer{top, top + config.release_layer_over_D * D, config.seed};
  std::vector<Fine> fines;
  if (!config.fines.empty()) {
    double sum_d = 0.0;
    for (const Fine& f : config.fines) sum_d += 2.0 * f.radius_m;
    const double R_given = D / (sum_d / static_cast<double>(config.fines.size()));
    if (config.R > 0.0 && std::abs(R_given - config.R) > 1e-6 * config.R)
      throw std::invalid_argument(
          fmt::format("R = {} disagrees with the fines given (D / mean d_f = {:.9g})", config.R, R_given));
    config.R = R_given;
    fines = config.fines;
  } else {
    fines = release_fines(m.bed.box, layer, fine_radii(config, D));
  }

  EngineConfig engine;
  engine.dt_s = config.dt_s;
  engine.scheme = config.scheme;
  engine.floor_mode = config.floor;
  engine.release = layer;
  engine.threads = config.threads;
  engine.limit_force = config.limit_force;
  engine.fine_material = config.fine_material;
  engine.bed_material = config.bed_material;
  engine.floor_material = config.bed_material;
  if (config.exact) engine.rest_window_steps = 0;
  m.engine.emplace(m.bed, std::move(fines), engine);

  m.total_steps = static_cast<std::size_t>(std::llround(config.time_s / config.dt_s));
  m.sample_steps = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(config.sample_interval_s / config.dt_s)));
  for (double t : snapshot_times(config)) m.snapshot_steps.insert(static_cast<std::size_t>(std::llround(t / config.dt_s)));
  m.recorder.emplace(*m.engine, static_cast<double>(m.sample_steps) * config.dt_s, config.trapping);
  m.recorder->sample(0.0, m.engine->fines());
  m.config = std::move(config);
}

PercolationRun::~PercolationRun() = default;
PercolationRun::PercolationRun(PercolationRun&&) noexcept = default;
PercolationRun& PercolationRun::operator=(PercolationRun&&) noexcept = default;

run::Outcome PercolationRun::run(const run::ProgressCallback& progress, const run::StopToken& stop) {
  Impl& m = *impl_;
  using clock = std::chrono::steady_clock;
  FinesEngine& engine = *m.engine;
  const double D = engine.reference_diameter_m();
  const std::uint64_t fine_steps_at_start = engine.counters().fine_steps;
  const double wall_at_start = m.wall_s;
  const std::uint64_t fine_steps_before = m.fine_steps;
  double stepping_s = 0.0;
  while (m.step < m.total_steps && !stop.requested()) {
    // Up to the next sample or snapshot step.
    std::size_t next = std::min(m.total_steps, (m.step / m.sample_steps + 1) * m.sample_steps);
    const auto snap = m.snapshot_steps.upper_bound(m.step);
    if (snap != m.snapshot_steps.end()) next = std::min(next, *snap);
    const auto t0 = clock::now();
    engine.run(next - m.step);
    stepping_s += std::chrono::duration<double>(clock::now() - t0).count();
    m.step = next;
    m.wall_s = wall_at_start + stepping_s;
    m.fine_steps = fine_steps_before + (engine.counters().fine_steps - fine_steps_at_start);
    const std::vector<FineState> now = engine.fines();
    const double t = static_cast<double>(m.step) * m.config.dt_s;
    if (m.step % m.sample_steps == 0 || m.step == m.total_steps) m.recorder->sample(t, now);
    if (m.snapshot_steps.count(m.step)) {
      PercolationSnapshot s;
      s.time_s = t;
      s.fines = now;
      s.trapped = m.recorder->trapped_flags();
      s.depth = depth_distribution(now, engine.free_surface_z_m(), D, t, m.config.depth_bin_over_D);
      m.snapshots.push_back(std::move(s));
    }
    if (progress) {
      const auto& last = m.recorder->series().back();
      const double rate = stepping_s > 0 ? static_cast<double>(engine.counters().fine_steps - fine_steps_at_start) / stepping_s : 0.0;
      progress({static_cast<double>(m.step) / static_cast<double>(m.total_steps),
                fmt::format("t = {:.4g} / {:.4g} s  trapped {:.3f} passed {:.3f}  {:.3g} fine-steps/s", t, m.config.time_s,
                            last.trapped_fraction, last.passed_fraction, rate)});
    }
  }
  return m.step >= m.total_steps ? run::Outcome::finished : run::Outcome::stopped;
}

PercolationCheckpoint PercolationRun::checkpoint() const {
  const Impl& m = *impl_;
  return {m.step, m.engine->save_state(), m.recorder->state(), m.snapshots, m.wall_s, m.fine_steps};
}

void PercolationRun::restore(const PercolationCheckpoint& c) {
  Impl& m = *impl_;
  if (c.step > m.total_steps)
    throw std::invalid_argument(fmt::format("the checkpoint is at t = {} s, past time = {} s",
                                            static_cast<double>(c.step) * m.config.dt_s, m.config.time_s));
  for (const auto& s : c.snapshots)
    if (s.fines.size() != m.engine->size() || s.trapped.size() != m.engine->size())
      throw std::invalid_argument("the checkpoint's snapshots are of another number of fines");
  m.engine->load_state(c.engine);
  m.recorder->restore(c.recorder);
  m.step = c.step;
  m.resumed_from = c.step;
  m.snapshots = c.snapshots;
  for (auto& s : m.snapshots)
    s.depth = depth_distribution(s.fines, m.engine->free_surface_z_m(), m.engine->reference_diameter_m(), s.time_s,
                                 m.config.depth_bin_over_D);
  m.wall_s = c.wall_time_s;
  m.fine_steps = c.fine_steps;
}

PercolationResult PercolationRun::result() const {
  const Impl& m = *impl_;
  const FinesEngine& engine = *m.engine;
  PercolationResult r;
  r.R = m.config.R;
  r.n_fines = engine.size();
  r.bed_spheres = m.bed.size();
  r.box = engine.index().box();
  r.reference_diameter_m = engine.reference_diameter_m();
  r.free_surface_z_m = engine.free_surface_z_m();
  r.floor_z_m = engine.floor_z_m();
  r.steps = m.step;
  r.time_s = static_cast<double>(m.step) * m.config.dt_s;
  r.series = m.recorder->series();
  r.snapshots = m.snapshots;
  r.fines = engine.fines();
  r.velocities = m.recorder->velocities(r.fines, m.config.dt_s);
  r.depth = depth_distribution(r.fines, r.free_surface_z_m, r.reference_diameter_m, m.config.time_s,
                               m.config.depth_bin_over_D);
  r.counters = engine.counters();
  r.time_step = engine.time_step_report();
  r.resumed_from_step = m.resumed_from;
  r.wall_time_s = m.wall_s;
  r.fine_steps = m.fine_steps;
  return r;
}

bool PercolationRun::finished() const noexcept { return impl_->step >= impl_->total_steps; }
const PercolationConfig& PercolationRun::config() const noexcept { return impl_->config; }
const FinesEngine& PercolationRun::engine() const noexcept { return *impl_->engine; }
const bed::Bed& PercolationRun::bed() const noexcept { return impl_->bed; }

}  // namespace poresift::percolation
