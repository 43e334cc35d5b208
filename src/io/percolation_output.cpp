#include "poresift/io/percolation_output.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "json_support.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/vtk.hpp"
#include "poresift/study/table.hpp"

namespace poresift::io {
namespace {

using percolation::PercolationResult;
using percolation::PercolationSnapshot;

using detail::number_or_null;
nlohmann::json optional_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

double normal_pdf(double x, double mu, double s) {
  return std::exp(-0.5 * (x - mu) * (x - mu) / (s * s)) / (s * std::sqrt(2.0 * 3.14159265358979323846));
}

const char* floor_name(percolation::FloorMode f) {
  switch (f) {
    case percolation::FloorMode::wall: return "wall";
    case percolation::FloorMode::reenter: return "reenter";
    default: return "remove";
  }
}
const char* scheme_name(contact::TangentialScheme s) {
  return s == contact::TangentialScheme::standard ? "standard" : "synchronized";
}
const char* sizes_name(percolation::FineSizes s) {
  switch (s) {
    case percolation::FineSizes::uniform: return "uniform";
    case percolation::FineSizes::normal: return "normal";
    case percolation::FineSizes::log_normal: return "log_normal";
    default: return "monodisperse";
  }
}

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

// E, nu, e, mu, rho, mu_r of one side (E may be +inf, a rigid bed: null).
nlohmann::json material_json(const contact::Material& m) {
  return {{"youngs_modulus", number_or_null(m.youngs_modulus_pa)},
          {"poisson_ratio", m.poisson_ratio},
          {"restitution", m.restitution},
          {"friction", m.friction},
          {"density", m.density_kg_m3},
          {"rolling_friction", m.rolling_friction}};
}
// Both sides' materials (the floor is of the bed's), for summary.json and a checkpoint's identity.
nlohmann::json materials_json(const percolation::PercolationConfig& c) {
  return {{"fines", material_json(c.fine_material)}, {"bed", material_json(c.bed_material)}};
}

// What makes two runs the same run: a checkpoint of one is refused by another that differs here.
nlohmann::json run_identity(const percolation::PercolationRun& run) {
  const auto& c = run.config();
  return {{"bed", std::filesystem::absolute(c.bed_source).string()},
          {"fines_from", c.fines_source.empty() ? "" : std::filesystem::absolute(c.fines_source).string()},
          {"R", c.R},
          {"n_fines", run.n_fines()},
          {"seed", c.seed},
          {"dt", c.dt_s},
          {"layer", c.release_layer_over_D},
          {"floor", floor_name(c.floor)},
          {"scheme", scheme_name(c.scheme)},
          {"distribution", sizes_name(c.sizes)},
          {"width", c.size_width},
          {"exact", c.exact},
          {"limit_force", c.limit_force},
          {"sample_interval", c.sample_interval_s},
          {"trap_window", c.trapping.window_s},
          {"trap_displacement", c.trapping.displacement_over_D},
          {"materials", materials_json(c)}};
}

// Keys added to the identity after checkpoints were first written, with the value every run had
// before: a checkpoint without the key is of that run (one material, the paper's, on both sides).
nlohmann::json identity_before_the_key(std::string_view key) {
  if (key == "materials") {
    percolation::PercolationConfig one_material;
    return materials_json(one_material);
  }
  return nullptr;
}

// ---- checkpoint.bin: plain values and vectors of trivially copyable records ----
constexpr std::uint64_t kMagicV1 = 0x31504b4350534b50ULL;  // "PKSPCKP1": no snapshots
constexpr std::uint64_t kMagicV2 = 0x32504b4350534b50ULL;  // "PKSPCKP2": the snapshots so far

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void put_vector(std::string& out, const std::vector<T>& v) {
  put(out, static_cast<std::uint64_t>(v.size()));
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

class BinReader {
 public:
  BinReader(std::string bytes, std::filesystem::path path) : in_(std::move(bytes)), path_(std::move(path)) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, in_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto n = get<std::uint64_t>();
    if (n > (in_.size() - at_) / sizeof(T)) truncated();
    std::vector<T> v(n);
    std::memcpy(v.data(), in_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
    return v;
  }

 private:
  void need(std::size_t n) {
    if (at_ + n > in_.size()) truncated();
  }
  [[noreturn]] void truncated() { throw InputError(path_, 0, "the checkpoint is truncated"); }
  std::string in_;
  std::filesystem::path path_;
  std::size_t at_ = 0;
};

}  // namespace

std::string time_tag(double t) { return fmt::format("{:.4f}", t); }

void write_percolation_snapshot(const std::filesystem::path& dir, const PercolationResult& r,
                                const PercolationSnapshot& snapshot, bool vtk) {
  const double D = r.reference_diameter_m, top = r.free_surface_z_m, t = snapshot.time_s;
  const auto& dist = snapshot.depth;
  const std::string tag = time_tag(t);
  study::Table table;
  table.columns = {"fine", "x_m", "y_m", "z_m", "radius_m", "vx_m_s", "vy_m_s", "vz_m_s", "depth_over_D", "status",
                   "trapped", "contacts"};
  bed::Bed b;
  b.box = r.box;
  b.reference_diameter_m = D;
  std::vector<double> depth, speed, trapped;
  for (std::size_t i = 0; i < snapshot.fines.size(); ++i) {
    const auto& f = snapshot.fines[i];
    if (f.status == percolation::FineStatus::passed) continue;
    const double dd = (top - f.position_m.z) / D;
    const double is_trapped = snapshot.trapped[i] != 0 ? 1.0 : 0.0;
    table.rows.push_back({static_cast<double>(i), f.position_m.x, f.position_m.y, f.position_m.z, f.radius_m,
                          f.velocity_m_s.x, f.velocity_m_s.y, f.velocity_m_s.z, dd,
                          static_cast<double>(static_cast<int>(f.status)), is_trapped, static_cast<double>(f.contacts)});
    b.add(static_cast<std::int64_t>(i), static_cast<std::int32_t>(f.status), f.position_m, f.radius_m);
    b.velocity.push_back(f.velocity_m_s);
    depth.push_back(dd);
    speed.push_back(norm(f.velocity_m_s));
    trapped.push_back(is_trapped);
  }
  write_csv(dir / fmt::format("snapshot_t{}.csv", tag), table,
            {fmt::format("fines at t = {} s; depth below the free surface z = {:.9g} m in units of D = {:.9g} m; "
                         "floor at z = {:.9g} m; status 0 moving, 1 frozen (a cycle), 3 at rest; trapped by the window "
                         "criterion",
                         t, top, D, r.floor_z_m)});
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
  write_csv(dir / fmt::format("depth_t{}.csv", tag), h,
            {fmt::format("number distribution of the fines present at t = {} s against depth below the free surface "
                         "(units of D); fits (maximum likelihood, on the {} fines below the surface): normal mu {:.6g} "
                         "sigma {:.6g} KS {:.4f}; log-normal mu {:.6g} sigma {:.6g} KS {:.4f}; preferred {}",
                         t, dist.below_surface, dist.normal.mu, dist.normal.sigma, dist.normal.ks, dist.log_normal.mu,
                         dist.log_normal.sigma, dist.log_normal.ks, dist.preferred)});
  if (vtk)
    write_spheres_vtp(dir / fmt::format("fines_t{}.vtp", tag), b, {{"depth_over_D", depth}, {"speed", speed}, {"trapped", trapped}});
}

std::string percolation_summary_json(const percolation::PercolationConfig& c, const PercolationResult& r,
                                     std::string_view out_label, int indent) {
  const auto& last = r.series.back();
  const auto& k = r.counters;
  const auto& tr = r.time_step;
  const double n_d = static_cast<double>(r.n_fines);
  nlohmann::json snapshots = nlohmann::json::array();
  for (const auto& s : r.snapshots) snapshots.push_back(time_tag(s.time_s));
  const nlohmann::json summary{
      {"bed", c.bed_source},
      {"out", out_label},
      {"bed_spheres", r.bed_spheres},
      {"D", r.reference_diameter_m},
      {"free_surface_z", r.free_surface_z_m},
      {"floor_z", r.floor_z_m},
      {"R", r.R},
      {"n_fines", r.n_fines},
      {"time", std::round(r.time_s * 1e12) / 1e12},
      {"steps", r.steps},
      {"dt", c.dt_s},
      {"seed", c.seed},
      {"scheme", scheme_name(c.scheme)},
      {"floor", floor_name(c.floor)},
      {"threads", c.threads},
      {"ranks", r.ranks},
      {"materials", materials_json(c)},
      {"trapped_fraction", last.trapped_fraction},
      {"passed_fraction", last.passed_fraction},
      {"mean_depth", number_or_null(last.mean_depth_over_D)},
      {"slow_fraction", static_cast<double>(last.slow) / n_d},
      {"at_rest_fraction", static_cast<double>(last.at_rest) / n_d},
      {"trapping_criterion", {{"window_s", c.trapping.window_s}, {"displacement_over_D", c.trapping.displacement_over_D}}},
      {"mean_percolation_velocity", optional_json(r.velocities.mean_percolation_velocity_m_s)},
      {"mean_transit_time", optional_json(r.velocities.mean_transit_time_s)},
      {"mean_descent_velocity", optional_json(r.velocities.mean_descent_velocity_m_s)},
      {"depth_distribution", distribution_json(r.depth)},
      {"fine_steps_per_second", number_or_null(static_cast<double>(r.fine_steps) / r.wall_time_s)},
      {"wall_time", r.wall_time_s},
      {"fine_steps", r.fine_steps},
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
      {"resumed_from_step", r.resumed_from_step},
  };
  return summary.dump(indent);
}

void write_percolation_outputs(const std::filesystem::path& dir, const percolation::PercolationRun& run,
                               const PercolationOutputOptions& options) {
  const PercolationResult r = run.result();
  const auto& c = run.config();
  if (options.vtk) write_spheres_vtp(dir / "bed.vtp", run.bed());
  for (const auto& s : r.snapshots) write_percolation_snapshot(dir, r, s, options.vtk);
  study::Table ts;
  ts.columns = {"time_s", "trapped_fraction", "passed_fraction", "in_bed", "above_surface", "at_rest", "slow",
                "mean_depth_over_D"};
  for (const auto& s : r.series)
    ts.rows.push_back({s.time_s, s.trapped_fraction, s.passed_fraction, static_cast<double>(s.in_bed),
                       static_cast<double>(s.above), static_cast<double>(s.at_rest), static_cast<double>(s.slow),
                       s.mean_depth_over_D});
  write_csv(dir / "timeseries.csv", ts,
            {fmt::format("poresift percolate: {} fines, R = {:.6g}, bed {}; trapped: entered the bed and moved less "
                         "than {} D over the last {} s; passed: reached the floor; slow: in the bed and slower than 1 mm/s",
                         r.n_fines, r.R, c.bed_source, c.trapping.displacement_over_D, c.trapping.window_s)});
  study::Table ex;
  ex.columns = {"fine", "radius_m", "entry_time_s", "exit_time_s", "transit_time_s", "passes"};
  for (std::size_t i = 0; i < r.fines.size(); ++i) {
    const auto& f = r.fines[i];
    if (f.first_exit_step < 0) continue;
    const double entry = f.entry_step >= 0 ? static_cast<double>(f.entry_step) * c.dt_s : std::nan("");
    const double exit = static_cast<double>(f.first_exit_step) * c.dt_s;
    ex.rows.push_back({static_cast<double>(i), f.radius_m, entry, exit, exit - entry, static_cast<double>(f.passes)});
  }
  write_csv(dir / "exits.csv", ex, {"fines that reached the floor: first entry into the bed and first exit"});
  if (options.vtk) {
    // fines.pvd: the snapshots as one time series for ParaView (File > Open fines.pvd).
    std::string pvd = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
    // The times as the config names them (0.06, not the 0.060000000000000005 of 12000 x 5e-6 s).
    const std::vector<double> times = percolation::snapshot_times(c);
    for (std::size_t k = 0; k < r.snapshots.size() && k < times.size(); ++k)
      pvd += fmt::format("    <DataSet timestep=\"{}\" file=\"fines_t{}.vtp\"/>\n", times[k], time_tag(times[k]));
    pvd += "  </Collection>\n</VTKFile>\n";
    write_file_atomically(dir / "fines.pvd", pvd);
  }
  write_file_atomically(dir / "summary.json", percolation_summary_json(c, r, options.out_label, 2) + "\n");
}

void write_percolation_stopped(const std::filesystem::path& dir, const percolation::PercolationRun& run, bool vtk) {
  write_percolation_checkpoint(dir, run);
  const PercolationResult r = run.result();
  for (const auto& s : r.snapshots) write_percolation_snapshot(dir, r, s, vtk);
}

std::string percolation_summary_text(const PercolationResult& r, std::string_view bed_label, std::string_view out_label) {
  const auto& last = r.series.back();
  const auto& dist = r.depth;
  return fmt::format("poresift percolate {}: {} fines (R = {:.4g}) through {} bed spheres, t = {:.4g} s ({} steps) in {:.3g} s, "
                     "{:.3g} fine-steps/s{}\n",
                     bed_label, r.n_fines, r.R, r.bed_spheres, r.time_s, r.steps, r.wall_time_s,
                     static_cast<double>(r.fine_steps) / r.wall_time_s,
                     r.ranks > 1 ? fmt::format(" on {} ranks", r.ranks) : std::string()) +
         fmt::format("  trapped {:.4f}  passed {:.4f}  mean depth {:.4g} D  slow (< 1 mm/s in the bed) {:.4f}\n",
                     last.trapped_fraction, last.passed_fraction, last.mean_depth_over_D,
                     static_cast<double>(last.slow) / static_cast<double>(r.n_fines)) +
         fmt::format("  depth distribution: normal mu {:.4g} sigma {:.4g} (KS {:.3f}), log-normal mu {:.4g} sigma {:.4g} "
                     "(KS {:.3f}): {}\n",
                     dist.normal.mu, dist.normal.sigma, dist.normal.ks, dist.log_normal.mu, dist.log_normal.sigma,
                     dist.log_normal.ks, dist.preferred) +
         fmt::format("  wrote {}/\n", out_label);
}

void write_percolation_checkpoint(const std::filesystem::path& dir, const percolation::PercolationRun& run) {
  const percolation::PercolationCheckpoint c = run.checkpoint();
  std::string bin;
  put(bin, kMagicV2);
  put_vector(bin, c.engine);
  put_vector(bin, c.recorder.series);
  put_vector(bin, c.recorder.history);
  put(bin, static_cast<std::uint64_t>(c.recorder.filled));
  put(bin, static_cast<std::uint64_t>(c.snapshots.size()));
  for (const auto& s : c.snapshots) {
    put(bin, s.time_s);
    put_vector(bin, s.fines);
    put_vector(bin, s.trapped);
  }
  write_file_atomically(dir / "checkpoint.bin", bin);
  const nlohmann::json j{{"poresift_percolate_checkpoint", 2}, {"step", c.step}, {"state", "checkpoint.bin"},
                         {"wall_time", c.wall_time_s}, {"stepping_fine_steps", c.fine_steps}, {"run", run_identity(run)}};
  write_file_atomically(dir / "checkpoint.json", j.dump(2) + "\n");
}

percolation::PercolationCheckpoint read_percolation_checkpoint(const std::filesystem::path& path,
                                                               const percolation::PercolationRun& run) {
  const nlohmann::json j = detail::read_json_file(path);
  if (!j.is_object() || !j.contains("poresift_percolate_checkpoint") || !j.contains("run") || !j.contains("step"))
    throw InputError(path, 0, "not a poresift percolate checkpoint");
  const nlohmann::json identity = run_identity(run);
  for (const auto& [key, value] : identity.items()) {
    if (!j["run"].contains(key) && identity_before_the_key(key) == value) continue;
    if (!j["run"].contains(key) || j["run"][key] != value)
      throw InputError(path, 0,
                       fmt::format("the checkpoint was written with {} = {}, this run has {}", key,
                                   j["run"].contains(key) ? j["run"][key].dump() : "nothing", value.dump()));
  }
  const auto bin_path = path.parent_path() / j.value("state", "checkpoint.bin");
  std::ifstream b(bin_path, std::ios::binary);
  if (!b) throw InputError(bin_path, 0, "cannot open the checkpoint's state");
  BinReader in(std::string((std::istreambuf_iterator<char>(b)), {}), bin_path);
  const auto magic = in.get<std::uint64_t>();
  if (magic != kMagicV1 && magic != kMagicV2) throw InputError(bin_path, 0, "not a poresift percolate checkpoint state");
  percolation::PercolationCheckpoint c;
  try {
    c.step = j.at("step").get<std::size_t>();
    c.wall_time_s = j.value("wall_time", 0.0);
    c.fine_steps = j.value("stepping_fine_steps", std::uint64_t{0});
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, 0, fmt::format("a key has the wrong type ({})", e.what()));
  }
  c.engine = in.get_vector<std::uint8_t>();
  c.recorder.series = in.get_vector<percolation::PopulationSample>();
  c.recorder.history = in.get_vector<Vec3>();
  c.recorder.filled = in.get<std::uint64_t>();
  if (magic == kMagicV2) {
    const auto n = in.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < n; ++k) {
      PercolationSnapshot s;
      s.time_s = in.get<double>();
      s.fines = in.get_vector<percolation::FineState>();
      s.trapped = in.get_vector<std::uint8_t>();
      c.snapshots.push_back(std::move(s));
    }
  }
  return c;
}

}  // namespace poresift::io
