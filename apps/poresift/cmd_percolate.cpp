// poresift percolate: fines percolating through a frozen bed (percolation::FinesEngine), with the
// trapping statistics of Vyas et al. (Secs. 2.2, 3.x) and snapshots like their Figs. 3, 7, 13.
//
// Output directory (--out, default percolate-out):
//   summary.json              what --json prints
//   timeseries.csv            trapped / passed fractions, mean depth, ... at every sample
//   snapshot_tT.csv           the fines at time T (positions, velocities, depth, status, trapped)
//   depth_tT.csv              the number distribution vs depth at T, with its normal and log-normal fits
//   snapshot_tT.png           the paper's picture: fines as red dots in a side projection, the depth
//                             distribution as a black curve (plots/percolation.py)
//   fines_tT.vtp, bed.vtp     for ParaView; fines.pvd lists the fines_t*.vtp as one time series
//   trapping.png              trapped and passed fractions against time
//   exits.csv                 every fine that reached the floor: entry and exit times
// Interruption: SIGINT and SIGTERM finish the step in progress, write checkpoint.json and
// checkpoint.bin (the engine's whole state and the statistics so far) and exit with 128 + the
// signal; the same command with --resume DIR/checkpoint.json continues bit for bit.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <random>
#include <set>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "plotting.hpp"
#include "poresift/bed/size_distribution.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/vtk.hpp"
#include "poresift/percolation/fines_engine.hpp"
#include "poresift/percolation/statistics.hpp"

namespace poresift::cli {
namespace {

// Bins of the depth distributions: D / 2 (the bed's layers, ~0.8 D apart, make finer bins ragged).
constexpr double kDepthBinOverD = 0.5;

struct PercolateOptions {
  std::string bed;
  std::string format = "auto";
  std::string periodic = "xy";
  double reference_diameter = 0.0;
  double R = 0.0;
  std::size_t fines = 5000;
  double time = 1.5;
  std::uint64_t seed = 1;
  std::string out = "percolate-out";
  bool json = false;
  int threads = 0;
  double layer = 2.0;
  std::string floor = "remove";
  std::string scheme = "synchronized";
  double dt = 5e-6;
  std::string fines_from;
  std::string distribution = "monodisperse";
  double width = 0.0;
  std::string snapshots;
  double sample_interval = 0.005;
  double trap_window = 0.05;
  double trap_displacement = 0.01;
  bool exact = false;
  bool no_limit_force = false;
  bool no_plot = false;
  bool no_vtk = false;
  bool quiet = false;
  std::string resume;
  CLI::Option* R_opt = nullptr;
  CLI::Option* fines_opt = nullptr;
};

std::array<bool, 3> parse_periodic(const std::string& text) {
  if (text == "none") return {false, false, false};
  std::array<bool, 3> p{false, false, false};
  if (text.empty()) throw UsageError("--periodic: empty; allowed: a combination of x, y, z, or none");
  for (char c : text) {
    if (c < 'x' || c > 'z' || p[c - 'x'])
      throw UsageError(fmt::format("--periodic: '{}' is not a set of axes; allowed: a combination of x, y, z, or none", text));
    p[c - 'x'] = true;
  }
  return p;
}

bed::Bed read_bed_file(const std::string& path, const PercolateOptions& o, const char* what) {
  if (!std::filesystem::exists(path)) throw UsageError(fmt::format("{}: no such file '{}'", what, path));
  const auto format = io::parse_bed_format(o.format);
  if (!format) throw UsageError(fmt::format("--format: '{}' is not a format; allowed: auto, csv, dump, data", o.format));
  io::ReadOptions read;
  read.data_periodic = parse_periodic(o.periodic);
  try {
    return io::read_bed(path, *format, read);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
}

// The fines' radii: monodisperse d_f = D / R, or drawn from a distribution about it (by number).
std::vector<double> fine_radii(const PercolateOptions& o, double D) {
  const double d_f = D / o.R;
  if (o.distribution == "monodisperse") return std::vector<double>(o.fines, 0.5 * d_f);
  bed::SizeDistribution dist;
  dist.basis = bed::FractionBasis::number;
  dist.diameter_m = d_f;
  if (o.distribution == "uniform") {
    dist.kind = bed::SizeDistributionKind::uniform;
    dist.half_width = o.width;
  } else if (o.distribution == "normal") {
    dist.kind = bed::SizeDistributionKind::normal;
    dist.sigma_m = o.width * d_f;
  } else {
    dist.kind = bed::SizeDistributionKind::log_normal;
    dist.log_sigma = o.width;
  }
  try {
    std::mt19937_64 rng(o.seed ^ 0x5eedf17e5ULL);
    const bed::BedDiameters drawn = bed::draw_diameters(dist, o.fines, rng);
    std::vector<double> radii(drawn.diameter_m.size());
    for (std::size_t i = 0; i < radii.size(); ++i) radii[i] = 0.5 * drawn.diameter_m[i];
    return radii;
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("--fine-distribution {} --fine-width {}: {}", o.distribution, o.width, e.what()));
  }
}

std::vector<double> parse_times(const std::string& text, double end) {
  std::vector<double> t;
  if (!text.empty()) {
    std::size_t count = 1;
    for (char c : text) count += c == ',' ? 1 : 0;
    t = parse_number_list(text, count, "--snapshots");
    for (double x : t)
      if (!(x > 0.0) || x > end * (1 + 1e-12))
        throw UsageError(fmt::format("--snapshots: {} is not in (0, --time = {}]", x, end));
  } else {
    for (double x : {0.5, 1.0, 1.5})
      if (x < end) t.push_back(x);
  }
  t.push_back(end);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(), [](double a, double b) { return std::abs(a - b) < 1e-12; }), t.end());
  return t;
}

std::string time_tag(double t) { return fmt::format("{:.4f}", t); }

nlohmann::json fit_json(const percolation::DistributionFit& f) {
  return {{"n", f.n}, {"mu", number_or_null(f.mu)}, {"sigma", number_or_null(f.sigma)}, {"ks", number_or_null(f.ks)},
          {"log_likelihood", number_or_null(f.log_likelihood)}};
}

nlohmann::json distribution_json(const percolation::DepthDistribution& d) {
  return {{"time", d.time_s},
          {"present", d.present},
          {"below_surface", d.below_surface},
          {"normal", fit_json(d.normal)},
          {"log_normal", fit_json(d.log_normal)},
          {"preferred", d.preferred}};
}

nlohmann::json optional_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

double normal_pdf(double x, double mu, double s) {
  return std::exp(-0.5 * (x - mu) * (x - mu) / (s * s)) / (s * std::sqrt(2.0 * 3.14159265358979323846));
}

void write_snapshot(const std::filesystem::path& dir, double t, const std::vector<percolation::FineState>& fines,
                    const percolation::PercolationRecorder& rec, const percolation::FinesEngine& engine, bool vtk,
                    const percolation::DepthDistribution& dist) {
  const double D = engine.reference_diameter_m(), top = engine.free_surface_z_m();
  const std::string tag = time_tag(t);
  study::Table table;
  table.columns = {"fine", "x_m", "y_m", "z_m", "radius_m", "vx_m_s", "vy_m_s", "vz_m_s", "depth_over_D", "status",
                   "trapped", "contacts"};
  bed::Bed b;
  b.box = engine.index().box();
  b.reference_diameter_m = D;
  std::vector<double> depth, speed, trapped, status;
  for (std::size_t i = 0; i < fines.size(); ++i) {
    const auto& f = fines[i];
    if (f.status == percolation::FineStatus::passed) continue;
    const double dd = (top - f.position_m.z) / D;
    table.rows.push_back({static_cast<double>(i), f.position_m.x, f.position_m.y, f.position_m.z, f.radius_m,
                          f.velocity_m_s.x, f.velocity_m_s.y, f.velocity_m_s.z, dd,
                          static_cast<double>(static_cast<int>(f.status)), rec.trapped(i) ? 1.0 : 0.0,
                          static_cast<double>(f.contacts)});
    b.add(static_cast<std::int64_t>(i), static_cast<std::int32_t>(f.status), f.position_m, f.radius_m);
    b.velocity.push_back(f.velocity_m_s);
    depth.push_back(dd);
    speed.push_back(norm(f.velocity_m_s));
    trapped.push_back(rec.trapped(i) ? 1.0 : 0.0);
  }
  io::write_csv(dir / fmt::format("snapshot_t{}.csv", tag), table,
                {fmt::format("fines at t = {} s; depth below the free surface z = {:.9g} m in units of D = {:.9g} m; "
                             "floor at z = {:.9g} m; status 0 moving, 1 frozen (a cycle), 3 at rest; trapped by the window "
                             "criterion",
                             t, top, D, engine.floor_z_m())});
  study::Table h;
  h.columns = {"depth_lo_over_D", "depth_mid_over_D", "count", "fraction_per_D", "normal_fit_per_D", "log_normal_fit_per_D"};
  const double n = static_cast<double>(std::max<std::size_t>(dist.present, 1));
  const double below = static_cast<double>(dist.below_surface);
  for (std::size_t k = 0; k < dist.count.size(); ++k) {
    const double lo = dist.bin_lo_over_D[k], mid = lo + 0.5 * dist.bin_over_D;
    double nf = std::nan(""), lf = std::nan("");
    if (dist.normal.sigma > 0.0 && mid > 0.0) nf = below / n * normal_pdf(mid, dist.normal.mu, dist.normal.sigma);
    if (dist.log_normal.sigma > 0.0 && mid > 0.0)
      lf = below / n * normal_pdf(std::log(mid), dist.log_normal.mu, dist.log_normal.sigma) / mid;
    h.rows.push_back({lo, mid, static_cast<double>(dist.count[k]), static_cast<double>(dist.count[k]) / n / dist.bin_over_D, nf, lf});
  }
  io::write_csv(dir / fmt::format("depth_t{}.csv", tag), h,
                {fmt::format("number distribution of the fines present at t = {} s against depth below the free surface "
                             "(units of D); fits (maximum likelihood, on the {} fines below the surface): normal mu {:.6g} "
                             "sigma {:.6g} KS {:.4f}; log-normal mu {:.6g} sigma {:.6g} KS {:.4f}; preferred {}",
                             t, dist.below_surface, dist.normal.mu, dist.normal.sigma, dist.normal.ks, dist.log_normal.mu,
                             dist.log_normal.sigma, dist.log_normal.ks, dist.preferred)});
  if (vtk)
    io::write_spheres_vtp(dir / fmt::format("fines_t{}.vtp", tag), b,
                          {{"depth_over_D", depth}, {"speed", speed}, {"trapped", trapped}});
}

// ---- checkpoints ----

struct Checkpoint {
  std::size_t step = 0;
  std::vector<std::uint8_t> engine;
  percolation::PercolationRecorder::State recorder;
  double wall_s = 0.0;
  std::uint64_t stepping_fine_steps = 0;
};

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void put_vector(std::string& out, const std::vector<T>& v) {
  put(out, static_cast<std::uint64_t>(v.size()));
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
template <class T>
T get(const std::string& in, std::size_t& at) {
  if (at + sizeof(T) > in.size()) throw UsageError("--resume: checkpoint.bin is truncated");
  T v;
  std::memcpy(&v, in.data() + at, sizeof(T));
  at += sizeof(T);
  return v;
}
template <class T>
std::vector<T> get_vector(const std::string& in, std::size_t& at) {
  const auto n = get<std::uint64_t>(in, at);
  if (at + n * sizeof(T) > in.size()) throw UsageError("--resume: checkpoint.bin is truncated");
  std::vector<T> v(n);
  std::memcpy(v.data(), in.data() + at, n * sizeof(T));
  at += n * sizeof(T);
  return v;
}

nlohmann::json run_identity(const PercolateOptions& o, std::size_t n_fines, double R) {
  return {{"bed", std::filesystem::absolute(o.bed).string()},
          {"fines_from", o.fines_from.empty() ? "" : std::filesystem::absolute(o.fines_from).string()},
          {"R", R},
          {"n_fines", n_fines},
          {"seed", o.seed},
          {"dt", o.dt},
          {"layer", o.layer},
          {"floor", o.floor},
          {"scheme", o.scheme},
          {"distribution", o.distribution},
          {"width", o.width},
          {"exact", o.exact},
          {"limit_force", !o.no_limit_force},
          {"sample_interval", o.sample_interval},
          {"trap_window", o.trap_window},
          {"trap_displacement", o.trap_displacement}};
}

void write_checkpoint(const std::filesystem::path& dir, const nlohmann::json& identity, const Checkpoint& c) {
  std::string bin;
  put(bin, std::uint64_t{0x31504b4350534b50ULL});  // "PKSPCKP1"
  put_vector(bin, c.engine);
  put_vector(bin, c.recorder.series);
  put_vector(bin, c.recorder.history);
  put(bin, static_cast<std::uint64_t>(c.recorder.filled));
  io::write_file_atomically(dir / "checkpoint.bin", bin);
  nlohmann::json j{{"poresift_percolate_checkpoint", 1}, {"step", c.step}, {"state", "checkpoint.bin"},
                   {"wall_time", c.wall_s}, {"stepping_fine_steps", c.stepping_fine_steps}, {"run", identity}};
  io::write_file_atomically(dir / "checkpoint.json", j.dump(2) + "\n");
}

Checkpoint read_checkpoint(const std::string& path, const nlohmann::json& identity) {
  const nlohmann::json j = read_checkpoint_json(path);
  if (!j.contains("poresift_percolate_checkpoint") || !j.contains("run") || !j.contains("step"))
    throw UsageError(fmt::format("--resume: '{}' is not a poresift percolate checkpoint", path));
  for (const auto& [key, value] : identity.items()) {
    if (!j["run"].contains(key) || j["run"][key] != value)
      throw UsageError(fmt::format("--resume: the checkpoint was written with {} = {}, this command has {}", key,
                                   j["run"].contains(key) ? j["run"][key].dump() : "nothing", value.dump()));
  }
  const auto bin_path = std::filesystem::path(path).parent_path() / j.value("state", "checkpoint.bin");
  std::ifstream b(bin_path, std::ios::binary);
  if (!b) throw UsageError(fmt::format("--resume: cannot open '{}'", bin_path.string()));
  const std::string bin((std::istreambuf_iterator<char>(b)), {});
  std::size_t at = 0;
  if (get<std::uint64_t>(bin, at) != 0x31504b4350534b50ULL) throw UsageError("--resume: checkpoint.bin is not a checkpoint");
  Checkpoint c;
  c.step = j["step"].get<std::size_t>();
  c.wall_s = j.value("wall_time", 0.0);
  c.stepping_fine_steps = j.value("stepping_fine_steps", std::uint64_t{0});
  c.engine = get_vector<std::uint8_t>(bin, at);
  c.recorder.series = get_vector<percolation::PopulationSample>(bin, at);
  c.recorder.history = get_vector<Vec3>(bin, at);
  c.recorder.filled = get<std::uint64_t>(bin, at);
  return c;
}

// ---- the run ----

int run(PercolateOptions& o) {
  // Validation of what CLI11 cannot check alone.
  static const std::set<std::string> floors{"remove", "reenter", "wall"};
  static const std::set<std::string> schemes{"synchronized", "standard"};
  static const std::set<std::string> distributions{"monodisperse", "uniform", "normal", "log_normal"};
  if (!floors.count(o.floor)) throw UsageError(fmt::format("--floor: '{}'; allowed: remove, reenter, wall", o.floor));
  if (!schemes.count(o.scheme)) throw UsageError(fmt::format("--scheme: '{}'; allowed: synchronized, standard", o.scheme));
  if (!distributions.count(o.distribution))
    throw UsageError(fmt::format("--fine-distribution: '{}'; allowed: monodisperse, uniform, normal, log_normal", o.distribution));
  if (o.distribution != "monodisperse" && !(o.width > 0.0))
    throw UsageError("--fine-width must be > 0 with a --fine-distribution other than monodisperse");
  if (o.fines_from.empty() && o.R_opt->count() == 0) throw UsageError("--R is required (or --fines-from FILE)");
  if (!o.fines_from.empty() && o.fines_opt->count() > 0)
    throw UsageError("--fines and --fines-from exclude each other (the file gives the fines)");

  bed::Bed bed = read_bed_file(o.bed, o, "--bed");
  if (o.reference_diameter > 0.0) bed.reference_diameter_m = o.reference_diameter;
  if (bed.size() == 0) throw UsageError(fmt::format("--bed: '{}' has no spheres", o.bed));
  if (!bed.box.periodic[0] || !bed.box.periodic[1] || bed.box.periodic[2])
    throw UsageError(fmt::format("--bed: '{}' must be periodic in x and y and bounded in z (the paper's bed); it is "
                                 "periodic in '{}' (LAMMPS data files: --periodic)",
                                 o.bed, bed::periodic_axes_name(bed.box.periodic)));
  const double D = bed.reference_diameter();
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < bed.size(); ++i) top = std::max(top, bed.position[i].z + bed.radius[i]);

  percolation::ReleaseLayer layer{top, top + o.layer * D, o.seed};
  std::vector<percolation::Fine> fines;
  double R = o.R;
  if (!o.fines_from.empty()) {
    const bed::Bed fb = read_bed_file(o.fines_from, o, "--fines-from");
    if (fb.size() == 0) throw UsageError(fmt::format("--fines-from: '{}' has no spheres", o.fines_from));
    double sum_d = 0.0;
    for (std::size_t i = 0; i < fb.size(); ++i) {
      percolation::Fine f;
      f.position_m = fb.position[i];
      f.radius_m = fb.radius[i];
      if (!fb.velocity.empty()) f.velocity_m_s = fb.velocity[i];
      fines.push_back(f);
      sum_d += 2.0 * fb.radius[i];
    }
    const double R_file = D / (sum_d / static_cast<double>(fb.size()));
    if (o.R_opt->count() > 0 && std::abs(R_file - o.R) > 1e-6 * o.R)
      throw UsageError(fmt::format("--R {} disagrees with the fines of '{}' (D / mean d_f = {:.9g})", o.R, o.fines_from, R_file));
    R = R_file;
  } else {
    fines = percolation::release_fines(bed.box, layer, fine_radii(o, D));
  }

  percolation::EngineConfig cfg;
  cfg.dt_s = o.dt;
  cfg.scheme = o.scheme == "standard" ? contact::TangentialScheme::standard : contact::TangentialScheme::synchronized;
  cfg.floor_mode = o.floor == "wall" ? percolation::FloorMode::wall
                                     : (o.floor == "reenter" ? percolation::FloorMode::reenter : percolation::FloorMode::remove);
  cfg.release = layer;
  cfg.threads = o.threads;
  cfg.limit_force = !o.no_limit_force;
  if (o.exact) cfg.rest_window_steps = 0;
  std::optional<percolation::FinesEngine> engine_storage;
  try {
    engine_storage.emplace(bed, std::move(fines), cfg);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  percolation::FinesEngine& engine = *engine_storage;
  const std::size_t n = engine.size();

  const auto total_steps = static_cast<std::size_t>(std::llround(o.time / o.dt));
  const auto sample_steps = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(o.sample_interval / o.dt)));
  const std::vector<double> snapshot_times = parse_times(o.snapshots, o.time);
  std::set<std::size_t> snapshot_steps;
  for (double t : snapshot_times) snapshot_steps.insert(static_cast<std::size_t>(std::llround(t / o.dt)));
  percolation::PercolationRecorder recorder(engine, static_cast<double>(sample_steps) * o.dt,
                                            {o.trap_window, o.trap_displacement});
  const nlohmann::json identity = run_identity(o, n, R);

  double previous_wall = 0.0;
  std::uint64_t previous_fine_steps = 0;
  std::size_t start = 0;
  if (!o.resume.empty()) {
    const Checkpoint c = read_checkpoint(o.resume, identity);
    try {
      engine.load_state(c.engine);
      recorder.restore(c.recorder);
    } catch (const std::invalid_argument& e) {
      throw UsageError(fmt::format("--resume: {}", e.what()));
    }
    start = c.step;
    previous_wall = c.wall_s;
    previous_fine_steps = c.stepping_fine_steps;
    if (start > total_steps)
      throw UsageError(fmt::format("--resume: the checkpoint is at t = {} s, past --time {}", static_cast<double>(start) * o.dt, o.time));
  }
  const std::filesystem::path dir = prepare_output_directory(o.out);
  if (start == 0 && !o.no_vtk) io::write_spheres_vtp(dir / "bed.vtp", bed);

  InterruptGuard interrupt;
  ProgressBar bar(o.quiet);
  using clock = std::chrono::steady_clock;
  double stepping_s = 0.0;
  const std::uint64_t fine_steps_at_start = engine.counters().fine_steps;
  std::vector<std::string> written;
  if (start == 0) recorder.sample(0.0, engine.fines());
  std::size_t step = start;
  const auto t_start = clock::now();
  while (step < total_steps && interrupt.signal() == 0) {
    // Up to the next sample (or snapshot) step.
    std::size_t next = std::min(total_steps, (step / sample_steps + 1) * sample_steps);
    const auto snap = snapshot_steps.upper_bound(step);
    if (snap != snapshot_steps.end()) next = std::min(next, *snap);
    const auto t0 = clock::now();
    engine.run(next - step);
    stepping_s += std::chrono::duration<double>(clock::now() - t0).count();
    step = next;
    const std::vector<percolation::FineState> now = engine.fines();
    const double t = static_cast<double>(step) * o.dt;
    if (step % sample_steps == 0 || step == total_steps) recorder.sample(t, now);
    if (snapshot_steps.count(step)) {
      const percolation::DepthDistribution dist = percolation::depth_distribution(now, engine.free_surface_z_m(), D, t, kDepthBinOverD);
      write_snapshot(dir, t, now, recorder, engine, !o.no_vtk, dist);
      if (!o.no_plot) run_plot_script("percolation.py", {"snapshot", dir.string(), time_tag(t), fmt::format("{:g}", R)});
      written.push_back(time_tag(t));
    }
    if (bar.enabled()) {
      // The ETA from the simulated-time rate since this invocation started (the cost per step
      // grows as fines enter the bed and falls as they come to rest, so it is an estimate).
      const double elapsed = std::chrono::duration<double>(clock::now() - t_start).count();
      const double total = static_cast<double>(total_steps);
      const double rate = elapsed > 0 ? static_cast<double>(step - start) / total / elapsed : 0.0;
      const auto& last = recorder.series().back();
      bar.update(static_cast<double>(step) / total, rate,
                 fmt::format("t = {:.4g} / {:.4g} s  trapped {:.3f} passed {:.3f}  {:.3g} fine-steps/s", t, o.time,
                             last.trapped_fraction, last.passed_fraction,
                             stepping_s > 0 ? static_cast<double>(engine.counters().fine_steps - fine_steps_at_start) / stepping_s
                                            : 0.0));
    }
  }
  bar.finish();
  const std::uint64_t stepping_fine_steps = previous_fine_steps + (engine.counters().fine_steps - fine_steps_at_start);
  const double wall = previous_wall + stepping_s;

  if (interrupt.signal() != 0) {
    const int signo = interrupt.signal();
    Checkpoint c;
    c.step = step;
    c.engine = engine.save_state();
    c.recorder = recorder.state();
    c.wall_s = wall;
    c.stepping_fine_steps = stepping_fine_steps;
    write_checkpoint(dir, identity, c);
    std::cerr << fmt::format("poresift percolate: interrupted by signal {} at t = {:.6g} s; checkpoint written to {}; "
                             "continue with the same command and --resume {}\n",
                             signo, static_cast<double>(step) * o.dt, (dir / "checkpoint.json").string(),
                             (dir / "checkpoint.json").string());
    return 128 + signo;
  }

  // The end: time series, exits, summary.
  const std::vector<percolation::FineState> final_state = engine.fines();
  study::Table ts;
  ts.columns = {"time_s", "trapped_fraction", "passed_fraction", "in_bed", "above_surface", "at_rest", "slow",
                "mean_depth_over_D"};
  for (const auto& s : recorder.series())
    ts.rows.push_back({s.time_s, s.trapped_fraction, s.passed_fraction, static_cast<double>(s.in_bed),
                       static_cast<double>(s.above), static_cast<double>(s.at_rest), static_cast<double>(s.slow),
                       s.mean_depth_over_D});
  io::write_csv(dir / "timeseries.csv", ts,
                {fmt::format("poresift percolate: {} fines, R = {:.6g}, bed {}; trapped: entered the bed and moved less "
                             "than {} D over the last {} s; passed: reached the floor; slow: in the bed and slower than 1 mm/s",
                             n, R, o.bed, o.trap_displacement, o.trap_window)});
  study::Table ex;
  ex.columns = {"fine", "radius_m", "entry_time_s", "exit_time_s", "transit_time_s", "passes"};
  for (std::size_t i = 0; i < final_state.size(); ++i) {
    const auto& f = final_state[i];
    if (f.first_exit_step < 0) continue;
    const double entry = f.entry_step >= 0 ? static_cast<double>(f.entry_step) * o.dt : std::nan("");
    const double exit = static_cast<double>(f.first_exit_step) * o.dt;
    ex.rows.push_back({static_cast<double>(i), f.radius_m, entry, exit, exit - entry, static_cast<double>(f.passes)});
  }
  io::write_csv(dir / "exits.csv", ex, {"fines that reached the floor: first entry into the bed and first exit"});
  if (!o.no_plot) run_plot_script("percolation.py", {"timeseries", dir.string()});
  if (!o.no_vtk) {
    // fines.pvd: the snapshots as one time series for ParaView (File > Open fines.pvd), those of
    // an interrupted invocation included.
    std::string pvd = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
    for (double t : snapshot_times) {
      const std::string file = fmt::format("fines_t{}.vtp", time_tag(t));
      if (std::filesystem::exists(dir / file)) pvd += fmt::format("    <DataSet timestep=\"{}\" file=\"{}\"/>\n", t, file);
    }
    pvd += "  </Collection>\n</VTKFile>\n";
    io::write_file_atomically(dir / "fines.pvd", pvd);
  }

  const auto& last = recorder.series().back();
  const percolation::Velocities vel = recorder.velocities(final_state, o.dt);
  const percolation::DepthDistribution dist = percolation::depth_distribution(final_state, engine.free_surface_z_m(), D, o.time, kDepthBinOverD);
  const auto& k = engine.counters();
  const auto& tr = engine.time_step_report();
  const double n_d = static_cast<double>(n);
  nlohmann::json snapshots = nlohmann::json::array();
  for (const auto& tag : written) snapshots.push_back(tag);
  const nlohmann::json summary{
      {"bed", o.bed},
      {"out", o.out},
      {"bed_spheres", bed.size()},
      {"D", D},
      {"free_surface_z", engine.free_surface_z_m()},
      {"floor_z", engine.floor_z_m()},
      {"R", R},
      {"n_fines", n},
      {"time", std::round(static_cast<double>(step) * o.dt * 1e12) / 1e12},
      {"steps", step},
      {"dt", o.dt},
      {"seed", o.seed},
      {"scheme", o.scheme},
      {"floor", o.floor},
      {"threads", o.threads},
      {"trapped_fraction", last.trapped_fraction},
      {"passed_fraction", last.passed_fraction},
      {"mean_depth", number_or_null(last.mean_depth_over_D)},
      {"slow_fraction", static_cast<double>(last.slow) / n_d},
      {"at_rest_fraction", static_cast<double>(last.at_rest) / n_d},
      {"trapping_criterion", {{"window_s", o.trap_window}, {"displacement_over_D", o.trap_displacement}}},
      {"mean_percolation_velocity", optional_json(vel.mean_percolation_velocity_m_s)},
      {"mean_transit_time", optional_json(vel.mean_transit_time_s)},
      {"mean_descent_velocity", optional_json(vel.mean_descent_velocity_m_s)},
      {"depth_distribution", distribution_json(dist)},
      {"fine_steps_per_second", number_or_null(static_cast<double>(stepping_fine_steps) / wall)},
      {"wall_time", wall},
      {"fine_steps", stepping_fine_steps},
      {"engine",
       {{"integrated_steps", k.integrated_steps},
        {"frozen_steps", k.frozen_steps},
        {"contact_steps", k.contact_steps},
        {"pair_evaluations", k.pair_evaluations},
        {"floor_evaluations", k.floor_evaluations},
        {"lookups", k.rescans},
        {"fixed_points", k.fixed_points},
        {"at_rest", k.rested}}},
      {"time_step",
       {{"rayleigh_fraction", tr.rayleigh_fraction},
        {"steps_per_contact_at_1m_s", tr.steps_per_contact_1m_s},
        {"steps_per_contact_at_0.1m_s", tr.steps_per_contact_01m_s}}},
      {"snapshots", snapshots},
      {"resumed_from_step", start},
  };
  io::write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  if (o.json) {
    print_json(summary);
  } else {
    std::cout << fmt::format("poresift percolate {}: {} fines (R = {:.4g}) through {} bed spheres, t = {:.4g} s ({} steps) in {:.3g} s, "
                             "{:.3g} fine-steps/s\n",
                             o.bed, n, R, bed.size(), static_cast<double>(step) * o.dt, step, wall,
                             static_cast<double>(stepping_fine_steps) / wall)
              << fmt::format("  trapped {:.4f}  passed {:.4f}  mean depth {:.4g} D  slow (< 1 mm/s in the bed) {:.4f}\n",
                             last.trapped_fraction, last.passed_fraction, last.mean_depth_over_D,
                             static_cast<double>(last.slow) / n_d)
              << fmt::format("  depth distribution: normal mu {:.4g} sigma {:.4g} (KS {:.3f}), log-normal mu {:.4g} sigma {:.4g} "
                             "(KS {:.3f}): {}\n",
                             dist.normal.mu, dist.normal.sigma, dist.normal.ks, dist.log_normal.mu, dist.log_normal.sigma,
                             dist.log_normal.ks, dist.preferred)
              << fmt::format("  wrote {}/\n", o.out);
  }
  return 0;
}

}  // namespace

Subcommand add_percolate_command(CLI::App& root) {
  auto o = std::make_shared<PercolateOptions>();
  CLI::App* app = root.add_subcommand(
      "percolate",
      "Fines percolating through a frozen bed (a dedicated engine; trajectories of the fixed-step DEM scheme):\n"
      "trapped and passed fractions vs time, depth distributions with normal and log-normal fits, snapshots");
  app->add_option("--bed", o->bed, "Bed file (poresift CSV, LAMMPS dump or data), periodic in x and y, floor below")->required();
  app->add_option("--format", o->format, "Bed file format: auto, csv, dump, data")->default_val("auto");
  app->add_option("--periodic", o->periodic, "Periodic axes of a LAMMPS data file (it does not say)")->default_val("xy");
  app->add_option("--reference-diameter", o->reference_diameter, "The bed's D [m] (default: midpoint of its diameter range)")
      ->check(positive_finite());
  o->R_opt = app->add_option("--R", o->R, "Size ratio R = D/d_f of the fines (the median d_f of a distribution)")
                 ->check(finite_in(1.0, 1e6, true, false));
  o->fines_opt = app->add_option("--fines", o->fines, "Number of fines")->check(CLI::Range(std::size_t{1}, std::size_t{100000000}))->default_val(5000);
  app->add_option("--time", o->time, "Simulated time [s]")->check(positive_finite())->default_val(1.5);
  app->add_option("--seed", o->seed, "Seed of the release positions (and of a size distribution)")->default_val(1);
  app->add_option("--out", o->out, "Output directory")->default_val("percolate-out");
  app->add_option("--layer", o->layer, "Release layer above the free surface, in units of D")->check(positive_finite())->default_val(2.0);
  app->add_option("--floor", o->floor, "At the floor: remove (counted as passed), reenter (released again at the top), wall")
      ->default_val("remove");
  app->add_option("--scheme", o->scheme, "Tangential history: synchronized (Vyas et al. 2025) or standard (LIGGGHTS)")
      ->default_val("synchronized");
  app->add_option("--dt", o->dt, "Time step [s]")->check(positive_finite())->default_val(5e-6);
  app->add_option("--fines-from", o->fines_from, "Take the fines (centres, radii) from this file instead (e.g. a LIGGGHTS dump)");
  app->add_option("--fine-distribution", o->distribution, "Fine sizes: monodisperse, uniform, normal, log_normal (by number)")
      ->default_val("monodisperse");
  app->add_option("--fine-width", o->width, "uniform: half-width w; normal: sigma / d_f; log_normal: sigma of ln d")
      ->check(nonnegative_finite())
      ->default_val(0.0);
  app->add_option("--snapshots", o->snapshots, "Snapshot times [s], comma-separated (default: 0.5, 1, 1.5 below --time, and --time)");
  app->add_option("--sample-interval", o->sample_interval, "Spacing of the statistics samples [s]")->check(positive_finite())->default_val(0.005);
  app->add_option("--trap-window", o->trap_window, "Trapped: moved less than --trap-displacement over this window [s]")
      ->check(positive_finite())
      ->default_val(0.05);
  app->add_option("--trap-displacement", o->trap_displacement, "... in units of D")->check(positive_finite())->default_val(0.01);
  app->add_flag("--exact", o->exact, "Integrate fines at rest for good too (every state exact, slower)");
  app->add_flag("--no-limit-force", o->no_limit_force, "Allow attractive normal forces (LIGGGHTS's default)");
  app->add_flag("--no-plot", o->no_plot, "No PNG figures (no matplotlib run)");
  app->add_flag("--no-vtk", o->no_vtk, "No .vtp files");
  add_long_run_options(app, o->threads, o->resume, o->json, o->quiet);
  return {app, [o] { return run(*o); }};
}

}  // namespace poresift::cli
