// poresift percolate: fines percolating through a frozen bed (percolation::FinesEngine), with the
// trapping statistics of Vyas et al. (Secs. 2.2, 3.x) and snapshots like their Figs. 3, 7, 13.
//
// The run is percolation::PercolationRun (percolation/run.hpp); its files (summary.json,
// timeseries.csv, snapshot_tT.csv, depth_tT.csv, fines_tT.vtp, fines.pvd, bed.vtp, exits.csv) are
// written by io/percolation_output.hpp, and the figures (snapshot_tT.png like the paper's, and
// trapping.png) by plots/percolation.py from them.
// Interruption: SIGINT and SIGTERM finish the step in progress, write checkpoint.json and
// checkpoint.bin (the engine's whole state and the statistics so far) and exit with 128 + the
// signal; the same command with --resume DIR/checkpoint.json continues bit for bit. An interrupted
// run also writes the snapshots it has taken.
//
// Under `mpirun -np N` the fines are spread over the ranks (percolation/run.hpp); rank 0 alone
// writes the files and prints, and its result is bit for bit the one of one process. A stop on
// any rank stops them all; the checkpoint is the one one process writes, resumed under any N.

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "plotting.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/percolation_output.hpp"
#include "poresift/percolation/run.hpp"

namespace poresift::cli {
namespace {

// Most options go straight into the library's config; the rest are named choices, files and flags.
struct PercolateOptions {
  percolation::PercolationConfig config;
  std::string bed;
  std::string format = "auto";
  std::string periodic = "xy";
  double reference_diameter = 0.0;
  std::string out = "percolate-out";
  bool json = false;
  std::string floor = "remove";
  std::string scheme = "synchronized";
  std::string fines_from;
  std::string distribution = "monodisperse";
  std::string snapshots;
  bool no_limit_force = false;
  bool no_plot = false;
  bool no_vtk = false;
  bool quiet = false;
  std::string resume;
  std::optional<double> bed_youngs, bed_poisson;  // unset: the fines' (one material, as before)
  CLI::Option* R_opt = nullptr;
  CLI::Option* fines_opt = nullptr;
};

bed::Bed read_bed_file(const std::string& path, const PercolateOptions& o, const char* what) {
  if (!std::filesystem::exists(path)) throw UsageError(fmt::format("{}: no such file '{}'", what, path));
  const auto format = io::parse_bed_format(o.format);
  if (!format) throw UsageError(fmt::format("--format: '{}' is not a format; allowed: auto, csv, dump, data", o.format));
  io::ReadOptions read;
  read.data_periodic = periodic_option(o.periodic);
  try {
    return io::read_bed(path, *format, read);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
}

// The options mapped onto the library's config (percolation/run.hpp); what CLI11 cannot check alone
// is checked here, with the option's name in the message.
percolation::PercolationConfig make_config(const PercolateOptions& o, const bed::Bed& bed) {
  const auto floor = named_choice("--floor", o.floor, percolation::kFloorModeNames);
  const auto scheme = named_choice("--scheme", o.scheme, contact::kTangentialSchemeNames);
  const auto sizes = named_choice("--fine-distribution", o.distribution, percolation::kFineSizesNames);
  if (o.distribution != "monodisperse" && !(o.config.size_width > 0.0))
    throw UsageError("--fine-width must be > 0 with a --fine-distribution other than monodisperse");
  if (o.fines_from.empty() && o.R_opt->count() == 0) throw UsageError("--R is required (or --fines-from FILE)");
  if (!o.fines_from.empty() && o.fines_opt->count() > 0)
    throw UsageError("--fines and --fines-from exclude each other (the file gives the fines)");

  percolation::PercolationConfig c = o.config;
  c.sizes = sizes;
  c.floor = floor;
  c.scheme = scheme;
  c.limit_force = !o.no_limit_force;
  c.bed_material = percolation::bed_material_from(c.fine_material, o.bed_youngs, o.bed_poisson);
  c.bed_source = o.bed;
  c.fines_source = o.fines_from;
  if (!o.snapshots.empty()) {
    const auto count = static_cast<std::size_t>(std::count(o.snapshots.begin(), o.snapshots.end(), ',')) + 1;
    c.snapshot_times_s = parse_number_list(o.snapshots, count, "--snapshots");
    try {
      (void)percolation::snapshot_times(c);
    } catch (const std::invalid_argument& e) {
      throw UsageError(fmt::format("--snapshots: {}", e.what()));
    }
  }
  if (!o.fines_from.empty()) {
    const bed::Bed fb = read_bed_file(o.fines_from, o, "--fines-from");
    if (fb.size() == 0) throw UsageError(fmt::format("--fines-from: '{}' has no spheres", o.fines_from));
    c.fines = percolation::fines_from_bed(fb);
  }
  try {
    percolation::check_bed(bed);
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("--bed: '{}': {} (LAMMPS data files: --periodic)", o.bed, e.what()));
  }
  return c;
}

int run(PercolateOptions& o) {
  bed::Bed bed = read_bed_file(o.bed, o, "--bed");
  if (o.reference_diameter > 0.0) bed.reference_diameter_m = o.reference_diameter;
  percolation::PercolationConfig config = make_config(o, bed);
  std::optional<percolation::PercolationRun> run_storage;
  try {
    run_storage.emplace(bed, std::move(config), mpi_ranks());
  } catch (const std::invalid_argument& e) {
    throw UsageError(o.fines_from.empty() ? e.what() : fmt::format("--fines-from '{}': {}", o.fines_from, e.what()));
  }
  percolation::PercolationRun& run = *run_storage;
  resume_run(o.resume, [&](const std::string& path) { run.restore(io::read_percolation_checkpoint(path, run)); });
  const bool root = is_root();
  const std::filesystem::path dir = root ? prepare_output_directory(o.out) : std::filesystem::path(o.out);

  InterruptGuard interrupt;
  ProgressBar bar(o.quiet || !root);
  const run::Outcome outcome = run.run(bar.callback(), interrupt.token());
  bar.finish();
  if (!root) return outcome == run::Outcome::stopped ? 128 + (interrupt.signal() != 0 ? interrupt.signal() : SIGTERM) : 0;
  const percolation::PercolationResult r = run.result();
  if (outcome == run::Outcome::stopped) {
    io::write_percolation_stopped(dir, run, !o.no_vtk);
    const std::string checkpoint = (dir / "checkpoint.json").string();
    // Spread over ranks, the stop may have been another rank's signal.
    const int signal = interrupt.signal() != 0 ? interrupt.signal() : SIGTERM;
    std::cerr << fmt::format("poresift percolate: interrupted by signal {} at t = {:.6g} s; checkpoint written to {}; "
                             "continue with the same command and --resume {}\n",
                             signal, r.time_s, checkpoint, checkpoint);
    return 128 + signal;
  }
  io::write_percolation_outputs(dir, run, {!o.no_vtk, o.out});
  if (!o.no_plot) {
    for (const auto& s : r.snapshots)
      run_plot_script("percolation.py", {"snapshot", dir.string(), io::time_tag(s.time_s), fmt::format("{:g}", r.R)});
    run_plot_script("percolation.py", {"timeseries", dir.string()});
  }
  if (o.json) std::cout << io::percolation_summary_json(run.config(), r, o.out, -1) << '\n';
  else std::cout << io::percolation_summary_text(r, o.bed, o.out);
  return 0;
}

}  // namespace

Subcommand add_percolate_command(CLI::App& root) {
  auto o = std::make_shared<PercolateOptions>();
  CLI::App* app = root.add_subcommand(
      "percolate",
      "Fines percolating through a frozen bed (a dedicated engine; trajectories of the fixed-step DEM scheme):\n"
      "trapped and passed fractions vs time, depth distributions with normal and log-normal fits, snapshots.\n"
      "Under mpirun -np N the fines are spread over the ranks (rank 0 writes; the same bits as one process)");
  app->add_option("--bed", o->bed, "Bed file (poresift CSV, LAMMPS dump or data), periodic in x and y, floor below")->required();
  app->add_option("--format", o->format, "Bed file format: auto, csv, dump, data")->default_val("auto");
  app->add_option("--periodic", o->periodic, "Periodic axes of a LAMMPS data file (it does not say)")->default_val("xy");
  app->add_option("--reference-diameter", o->reference_diameter, "The bed's D [m] (default: midpoint of its diameter range)")
      ->check(positive_finite());
  o->R_opt = app->add_option("--R", o->config.R, "Size ratio R = D/d_f of the fines (the median d_f of a distribution)")
                 ->check(finite_in(1.0, 1e6, true, false));
  o->fines_opt = app->add_option("--fines", o->config.n_fines, "Number of fines")->check(CLI::Range(std::size_t{1}, std::size_t{100000000}))->default_val(5000);
  app->add_option("--time", o->config.time_s, "Simulated time [s]")->check(positive_finite())->default_val(1.5);
  app->add_option("--seed", o->config.seed, "Seed of the release positions (and of a size distribution)")->default_val(1);
  app->add_option("--out", o->out, "Output directory")->default_val("percolate-out");
  app->add_option("--layer", o->config.release_layer_over_D, "Release layer above the free surface, in units of D")->check(positive_finite())->default_val(2.0);
  app->add_option("--floor", o->floor, "At the floor: remove (counted as passed), reenter (released again at the top), wall")
      ->default_val("remove");
  app->add_option("--scheme", o->scheme, "Tangential history: synchronized (Vyas et al. 2025) or standard (LIGGGHTS)")
      ->default_val("synchronized");
  app->add_option("--dt", o->config.dt_s, "Time step [s]")->check(positive_finite())->default_val(5e-6);
  app->add_option("--bed-youngs", o->bed_youngs, "Young's modulus of the bed's spheres [Pa] (default: the fines', 5e7)")
      ->check(positive_finite());
  app->add_option("--bed-poisson", o->bed_poisson, "Poisson's ratio of the bed's spheres (default: the fines', 0.4)")
      ->check(finite_in(0.0, 0.5, false, true));
  app->add_option("--fines-from", o->fines_from, "Take the fines (centres, radii) from this file instead (e.g. a LIGGGHTS dump)");
  app->add_option("--fine-distribution", o->distribution, "Fine sizes: monodisperse, uniform, normal, log_normal (by number)")
      ->default_val("monodisperse");
  app->add_option("--fine-width", o->config.size_width, "uniform: half-width w; normal: sigma / d_f; log_normal: sigma of ln d")
      ->check(nonnegative_finite())
      ->default_val(0.0);
  app->add_option("--snapshots", o->snapshots, "Snapshot times [s], comma-separated (default: 0.5, 1, 1.5 below --time, and --time)");
  app->add_option("--sample-interval", o->config.sample_interval_s, "Spacing of the statistics samples [s]")->check(positive_finite())->default_val(0.005);
  app->add_option("--trap-window", o->config.trapping.window_s, "Trapped: moved less than --trap-displacement over this window [s]")
      ->check(positive_finite())
      ->default_val(0.05);
  app->add_option("--trap-displacement", o->config.trapping.displacement_over_D, "... in units of D")->check(positive_finite())->default_val(0.01);
  app->add_flag("--exact", o->config.exact, "Integrate fines at rest for good too (every state exact, slower)");
  app->add_flag("--no-limit-force", o->no_limit_force, "Allow attractive normal forces (LIGGGHTS's default)");
  app->add_flag("--no-plot", o->no_plot, "No PNG figures (no matplotlib run)");
  app->add_flag("--no-vtk", o->no_vtk, "No .vtp files");
  add_long_run_options(app, o->config.threads, o->resume, o->json, o->quiet);
  return {app, [o] { return run(*o); }};
}

}  // namespace poresift::cli
