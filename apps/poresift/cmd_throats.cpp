// poresift throats: pore-throat analysis of any sphere packing.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string_view>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "plotting.hpp"
#include "poresift/geometry/thresholds.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/throat_study_output.hpp"
#include "poresift/study/throat_study.hpp"

namespace poresift::cli {
namespace {

struct ThroatsOptions {
  std::string bed_path;
  std::string R_list;
  std::string out;
  bool json = false;
  bool no_plot = false;
  bool quiet = false;
  std::string format = "auto";
  std::string periodic = "xy";
  std::int64_t timestep = -1;
  std::string tessellation = "weighted";
  double exclude_bottom = 2.0;
  double exclude_top = 2.0;
  double reference_diameter = 0.0;
  double contact_tolerance = 1e-4;
  int threads = 0;
  int slabs = 1;
  double memory_limit = 0.0;
  CLI::Option* timestep_opt = nullptr;
  CLI::Option* periodic_opt = nullptr;
};

void print_table(const study::ThroatStudy& s, const std::vector<double>& requested, const ThroatsOptions& o) {
  const auto& a = s.analysis;
  std::cout << fmt::format("Pore throats of {} ({} spheres, D = {:.6g} m, {} tessellation)\n", o.bed_path, s.n_spheres,
                           a.reference_diameter_m,
                           a.tessellation == throats::Tessellation::weighted_delaunay ? "weighted Delaunay" : "Delaunay")
            << fmt::format("  analysed slab      z in [{:.6g}, {:.6g}] m\n", a.z_lo, a.z_hi)
            << fmt::format("  throats            {} ({} closed; {} apollonius, {} edge, {} clipped)\n", a.throats.size(),
                           s.closed_throats, s.kinds[0], s.kinds[1], s.kinds[2])
            << fmt::format("  packing fraction   {:.4f}\n", s.packing_fraction)
            << fmt::format("  coordination       {:.3f} ({} contacts)\n", s.coordination, s.n_contacts)
            << fmt::format("  overlap delta/D    mean {:.4g}, max {:.4g} (R_t from the mean: {:.4f})\n",
                           s.mean_overlap_over_D, s.max_overlap_over_D, thresholds::rt_of_overlap(s.mean_overlap_over_D))
            << fmt::format("  P_p reaches 1 at   R = {}\n", std::isfinite(s.full_passage_R) ? fmt::format("{:.4f}", s.full_passage_R)
                                                                                             : std::string("never (closed throats)"))
            << fmt::format("  P_p = 0.999 at     R = {:.4f}\n", s.R_at_Pp_0999)
            << fmt::format("  P_p = 0.9999 at    R = {:.4f}\n", s.R_at_Pp_09999);
  if (a.slabs > 1) std::cout << fmt::format("  tessellated in     {} slabs along z\n", a.slabs);
  if (a.hidden_spheres > 0) std::cout << fmt::format("  hidden spheres     {} (no power cell)\n", a.hidden_spheres);
  std::cout << fmt::format("  configurations     LLL {:.4f}  SLL {:.4f}  SSL {:.4f}  SSS {:.4f}\n",
                           s.configuration_frequencies[0], s.configuration_frequencies[1], s.configuration_frequencies[2],
                           s.configuration_frequencies[3]);
  for (double r : requested) std::cout << fmt::format("  P_p(R = {:g}) = {:.4f}\n", r, s.Pp_at(r));
}

int run(const ThroatsOptions& o) {
  std::vector<double> requested;
  if (!o.R_list.empty()) {
    std::size_t count = 1;
    for (char c : o.R_list) count += c == ',' ? 1 : 0;
    requested = parse_number_list(o.R_list, count, "--R");
    for (double r : requested) {
      if (!(r > 0.0)) throw UsageError(fmt::format("--R: size ratios must be positive, got {}", r));
    }
  }
  const auto format = io::parse_bed_format(o.format);
  if (!format) throw UsageError(fmt::format("--format: '{}' is not a format; allowed: auto, csv, dump, data", o.format));
  io::ReadOptions read;
  read.data_periodic = periodic_option(o.periodic);
  if (o.timestep_opt->count() > 0) read.dump_timestep = o.timestep;
  if (!std::filesystem::exists(o.bed_path)) throw UsageError(fmt::format("BED: no such file '{}'", o.bed_path));

  study::ThroatStudyOptions options;
  options.analysis.tessellation = named_choice("--tessellation", o.tessellation, throats::kTessellationNames);
  options.analysis.exclude_bottom_D = o.exclude_bottom;
  options.analysis.exclude_top_D = o.exclude_top;
  options.analysis.contact_tolerance_D = o.contact_tolerance;
  if (o.slabs < 1) throw UsageError(fmt::format("--slabs: at least 1, got {}", o.slabs));
  if (o.threads < 0) throw UsageError(fmt::format("--threads: 0 (every core) or more, got {}", o.threads));
  options.analysis.threads = o.threads;
  options.analysis.slabs = o.slabs;
  options.analysis.memory_limit_gib = o.memory_limit;

  const bool talk = !o.quiet && isatty(STDERR_FILENO);
  bed::Bed bed;
  try {
    bed = io::read_bed(o.bed_path, *format, read);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  if (o.reference_diameter > 0.0) bed.reference_diameter_m = o.reference_diameter;
  std::optional<study::ThroatStudyRun> run_storage;
  try {
    run_storage.emplace(std::move(bed), options);
  } catch (const std::invalid_argument& e) {
    throw UsageError(fmt::format("BED '{}': {}{}", o.bed_path, e.what(),
                                 std::string_view(e.what()).find("excluded") != std::string_view::npos
                                     ? ": lower --exclude-bottom / --exclude-top"
                                     : ""));
  }
  study::ThroatStudyRun& run = *run_storage;
  run.run(talk ? run::ProgressCallback([](const run::Progress& p) { std::cerr << "poresift throats: " << p.detail << "\n"; })
               : run::ProgressCallback{});
  const io::ThroatStudyLabels labels{o.bed_path, requested};
  if (!o.out.empty()) {
    const std::filesystem::path dir = prepare_output_directory(o.out);
    io::write_throat_study_outputs(dir, run, labels);
    if (!o.no_plot) run_plot_script("throats.py", {dir.string()});
    if (talk) std::cerr << fmt::format("poresift throats: wrote {}/\n", dir.string());
  }
  if (o.json) {
    std::cout << io::throat_study_summary_json(run, labels, -1) << '\n';
  } else {
    print_table(run.result(), requested, o);
  }
  return 0;
}

}  // namespace

Subcommand add_throats_command(CLI::App& root) {
  auto o = std::make_shared<ThroatsOptions>();
  CLI::App* app = root.add_subcommand("throats",
                                      "Pore throats of a sphere packing: one constriction per facet of a (weighted) Delaunay\n"
                                      "tessellation, passing probability P_p(R), overlaps, contact configurations");
  app->add_option("BED", o->bed_path, "Bed file: poresift CSV, LAMMPS/LIGGGHTS dump custom, or LAMMPS data (atom_style sphere)")
      ->required();
  app->add_option("--R", o->R_list, "Size ratios R = D/d_f at which to report P_p, comma-separated (e.g. 6,7,8)");
  app->add_option("--out", o->out, "Write throats.csv, passing_probability.csv/.png, throat_size_cdf.csv, overlap_pdf.csv/.png, bed.vtp, "
                                   "throats.vtp, summary.json into this directory");
  app->add_flag("--json", o->json, "Print one JSON object");
  app->add_option("--format", o->format, "Bed file format: auto, csv, dump, data")->default_val("auto");
  o->periodic_opt = app->add_option("--periodic", o->periodic, "Periodic axes of a LAMMPS data file (it does not say): e.g. xy, xyz, none")
                        ->default_val("xy");
  o->timestep_opt = app->add_option("--timestep", o->timestep, "Snapshot of a multi-snapshot dump (default: the last)");
  app->add_option("--tessellation", o->tessellation, "weighted (power diagram, weights r^2; right for polydisperse beds) or delaunay")
      ->check(CLI::IsMember({"weighted", "delaunay"}))
      ->default_val("weighted");
  app->add_option("--exclude-bottom", o->exclude_bottom, "Band above the floor left out, in units of D")
      ->check(nonnegative_finite())
      ->default_val(2.0);
  app->add_option("--exclude-top", o->exclude_top, "Band below the free surface left out, in units of D")
      ->check(nonnegative_finite())
      ->default_val(2.0);
  app->add_option("--reference-diameter", o->reference_diameter,
                  "Reference diameter D [m] (default: midpoint of the diameter range, as in the paper)")
      ->check(positive_finite());
  app->add_option("--contact-tolerance", o->contact_tolerance, "Gap, as a fraction of D, below which two spheres touch")
      ->check(nonnegative_finite())
      ->default_val(1e-4);
  app->add_option("--threads", o->threads,
                  "Threads of the tessellation (0: every core; results do not depend on it; beds of 50,000 spheres and more)")
      ->default_val(0);
  app->add_option("--slabs", o->slabs, "Cut the bed into N slabs along z, tessellated one at a time (less memory, the same throats)")
      ->default_val(1);
  app->add_option("--memory-limit", o->memory_limit,
                  "GiB one tessellation may take: picks the slab count (at least --slabs) from an estimate of 1.2 KB per sphere")
      ->check(positive_finite());
  app->add_flag("--no-plot", o->no_plot, "With --out, skip the PNG figures (no matplotlib run)");
  app->add_flag("--quiet", o->quiet, "No progress messages on standard error");
  return {app, [o] { return run(*o); }};
}

}  // namespace poresift::cli
