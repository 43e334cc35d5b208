// poresift bed: generates a packed bed from a recipe (io/bed_config.hpp): gravity settling from a
// lattice (packing/settling.hpp) or the overburden compression of a Lubachevsky-Stillinger packing
// (packing/compression.hpp). Writes bed.csv (poresift's bed format), bed.vtp, overlap_pdf.csv and
// summary.json (printed with --json).
//
// The run is study::BedRecipeRun (study/bed_recipe_run.hpp); its files and checkpoint are written
// by io/bed_output.hpp. Interruption: SIGINT and SIGTERM only set a flag; the protocol stops after
// the step in progress, the checkpoint is written and the command exits with 128 + the signal
// number. Running the same command again (same --out) continues from DIR/checkpoint.json, as does
// `--resume DIR/checkpoint.json` (same recipe; --particles and --seed are taken from the
// checkpoint); the resumed run gives the bed of an uninterrupted one, bit for bit. A finished run
// removes its checkpoint files, so that the next run in that directory starts afresh.
//
// --export-lammps DIR writes the recipe as a LAMMPS run instead (io/lammps_deck.hpp: DIR/in.bed
// and DIR/bed.data) and exits without running the protocol.
#include <cmath>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "poresift/io/bed_config.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/bed_output.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/lammps_deck.hpp"
#include "poresift/study/bed_recipe_run.hpp"

namespace poresift::cli {
namespace {

struct BedOptions {
  std::string config;
  std::string out;
  std::size_t particles = 0;
  std::uint64_t seed = 0;
  int threads = 0;
  bool json = false;
  bool quiet = false;
  std::string resume;
  std::string export_lammps;
  CLI::Option* particles_opt = nullptr;
  CLI::Option* seed_opt = nullptr;
};

// The recipe as a LAMMPS deck: nothing is run here, so --out, --threads and --resume mean nothing.
int export_lammps(const BedOptions& o, const packing::BedRecipe& config) {
  io::LammpsDeckFiles files;
  try {
    files = io::write_lammps_deck(o.export_lammps, config, config.particles());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  } catch (const io::InputError& e) {
    throw UsageError(std::string("compression.packing: ") + e.what());
  }
  if (o.json) {
    print_json({{"deck", files.deck.string()},
                {"data", files.data.string()},
                {"dump", files.dump.string()},
                {"n_particles", config.particles()},
                {"seed", config.seed()}});
    return 0;
  }
  if (!o.quiet)
    std::cout << fmt::format("poresift bed {}: wrote the LAMMPS deck {} and its data file {} ({} spheres)\n"
                             "  run it inside {}: mpirun -np P lmp -in in.bed; it writes {}\n",
                             o.config, files.deck.string(), files.data.string(), config.particles(), o.export_lammps,
                             files.dump.string());
  return 0;
}

int run(BedOptions& o) {
  if (!std::filesystem::exists(o.config)) throw UsageError(fmt::format("--config: no such file '{}'", o.config));
  packing::BedRecipe config;
  try {
    config = io::read_bed_config(o.config);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  if (!o.export_lammps.empty()) {
    if (!o.resume.empty()) throw UsageError("--export-lammps writes a deck from the recipe; it does not take --resume");
    if (o.particles_opt->count() > 0) {
      if (o.particles < 2) throw UsageError("--particles must be >= 2");
      packing::set_particles(config, o.particles);
    }
    if (o.seed_opt->count() > 0) packing::set_seed(config, o.seed);
    return export_lammps(o, config);
  }
  if (o.out.empty()) o.out = std::filesystem::path(o.config).stem().string() + "-bed";
  // A checkpoint left in the output directory by an interrupted run: the same command continues it.
  const std::filesystem::path left_checkpoint = std::filesystem::path(o.out) / "checkpoint.json";
  if (o.resume.empty() && std::filesystem::is_regular_file(left_checkpoint)) {
    o.resume = left_checkpoint.string();
    if (!o.quiet) std::cerr << fmt::format("poresift bed: resuming from {}\n", o.resume);
  }
  std::optional<packing::ProtocolCheckpoint> checkpoint;
  if (!o.resume.empty()) {
    try {
      checkpoint = io::read_bed_checkpoint(o.resume, config);
    } catch (const io::InputError& e) {
      throw UsageError(std::string("--resume: ") + e.what());
    }
    if (o.particles_opt->count() > 0 && o.particles != checkpoint->n_particles)
      throw UsageError(fmt::format("--particles {} differs from the checkpoint's {}", o.particles, checkpoint->n_particles));
    if (o.seed_opt->count() > 0 && o.seed != checkpoint->seed)
      throw UsageError(fmt::format("--seed {} differs from the checkpoint's {}", o.seed, checkpoint->seed));
    packing::continue_from(config, *checkpoint);
  } else {
    if (o.particles_opt->count() > 0) {
      if (o.particles < 2) throw UsageError("--particles must be >= 2");
      packing::set_particles(config, o.particles);
    }
    if (o.seed_opt->count() > 0) packing::set_seed(config, o.seed);
  }
  config.settling.threads = config.compression.threads = o.threads;
  std::optional<bed::Bed> packing;
  try {
    packing = io::read_recipe_packing(config);
  } catch (const io::InputError& e) {
    throw UsageError(std::string("compression.packing: ") + e.what());
  }
  std::optional<study::BedRecipeRun> run_storage;
  try {
    run_storage.emplace(config, std::move(packing));
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("{} (after --particles/--seed)", e.what()));
  }
  study::BedRecipeRun& run = *run_storage;
  if (checkpoint) run.restore(std::move(*checkpoint));
  const std::filesystem::path dir = prepare_output_directory(o.out);

  InterruptGuard interrupt;
  ProgressBar bar(o.quiet);
  const run::Outcome outcome = run.run(bar.callback(), interrupt.token());
  bar.finish();
  if (outcome == run::Outcome::stopped) {
    const int signo = interrupt.signal() != 0 ? interrupt.signal() : SIGINT;
    io::write_bed_checkpoint(dir, run);
    std::cerr << fmt::format("poresift bed: interrupted by signal {} in stage {}; checkpoint written to {}; continue with "
                             "the same command (or --resume {})\n",
                             signo, run.checkpoint().stage + 1, (dir / "checkpoint.json").string(),
                             (dir / "checkpoint.json").string());
    return 128 + signo;
  }
  io::remove_bed_checkpoint(dir);
  const io::BedOutputLabels labels{o.config, o.out};
  io::write_bed_outputs(dir, run, labels);
  if (o.json) {
    std::cout << io::bed_summary_json(run, labels, -1) << '\n';
    return 0;
  }
  const packing::BedSummary& s = run.result().protocol.summary;
  std::cout << fmt::format("poresift bed {}: {} spheres, {} in {:.3g} s\n", o.config, s.n_particles,
                           run.result().protocol.protocol, run.result().protocol.wall_time_s)
            << fmt::format("  bulk packing fraction {:.4f}, height {:.2f} D, coordination {:.3f}\n", s.packing_fraction,
                           s.height_over_D, s.coordination)
            << fmt::format("  overlap delta/D mean {:.3e} max {:.3e} ({} contacts); sigma_zz {:.4g} Pa", s.mean_overlap_over_D,
                           s.max_overlap_over_D, s.contacts, s.stress_pa[2][2]);
  if (std::isfinite(s.wall_pressure_pa)) std::cout << fmt::format(", wall pressure {:.4g} Pa", s.wall_pressure_pa);
  std::cout << fmt::format("\n  wrote {}/ (bed.csv, {}overlap_pdf.csv, summary.json)\n", o.out, config.output.vtk ? "bed.vtp, " : "");
  return 0;
}

}  // namespace

Subcommand add_bed_command(CLI::App& root) {
  auto o = std::make_shared<BedOptions>();
  CLI::App* app = root.add_subcommand("bed",
                                      "Generate a packed bed from a recipe (TOML; format in include/poresift/io/bed_config.hpp):\n"
                                      "gravity settling from a lattice or overburden compression of an LS packing. Writes\n"
                                      "bed.csv (for 'poresift throats'), bed.vtp, overlap_pdf.csv, summary.json");
  app->add_option("--config", o->config, "Bed recipe (TOML); studies/beds/ has the paper's")->required();
  app->add_option("--out", o->out, "Output directory (default: the recipe's stem + '-bed')");
  o->particles_opt = app->add_option("--particles", o->particles,
                                     "Number of spheres (scales the recipe's box, keeping its aspect ratio and sizes)")
                         ->check(positive_finite());
  o->seed_opt = app->add_option("--seed", o->seed, "Random seed (overrides the recipe's)")->check(nonnegative_finite());
  app->add_option("--export-lammps", o->export_lammps,
                  "Write DIR/in.bed and DIR/bed.data, the recipe (settling, or compression at a given pressure) as a\n"
                  "LAMMPS GRANULAR run (mpirun lmp -in in.bed inside DIR writes DIR/bed.dump), and exit without\n"
                  "running it (docs/beds.md)");
  add_long_run_options(app, o->threads, o->resume, o->json, o->quiet, "Print one JSON object (the summary)");
  return {app, [o] { return run(*o); }};
}

}  // namespace poresift::cli
