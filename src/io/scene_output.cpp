#include "poresift/io/scene_output.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "json_support.hpp"
#include "poresift/io/bed_csv.hpp"
#include "poresift/io/dem_state.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/scene_toml.hpp"
#include "poresift/io/vtk.hpp"

namespace poresift::io {

SceneFiles::SceneFiles(const std::filesystem::path& dir, const packing::SceneRun& run, bool resume) : dir_(dir) {
  const packing::SceneConfig& s = run.config();
  if (s.output.timeseries_every == 0) return;
  const std::string scene = s.source.string();
  if (!s.output.timeseries.empty()) {
    const auto path = dir / "timeseries.csv";
    series_ = std::make_unique<CsvAppender>(path, packing::scene_series_columns(s),
                                            std::vector<std::string>{"poresift dem timeseries of " + scene},
                                            resume && std::filesystem::exists(path));
  }
  if (!s.output.track.empty()) {
    const auto path = dir / "tracks.csv";
    tracks_ = std::make_unique<CsvAppender>(
        path,
        std::vector<std::string>{"step", "time_s", "particle", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s",
                                 "wx_rad_s", "wy_rad_s", "wz_rad_s", "fx_n", "fy_n", "fz_n"},
        std::vector<std::string>{"poresift dem particle tracks of " + scene + " (SI units; particle = 0-based index)"},
        resume && std::filesystem::exists(path));
  }
}

void SceneFiles::sampled(const packing::SceneSample* row, std::span<const packing::TrackSample> tracks) {
  if (series_ && row != nullptr) series_->write(row->values);
  if (!tracks_) return;
  for (const auto& t : tracks) {
    const Vec3 &x = t.position_m, &v = t.velocity_m_s, &w = t.angular_velocity_rad_s, &f = t.force_n;
    tracks_->write({static_cast<double>(t.step), t.time_s, static_cast<double>(t.particle), x.x, x.y, x.z, v.x, v.y, v.z,
                    w.x, w.y, w.z, f.x, f.y, f.z});
  }
}

void SceneFiles::snapshot(std::size_t step, const dem::Simulation& simulation) {
  write_scene_snapshot(dir_ / fmt::format("snapshot_{:06d}.vtp", step), simulation);
}

void SceneFiles::close() {
  if (series_) series_->close();
  if (tracks_) tracks_->close();
}

void write_scene_snapshot(const std::filesystem::path& path, const dem::Simulation& sim) {
  const auto& p = sim.particles();
  std::vector<double> group(p.size()), force(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    group[i] = static_cast<double>(p.group[i]);
    force[i] = norm(p.force_n[i]);
  }
  write_spheres_vtp(path, particles_as_bed(p, sim.box()), {{"group", group}, {"force_magnitude", force}});
}

std::string scene_summary_json(const packing::SceneRun& run, const packing::SceneResult& r, std::string_view out_label,
                               int indent) {
  const nlohmann::json j{
      {"scene", run.config().source.string()},
      {"out", std::string(out_label)},
      {"particles", r.particles},
      {"steps", r.steps},
      {"step", r.step},
      {"simulated_time", r.simulated_time_s},
      {"wall_time", r.wall_time_s},
      {"particle_steps_per_second", detail::number_or_null(r.particle_steps_per_second)},
      {"kinetic_energy", r.kinetic_energy.total()},
      {"contacts", r.contacts.pair_contacts},
      {"wall_contacts", r.contacts.wall_contacts},
      {"mean_overlap", r.contacts.mean_overlap_over_d},
      {"max_overlap", r.contacts.max_overlap_over_d},
      {"neighbor_builds", r.neighbor_builds},
      {"resumed_from_step", r.resumed_from_step},
  };
  return j.dump(indent);
}

void write_scene_outputs(const std::filesystem::path& dir, const packing::SceneRun& run, std::string_view out_label) {
  const dem::Simulation& sim = run.simulation();
  write_bed_csv(dir / "final.csv", particles_as_bed(sim.particles(), sim.box()));
  write_file_atomically(dir / "summary.json", scene_summary_json(run, run.result(), out_label, 2) + "\n");
}

void write_scene_checkpoint(const std::filesystem::path& dir, const packing::SceneRun& run) {
  const dem::Simulation& sim = run.simulation();
  write_bed_csv(dir / "checkpoint.csv", particles_as_bed(sim.particles(), sim.box()));
  write_dem_state(dir / "checkpoint_state.csv", sim.dynamic_state());
  nlohmann::json walls = nlohmann::json::array();
  for (const auto& w : sim.walls()) walls.push_back({{"position", w.position_m}, {"velocity", w.velocity_m_s}});
  const nlohmann::json j{{"poresift_dem_checkpoint", 1},
                         {"scene", std::filesystem::absolute(run.config().source).string()},
                         {"step", run.step()},
                         {"time", static_cast<double>(run.step()) * sim.config().dt_s},
                         {"particles", "checkpoint.csv"},
                         {"walls", walls},
                         {"state", "checkpoint_state.csv"}};
  write_file_atomically(dir / "checkpoint.json", j.dump(2) + "\n");
}

packing::SceneCheckpoint read_scene_checkpoint(const std::filesystem::path& path, const packing::SceneRun& run) {
  const nlohmann::json j = detail::read_json_file(path);
  if (!j.is_object() || !j.contains("poresift_dem_checkpoint") || !j.contains("step") || !j.contains("particles") ||
      !j.contains("walls"))
    throw InputError(path, 0, "not a poresift dem checkpoint (keys missing)");
  if (!j.contains("state")) throw InputError(path, 0, "names no state file (written by an older poresift?)");
  const packing::SceneConfig& scene = run.config();
  packing::SceneCheckpoint c;
  std::filesystem::path bed_path, state_path;
  try {
    c.step = j.at("step").get<std::size_t>();
    bed_path = path.parent_path() / j.at("particles").get<std::string>();
    state_path = path.parent_path() / j.at("state").get<std::string>();
    if (!j.at("walls").is_array() || j.at("walls").size() != scene.walls.size())
      throw InputError(path, 0, fmt::format("has {} walls, the scene {}: not this scene's checkpoint", j.at("walls").size(),
                                                 scene.walls.size()));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, 0, fmt::format("malformed ({})", e.what()));
  }
  const bed::Bed bed = read_bed_csv(bed_path);
  const std::size_t n = scene.particles.size();
  if (bed.size() != n || bed.velocity.size() != n || bed.angular_velocity.size() != n)
    throw InputError(bed_path, 0,
                     fmt::format("has {} particles (with velocities), the scene {}: not this scene's checkpoint", bed.size(), n));
  c.radius_m = bed.radius;
  c.position_m = bed.position;
  c.velocity_m_s = bed.velocity;
  c.angular_velocity_rad_s = bed.angular_velocity;
  c.group.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // particles_as_bed writes type = group + 1.
    if (bed.type[i] < 1 || bed.radius[i] != scene.particles.radius_m[i] ||
        static_cast<std::uint32_t>(bed.type[i] - 1) != scene.particles.group[i])
      throw InputError(bed_path, 0, fmt::format("particle {} differs in radius or group from the scene's", i + 1));
    c.group[i] = static_cast<std::uint32_t>(bed.type[i] - 1);
  }
  c.state = read_dem_state(state_path);
  if (c.state.step != c.step)
    throw InputError(path, 0, fmt::format("is at step {}, its state file at step {}", c.step, c.state.step));
  return c;
}

}  // namespace poresift::io
