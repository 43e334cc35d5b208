// poresift dem: runs a DEM scene file (io/scene_toml.hpp) and writes what it asks for.
//
// Interruption: SIGINT and SIGTERM only set a flag; the step in progress finishes, a checkpoint
// is written (checkpoint.csv: poresift's bed format with velocities and angular velocities;
// checkpoint_state.csv: the last forces, the tangential springs and the walls, io/dem_state.hpp;
// checkpoint.json: what they are) and the command exits with 128 + the signal number.
// `--resume DIR/checkpoint.json` continues from it, bit for bit as if never interrupted.

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "poresift/io/bed_csv.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/dem_state.hpp"
#include "poresift/io/scene_toml.hpp"
#include "poresift/io/vtk.hpp"

namespace poresift::cli {
namespace {


struct DemOptions {
  std::string scene;
  std::string out;
  std::size_t steps = 0;
  double time = 0.0;
  int threads = 0;
  bool json = false;
  bool quiet = false;
  std::string resume;
  CLI::Option* steps_opt = nullptr;
  CLI::Option* time_opt = nullptr;
};

std::string num(double x) { return fmt::format("{:.17g}", x); }

// The timeseries columns for the scene's quantities, and one row of them.
std::vector<std::string> series_header(const io::SceneConfig& s) {
  std::vector<std::string> h;
  for (auto q : s.output.timeseries) {
    switch (q) {
      case io::SeriesQuantity::time: h.insert(h.end(), {"step", "time_s"}); break;
      case io::SeriesQuantity::kinetic_energy:
        h.insert(h.end(), {"kinetic_energy_translational_j", "kinetic_energy_rotational_j", "kinetic_energy_j"});
        break;
      case io::SeriesQuantity::contacts: h.insert(h.end(), {"pair_contacts", "wall_contacts"}); break;
      case io::SeriesQuantity::overlap: h.insert(h.end(), {"mean_overlap_over_d", "max_overlap_over_d"}); break;
      case io::SeriesQuantity::walls:
        for (std::size_t w = 0; w < s.walls.size(); ++w) {
          h.push_back(fmt::format("wall{}_position_m", w));
          h.push_back(fmt::format("wall{}_force_n", w));
          h.push_back(fmt::format("wall{}_pressure_pa", w));
        }
        break;
      case io::SeriesQuantity::stress:
        h.insert(h.end(), {"sigma_xx_pa", "sigma_yy_pa", "sigma_zz_pa", "sigma_xy_pa", "sigma_xz_pa", "sigma_yz_pa"});
        break;
    }
  }
  return h;
}

std::vector<std::string> series_row(const io::SceneConfig& s, const dem::Simulation& sim, std::size_t step) {
  std::vector<std::string> r;
  const double dt = sim.config().dt_s;
  for (auto q : s.output.timeseries) {
    switch (q) {
      case io::SeriesQuantity::time: r.insert(r.end(), {std::to_string(step), num(static_cast<double>(step) * dt)}); break;
      case io::SeriesQuantity::kinetic_energy: {
        const auto ke = sim.kinetic_energy();
        r.insert(r.end(), {num(ke.translational_j), num(ke.rotational_j), num(ke.total())});
        break;
      }
      case io::SeriesQuantity::contacts: {
        const auto c = sim.contact_statistics();
        r.insert(r.end(), {std::to_string(c.pair_contacts), std::to_string(c.wall_contacts)});
        break;
      }
      case io::SeriesQuantity::overlap: {
        const auto c = sim.contact_statistics();
        r.insert(r.end(), {num(c.mean_overlap_over_d), num(c.max_overlap_over_d)});
        break;
      }
      case io::SeriesQuantity::walls:
        for (std::size_t w = 0; w < sim.walls().size(); ++w) {
          const auto& wall = sim.walls()[w];
          // Compressive force: what the particles push against the wall, along -normal.
          const double f = 0.0 - dot(sim.wall_force(w), dem::wall_normal(wall));  // 0.0 -: no "-0" in the file
          r.insert(r.end(), {num(wall.position_m), num(f), num(f / dem::wall_area(wall, sim.box()))});
        }
        break;
      case io::SeriesQuantity::stress: {
        const auto t = sim.love_weber_stress();
        r.insert(r.end(), {num(t[0][0]), num(t[1][1]), num(t[2][2]), num(t[0][1]), num(t[0][2]), num(t[1][2])});
        break;
      }
    }
  }
  return r;
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string s;
  for (const auto& f : fields) s += (s.empty() ? "" : ",") + f;
  return s + "\n";
}

void write_snapshot(const std::filesystem::path& dir, const dem::Simulation& sim, std::size_t step) {
  const auto& p = sim.particles();
  std::vector<double> group(p.size()), force(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    group[i] = static_cast<double>(p.group[i]);
    force[i] = norm(p.force_n[i]);
  }
  io::write_spheres_vtp(dir / fmt::format("snapshot_{:06d}.vtp", step), io::particles_as_bed(p, sim.box()),
                        {{"group", group}, {"force_magnitude", force}});
}

void write_checkpoint(const std::filesystem::path& dir, const DemOptions& o, const dem::Simulation& sim, std::size_t step) {
  io::write_bed_csv(dir / "checkpoint.csv", io::particles_as_bed(sim.particles(), sim.box()));
  io::write_dem_state(dir / "checkpoint_state.csv", sim.dynamic_state());
  nlohmann::json walls = nlohmann::json::array();
  for (const auto& w : sim.walls()) walls.push_back({{"position", w.position_m}, {"velocity", w.velocity_m_s}});
  const nlohmann::json j{{"poresift_dem_checkpoint", 1},
                         {"scene", std::filesystem::absolute(o.scene).string()},
                         {"step", step},
                         {"time", static_cast<double>(step) * sim.config().dt_s},
                         {"particles", "checkpoint.csv"},
                         {"walls", walls},
                         {"state", "checkpoint_state.csv"}};
  io::write_file_atomically(dir / "checkpoint.json", j.dump(2) + "\n");
}

// Applies a checkpoint's particles and walls to the scene; returns the step it was written at
// and, in `state`, the dynamic state to restore once the simulation is built.
std::size_t apply_checkpoint(const std::string& path, io::SceneConfig& s, dem::DynamicState& state) {
  const nlohmann::json j = read_checkpoint_json(path);
  if (!j.contains("poresift_dem_checkpoint") || !j.contains("step") || !j.contains("particles") || !j.contains("walls"))
    throw UsageError(fmt::format("--resume: '{}' is not a poresift dem checkpoint (keys missing)", path));
  const auto step = j["step"].get<std::size_t>();
  const auto bed_path = std::filesystem::path(path).parent_path() / j["particles"].get<std::string>();
  bed::Bed bed;
  try {
    bed = io::read_bed_csv(bed_path);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  auto& p = s.particles;
  if (bed.size() != p.size() || bed.velocity.size() != p.size() || bed.angular_velocity.size() != p.size())
    throw UsageError(fmt::format("--resume: '{}' has {} particles (with velocities), the scene {}: not this scene's checkpoint",
                                 bed_path.string(), bed.size(), p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (bed.radius[i] != p.radius_m[i] || bed.type[i] != static_cast<std::int32_t>(p.group[i] + 1))
      throw UsageError(fmt::format("--resume: particle {} of '{}' differs in radius or group from the scene's", i + 1,
                                   bed_path.string()));
    p.position_m[i] = bed.position[i];
    p.velocity_m_s[i] = bed.velocity[i];
    p.angular_velocity_rad_s[i] = bed.angular_velocity[i];
  }
  const auto& walls = j["walls"];
  if (walls.size() != s.walls.size()) throw UsageError("--resume: the checkpoint's walls do not match the scene's");
  for (std::size_t w = 0; w < s.walls.size(); ++w) {
    s.walls[w].position_m = walls[w]["position"].get<double>();
    s.walls[w].velocity_m_s = walls[w]["velocity"].get<double>();
  }
  if (!j.contains("state"))
    throw UsageError(fmt::format("--resume: '{}' names no state file (written by an older poresift?)", path));
  try {
    state = io::read_dem_state(std::filesystem::path(path).parent_path() / j["state"].get<std::string>());
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  if (state.step != step)
    throw UsageError(fmt::format("--resume: '{}' is at step {}, its state file at step {}", path, step, state.step));
  return step;
}


int run(DemOptions& o) {
  if (!std::filesystem::exists(o.scene)) throw UsageError(fmt::format("SCENE: no such file '{}'", o.scene));
  io::SceneConfig scene;
  try {
    scene = io::read_scene_toml(o.scene);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  if (o.steps_opt->count() > 0) scene.steps = o.steps;
  if (o.time_opt->count() > 0) scene.steps = static_cast<std::size_t>(std::llround(o.time / scene.config.dt_s));
  scene.config.threads = o.threads;
  std::size_t start = 0;
  dem::DynamicState resumed;
  if (!o.resume.empty()) {
    start = apply_checkpoint(o.resume, scene, resumed);
    if (start > scene.steps)
      throw UsageError(fmt::format("--resume: the checkpoint is at step {}, past the run's {} steps", start, scene.steps));
  }
  if (o.out.empty()) o.out = std::filesystem::path(o.scene).stem().string() + "-out";
  const std::filesystem::path dir = prepare_output_directory(o.out);

  dem::Simulation sim = [&] {
    try {
      return io::build_simulation(scene);
    } catch (const io::InputError& e) {
      throw UsageError(e.what());
    }
  }();
  if (!o.resume.empty()) {
    try {
      sim.restore(resumed);
    } catch (const std::invalid_argument& e) {
      throw UsageError(fmt::format("--resume: {}", e.what()));
    }
  }

  // Timeseries rows are appended as they come, so a long run can be watched, and a resumed run
  // continues the file of the run it resumes.
  const auto series_path = dir / "timeseries.csv";
  std::ofstream series;
  if (scene.output.timeseries_every > 0 && !scene.output.timeseries.empty()) {
    const bool append = !o.resume.empty() && std::filesystem::exists(series_path);
    series.open(series_path, append ? std::ios::app : std::ios::trunc);
    if (!series) throw std::runtime_error(fmt::format("cannot write '{}'", series_path.string()));
    if (!append) series << "# poresift dem timeseries of " << o.scene << "\n" << csv_line(series_header(scene));
  }
  // Tracked particles' states, one row per particle per output step.
  const auto tracks_path = dir / "tracks.csv";
  std::ofstream tracks;
  if (scene.output.timeseries_every > 0 && !scene.output.track.empty()) {
    const bool append = !o.resume.empty() && std::filesystem::exists(tracks_path);
    tracks.open(tracks_path, append ? std::ios::app : std::ios::trunc);
    if (!tracks) throw std::runtime_error(fmt::format("cannot write '{}'", tracks_path.string()));
    if (!append)
      tracks << "# poresift dem particle tracks of " << o.scene << " (SI units; particle = 0-based index)\n"
             << csv_line({"step", "time_s", "particle", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s",
                          "wy_rad_s", "wz_rad_s", "fx_n", "fy_n", "fz_n"});
  }
  const auto observe = [&](std::size_t step) {
    if (series.is_open() && step % scene.output.timeseries_every == 0) series << csv_line(series_row(scene, sim, step));
    if (tracks.is_open() && step % scene.output.timeseries_every == 0) {
      const auto& p = sim.particles();
      for (const std::size_t i : scene.output.track) {
        const Vec3 &x = p.position_m[i], &v = p.velocity_m_s[i], &w = p.angular_velocity_rad_s[i], &f = p.force_n[i];
        tracks << csv_line({std::to_string(step), num(static_cast<double>(step) * scene.config.dt_s), std::to_string(i),
                            num(x.x), num(x.y), num(x.z), num(v.x), num(v.y), num(v.z), num(w.x), num(w.y), num(w.z),
                            num(f.x), num(f.y), num(f.z)});
      }
    }
    if (scene.output.vtk_every > 0 && step % scene.output.vtk_every == 0) write_snapshot(dir, sim, step);
  };

  InterruptGuard interrupt;
  ProgressBar bar(o.quiet);
  const std::size_t todo = scene.steps - start;
  const double n_particles = static_cast<double>(sim.particles().size());
  const double dt = scene.config.dt_s;
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  if (start == 0) observe(0);
  std::size_t done = 0;
  for (; done < todo && interrupt.signal() == 0; ++done) {
    sim.step();
    observe(start + done + 1);
    if (bar.enabled() && (done & 63) == 0) {
      const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
      const double rate = static_cast<double>(done + 1) / elapsed;  // steps/s
      bar.update(static_cast<double>(start + done + 1) / static_cast<double>(scene.steps),
                 rate / static_cast<double>(scene.steps),
                 fmt::format("t = {:.4g} / {:.4g} s  {:.3g} steps/s", static_cast<double>(start + done + 1) * dt,
                             static_cast<double>(scene.steps) * dt, rate));
    }
  }
  const double wall = std::chrono::duration<double>(clock::now() - t0).count();
  bar.finish();
  series.close();
  tracks.close();
  const std::size_t step = start + done;

  if (interrupt.signal() != 0) {
    const int signo = interrupt.signal();
    write_checkpoint(dir, o, sim, step);
    std::cerr << fmt::format("poresift dem: interrupted by signal {} at step {} (t = {:.6g} s); checkpoint written to {}; "
                             "continue with: poresift dem {} --out {} --resume {}\n",
                             signo, step, static_cast<double>(step) * dt, (dir / "checkpoint.json").string(), o.scene,
                             o.out, (dir / "checkpoint.json").string());
    return 128 + signo;
  }

  io::write_bed_csv(dir / "final.csv", io::particles_as_bed(sim.particles(), sim.box()));
  const auto ke = sim.kinetic_energy();
  const auto c = sim.contact_statistics();
  const nlohmann::json summary{
      {"scene", o.scene},
      {"out", o.out},
      {"particles", sim.particles().size()},
      {"steps", done},
      {"step", step},
      {"simulated_time", static_cast<double>(step) * dt},
      {"wall_time", wall},
      {"particle_steps_per_second", number_or_null(n_particles * static_cast<double>(done) / wall)},
      {"kinetic_energy", ke.total()},
      {"contacts", c.pair_contacts},
      {"wall_contacts", c.wall_contacts},
      {"mean_overlap", c.mean_overlap_over_d},
      {"max_overlap", c.max_overlap_over_d},
      {"neighbor_builds", sim.neighbor_list().build_count()},
      {"resumed_from_step", start},
  };
  io::write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  if (o.json) {
    print_json(summary);
  } else {
    std::cout << fmt::format("poresift dem {}: {} particles, {} steps to t = {:.6g} s in {:.3g} s ({:.3g} particle-steps/s)\n",
                             o.scene, sim.particles().size(), done, static_cast<double>(step) * dt, wall,
                             n_particles * static_cast<double>(done) / wall)
              << fmt::format("  kinetic energy {:.6g} J, {} contacts (+{} with walls), overlap delta/D mean {:.4g} max {:.4g}\n",
                             ke.total(), c.pair_contacts, c.wall_contacts, c.mean_overlap_over_d, c.max_overlap_over_d)
              << fmt::format("  wrote {}/ (final.csv, timeseries.csv, summary.json{})\n", o.out,
                             scene.output.vtk_every > 0 ? ", snapshot_*.vtp" : "");
  }
  return 0;
}

}  // namespace

Subcommand add_dem_command(CLI::App& root) {
  auto o = std::make_shared<DemOptions>();
  CLI::App* app = root.add_subcommand("dem",
                                      "Run a DEM scene (TOML; format in include/poresift/io/scene_toml.hpp): writes\n"
                                      "timeseries.csv, final.csv (bed format, for 'poresift throats'), snapshot_*.vtp, summary.json");
  app->add_option("SCENE", o->scene, "Scene file (TOML)")->required();
  app->add_option("--out", o->out, "Output directory (default: SCENE's stem + '-out')");
  o->steps_opt = app->add_option("--steps", o->steps, "Total run length in steps, from step 0 (overrides the scene)");
  o->time_opt = app->add_option("--time", o->time, "Total run length in simulated seconds (overrides the scene)")
                    ->check(nonnegative_finite());
  o->steps_opt->excludes(o->time_opt);
  add_long_run_options(app, o->threads, o->resume, o->json, o->quiet);
  return {app, [o] { return run(*o); }};
}

}  // namespace poresift::cli
