#include "poresift/percolation/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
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

// The ranks' bytes of trivially copyable values, and back.
template <class T>
std::vector<std::uint8_t> as_bytes(std::span<const T> values) {
  static_assert(std::is_trivially_copyable_v<T>);
  std::vector<std::uint8_t> out(values.size_bytes());
  if (!values.empty()) std::memcpy(out.data(), values.data(), out.size());
  return out;
}
template <class T>
std::vector<T> joined(const std::vector<std::vector<std::uint8_t>>& parts) {
  std::vector<T> out;
  for (const auto& p : parts) {
    const std::size_t at = out.size();
    out.resize(at + p.size() / sizeof(T));
    if (!p.empty()) std::memcpy(out.data() + at, p.data(), p.size());
  }
  return out;
}

// What a rank failed with, made every rank's failure: rank 0's message, or the first failing
// rank's, so that no rank waits in a collective for one that has thrown.
void agree_on_failure(run::Collective& ranks, const std::string& error) {
  const std::vector<std::vector<std::uint8_t>> errors = ranks.gather(as_bytes(std::span<const char>(error)));
  if (!ranks.any(!error.empty())) return;
  std::string first = error.empty() ? "another rank failed" : error;
  for (const auto& e : errors)
    if (!e.empty()) {
      first.assign(e.begin(), e.end());
      break;
    }
  throw std::invalid_argument(first);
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
  // Spread over ranks (null: alone): this rank's share [first, first + engine size) of the
  // population; on rank 0 the whole population's states at the last gather, their counters, and
  // at a stop the joined engine state.
  std::shared_ptr<run::Collective> ranks;
  std::size_t population = 0, first = 0;
  std::vector<FineState> all_fines;
  EngineCounters all_counters;
  std::uint64_t all_fine_steps = 0;
  std::vector<std::uint8_t> all_state;

  bool root() const noexcept { return !ranks || ranks->rank() == 0; }
  // Every fine's state now: the engine's alone, or the shares' gathered on rank 0 (empty on the
  // others). Collective when spread.
  std::vector<FineState> gather_fines() {
    if (!ranks) return engine->fines();
    const std::vector<FineState> mine = engine->fines();
    return joined<FineState>(ranks->gather(as_bytes(std::span<const FineState>(mine))));
  }
  // The counters and stepped fine-steps of every share, summed on rank 0; at a stop the shares'
  // engine states, joined. Collective when spread.
  void gather_totals(bool stopped) {
    if (!ranks) return;
    struct Totals {
      EngineCounters counters;
      std::uint64_t fine_steps;
    };
    const Totals mine{engine->counters(), fine_steps};
    const std::vector<Totals> all = joined<Totals>(ranks->gather(as_bytes(std::span<const Totals>(&mine, 1))));
    all_counters = {};
    all_fine_steps = 0;
    for (const Totals& t : all) {
      all_counters += t.counters;
      all_fine_steps += t.fine_steps;
    }
    all_state.clear();
    if (stopped) {
      const std::vector<std::vector<std::uint8_t>> states = ranks->gather(engine->save_state());
      if (root()) all_state = FinesEngine::join_states(states);
    }
  }
};

PercolationRun::PercolationRun(const bed::Bed& bed, PercolationConfig config, std::shared_ptr<run::Collective> ranks)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (ranks && ranks->size() > 1) m.ranks = std::move(ranks);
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
  m.population = fines.size();
  if (m.ranks) {
    // Contiguous shares, as even as they go; each engine is of its share but guards and indexes as
    // the whole population would (EngineConfig::first_fine and the population's radii).
    const auto size = static_cast<std::size_t>(m.ranks->size()), rank = static_cast<std::size_t>(m.ranks->rank());
    if (m.population < size)
      throw std::invalid_argument(fmt::format("{} fines cannot be spread over {} ranks (at least one each)", m.population, size));
    m.first = m.population * rank / size;
    const std::size_t last = m.population * (rank + 1) / size;
    const auto [small, large] = std::minmax_element(fines.begin(), fines.end(),
                                                    [](const Fine& a, const Fine& b) { return a.radius_m < b.radius_m; });
    engine.population_min_radius_m = small->radius_m;
    engine.population_max_radius_m = large->radius_m;
    engine.first_fine = m.first;
    std::vector<Fine> share(fines.begin() + static_cast<std::ptrdiff_t>(m.first), fines.begin() + static_cast<std::ptrdiff_t>(last));
    std::string error;
    try {
      m.engine.emplace(m.bed, std::move(share), engine);
    } catch (const std::invalid_argument& e) {
      error = e.what();
    }
    agree_on_failure(*m.ranks, error);
  } else {
    m.engine.emplace(m.bed, std::move(fines), engine);
  }

  m.total_steps = static_cast<std::size_t>(std::llround(config.time_s / config.dt_s));
  m.sample_steps = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(config.sample_interval_s / config.dt_s)));
  for (double t : snapshot_times(config)) m.snapshot_steps.insert(static_cast<std::size_t>(std::llround(t / config.dt_s)));
  // The recorder is rank 0's alone (its window of positions is of the whole population).
  const FinesEngine& e = *m.engine;
  m.all_fines = m.gather_fines();
  if (m.root()) {
    m.recorder.emplace(m.population, e.index().box(), e.reference_diameter_m(), e.free_surface_z_m(), e.floor_z_m(),
                       static_cast<double>(m.sample_steps) * config.dt_s, config.trapping);
    m.recorder->sample(0.0, m.all_fines);
  }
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
  const auto stopping = [&] { return m.ranks ? m.ranks->any(stop.requested()) : stop.requested(); };
  while (m.step < m.total_steps && !stopping()) {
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
    m.all_fines = m.gather_fines();
    if (!m.root()) {
      if (progress) progress({static_cast<double>(m.step) / static_cast<double>(m.total_steps), "a share of the fines"});
      continue;
    }
    const std::vector<FineState>& now = m.all_fines;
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
      // This rank's speed (each of N ranks steps about 1/N of the fines).
      const double rate = stepping_s > 0 ? static_cast<double>(engine.counters().fine_steps - fine_steps_at_start) / stepping_s : 0.0;
      progress({static_cast<double>(m.step) / static_cast<double>(m.total_steps),
                fmt::format("t = {:.4g} / {:.4g} s  trapped {:.3f} passed {:.3f}  {:.3g} fine-steps/s", t, m.config.time_s,
                            last.trapped_fraction, last.passed_fraction, rate)});
    }
  }
  const bool finished = m.step >= m.total_steps;
  m.gather_totals(!finished);
  return finished ? run::Outcome::finished : run::Outcome::stopped;
}

PercolationCheckpoint PercolationRun::checkpoint() const {
  const Impl& m = *impl_;
  if (!m.ranks) return {m.step, m.engine->save_state(), m.recorder->state(), m.snapshots, m.wall_s, m.fine_steps};
  if (!m.root() || m.all_state.empty())
    throw std::logic_error("a percolation run spread over ranks has its checkpoint on rank 0, once run() has stopped");
  return {m.step, m.all_state, m.recorder->state(), m.snapshots, m.wall_s, m.all_fine_steps};
}

void PercolationRun::restore(const PercolationCheckpoint& c) {
  Impl& m = *impl_;
  if (c.step > m.total_steps)
    throw std::invalid_argument(fmt::format("the checkpoint is at t = {} s, past time = {} s",
                                            static_cast<double>(c.step) * m.config.dt_s, m.config.time_s));
  for (const auto& s : c.snapshots)
    if (s.fines.size() != m.population || s.trapped.size() != m.population)
      throw std::invalid_argument("the checkpoint's snapshots are of another number of fines");
  if (m.ranks) {
    std::string error;
    try {
      m.engine->load_state(FinesEngine::share_of_state(c.engine, m.first, m.engine->size()));
    } catch (const std::invalid_argument& e) {
      error = e.what();
    }
    agree_on_failure(*m.ranks, error);
  } else {
    m.engine->load_state(c.engine);
  }
  if (m.recorder) m.recorder->restore(c.recorder);
  m.step = c.step;
  m.resumed_from = c.step;
  m.snapshots = c.snapshots;
  m.all_fines = m.gather_fines();
  for (auto& s : m.snapshots)
    s.depth = depth_distribution(s.fines, m.engine->free_surface_z_m(), m.engine->reference_diameter_m(), s.time_s,
                                 m.config.depth_bin_over_D);
  m.wall_s = c.wall_time_s;
  // Spread: the stepped fine-steps so far are rank 0's to carry, as the counters are its share's.
  m.fine_steps = m.root() ? c.fine_steps : 0;
}

PercolationResult PercolationRun::result() const {
  const Impl& m = *impl_;
  const FinesEngine& engine = *m.engine;
  PercolationResult r;
  r.R = m.config.R;
  r.n_fines = m.population;
  r.ranks = m.ranks ? m.ranks->size() : 1;
  r.bed_spheres = m.bed.size();
  r.box = engine.index().box();
  r.reference_diameter_m = engine.reference_diameter_m();
  r.free_surface_z_m = engine.free_surface_z_m();
  r.floor_z_m = engine.floor_z_m();
  r.steps = m.step;
  r.time_s = static_cast<double>(m.step) * m.config.dt_s;
  if (m.recorder) r.series = m.recorder->series();
  r.snapshots = m.snapshots;
  r.fines = m.ranks ? m.all_fines : engine.fines();
  if (m.recorder) r.velocities = m.recorder->velocities(r.fines, m.config.dt_s);
  r.depth = depth_distribution(r.fines, r.free_surface_z_m, r.reference_diameter_m, m.config.time_s,
                               m.config.depth_bin_over_D);
  r.counters = m.ranks ? m.all_counters : engine.counters();
  r.time_step = engine.time_step_report();
  r.resumed_from_step = m.resumed_from;
  r.wall_time_s = m.wall_s;
  r.fine_steps = m.ranks ? m.all_fine_steps : m.fine_steps;
  return r;
}

bool PercolationRun::finished() const noexcept { return impl_->step >= impl_->total_steps; }
const PercolationConfig& PercolationRun::config() const noexcept { return impl_->config; }
std::size_t PercolationRun::n_fines() const noexcept { return impl_->population; }
int PercolationRun::rank() const noexcept { return impl_->ranks ? impl_->ranks->rank() : 0; }
int PercolationRun::ranks() const noexcept { return impl_->ranks ? impl_->ranks->size() : 1; }
const FinesEngine& PercolationRun::engine() const noexcept { return *impl_->engine; }
const bed::Bed& PercolationRun::bed() const noexcept { return impl_->bed; }

}  // namespace poresift::percolation
