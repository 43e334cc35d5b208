// poresift dem: runs a DEM scene file (io/scene_toml.hpp) and writes what it asks for.
//
// The run is packing::SceneRun (packing/scene_run.hpp); its files (timeseries.csv, tracks.csv,
// snapshot_*.vtp as it goes; final.csv and summary.json at the end) are written by
// io/scene_output.hpp.
// Interruption: SIGINT and SIGTERM only set a flag; the step in progress finishes, a checkpoint
// is written (checkpoint.csv: poresift's bed format with velocities and angular velocities;
// checkpoint_state.csv: the last forces, the tangential springs and the walls, io/dem_state.hpp;
// checkpoint.json: what they are) and the command exits with 128 + the signal number.
// `--resume DIR/checkpoint.json` continues from it, bit for bit as if never interrupted.

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/scene_output.hpp"
#include "poresift/io/scene_toml.hpp"
#include "poresift/packing/scene_run.hpp"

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

// The scene file with the options' overrides: the library's config (packing/scene_run.hpp).
packing::SceneConfig make_config(const DemOptions& o) {
  if (!std::filesystem::exists(o.scene)) throw UsageError(fmt::format("SCENE: no such file '{}'", o.scene));
  packing::SceneConfig scene;
  try {
    scene = io::read_scene_toml(o.scene);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  if (o.steps_opt->count() > 0) scene.steps = o.steps;
  if (o.time_opt->count() > 0) scene.steps = static_cast<std::size_t>(std::llround(o.time / scene.config.dt_s));
  scene.config.threads = o.threads;
  return scene;
}

int run(DemOptions& o) {
  std::optional<packing::SceneRun> run_storage;
  try {
    run_storage.emplace(make_config(o));
  } catch (const packing::PlacementError& e) {  // a block that does not fit, at its line
    throw UsageError(io::InputError(e.file, e.line, e.message).what());
  } catch (const std::invalid_argument& e) {  // what only the engine sees (the time-step guard, ...)
    throw UsageError(io::InputError(o.scene, 0, e.what()).what());
  }
  packing::SceneRun& run = *run_storage;
  resume_run(o.resume, [&](const std::string& path) { run.restore(io::read_scene_checkpoint(path, run)); });
  if (o.out.empty()) o.out = std::filesystem::path(o.scene).stem().string() + "-out";
  const std::filesystem::path dir = prepare_output_directory(o.out);

  io::SceneFiles files(dir, run, !o.resume.empty());
  InterruptGuard interrupt;
  ProgressBar bar(o.quiet);
  const run::Outcome outcome = run.run(bar.callback(), interrupt.token(), &files);
  bar.finish();
  files.close();
  const packing::SceneResult r = run.result();

  if (outcome == run::Outcome::stopped) {
    io::write_scene_checkpoint(dir, run);
    const std::string checkpoint = (dir / "checkpoint.json").string();
    std::cerr << fmt::format("poresift dem: interrupted by signal {} at step {} (t = {:.6g} s); checkpoint written to {}; "
                             "continue with: poresift dem {} --out {} --resume {}\n",
                             interrupt.signal(), r.step, r.simulated_time_s, checkpoint, o.scene, o.out, checkpoint);
    return 128 + interrupt.signal();
  }

  io::write_scene_outputs(dir, run, o.out);
  if (o.json) {
    std::cout << io::scene_summary_json(run, r, o.out, -1) << '\n';
    return 0;
  }
  std::cout << fmt::format("poresift dem {}: {} particles, {} steps to t = {:.6g} s in {:.3g} s ({:.3g} particle-steps/s)\n",
                           o.scene, r.particles, r.steps, r.simulated_time_s, r.wall_time_s, r.particle_steps_per_second)
            << fmt::format("  kinetic energy {:.6g} J, {} contacts (+{} with walls), overlap delta/D mean {:.4g} max {:.4g}\n",
                           r.kinetic_energy.total(), r.contacts.pair_contacts, r.contacts.wall_contacts,
                           r.contacts.mean_overlap_over_d, r.contacts.max_overlap_over_d)
            << fmt::format("  wrote {}/ (final.csv, timeseries.csv, summary.json{})\n", o.out,
                           run.config().output.vtk_every > 0 ? ", snapshot_*.vtp" : "");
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
