// poresift threshold: the closed-form trapping thresholds of Sections 2 and 3 of the paper. The
// answers are the library's (study/threshold_tables.hpp), printed by io/threshold_output.hpp; the
// command maps its options onto them.
#include <array>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "poresift/io/threshold_output.hpp"
#include "poresift/study/threshold_tables.hpp"

namespace poresift::cli {
namespace {

struct ThresholdOptions {
  double w = 0.0;
  double overlap = 0.0;
  double force = 0.0;
  double youngs = 0.0;
  double poisson = 0.3;
  double diameter = 0.004;
  double target_rt = 0.0;
  std::string radii;
  std::string overlaps;
  bool json = false;
  CLI::Option* w_opt = nullptr;
  CLI::Option* overlap_opt = nullptr;
  CLI::Option* force_opt = nullptr;
  CLI::Option* youngs_opt = nullptr;
  CLI::Option* poisson_opt = nullptr;
  CLI::Option* diameter_opt = nullptr;
  CLI::Option* target_opt = nullptr;
  CLI::Option* radii_opt = nullptr;
  CLI::Option* overlaps_opt = nullptr;
};

bool given(const CLI::Option* o) { return o->count() > 0; }

contact::ElasticMaterial material_of(const ThresholdOptions& o) { return {o.youngs, o.poisson}; }

void check_material_flags(const ThresholdOptions& o, bool used) {
  if (!used && (given(o.youngs_opt) || given(o.poisson_opt))) {
    throw UsageError("--youngs and --poisson are used only with --force or --target-rt");
  }
}

// The answer as JSON or as its table (io/threshold_output.hpp).
template <class Answer>
int print(const ThresholdOptions& o, const Answer& answer) {
  if (o.json) std::cout << io::threshold_json(answer) << '\n';
  else std::cout << io::threshold_table(answer);
  return 0;
}

int run_general_triad(const ThresholdOptions& o) {
  const auto r = parse_number_list(o.radii, 3, "--radii");
  for (double v : r) {
    if (!(v > 0.0)) throw UsageError(fmt::format("--radii: every radius must be positive, got {}", v));
  }
  const std::array<double, 3> radii{r[0], r[1], r[2]};
  const std::optional<double> reference = given(o.diameter_opt) ? std::optional<double>(o.diameter) : std::nullopt;
  if (given(o.force_opt)) {
    if (given(o.overlaps_opt)) throw UsageError("give either --overlaps or --force with --radii, not both");
    return print(o, study::pressed_triad_threshold(radii, o.force, material_of(o), reference));
  }
  thresholds::TriadOverlaps t{radii, 0.0, 0.0, 0.0};
  if (given(o.overlaps_opt)) {
    const auto d = parse_number_list(o.overlaps, 3, "--overlaps");
    t.overlap12_m = d[0];
    t.overlap13_m = d[1];
    t.overlap23_m = d[2];
  }
  return print(o, study::general_triad_threshold(t, reference));
}

int run(const ThresholdOptions& o) {
  const bool radii_mode = given(o.radii_opt);
  if (given(o.overlaps_opt) && !radii_mode) throw UsageError("--overlaps needs --radii");
  if (given(o.overlap_opt) && given(o.force_opt)) throw UsageError("give either --overlap or --force, not both");
  if (given(o.force_opt) && !given(o.youngs_opt)) throw UsageError("--force needs --youngs (Young's modulus, Pa)");
  if (given(o.target_opt) && (given(o.w_opt) || given(o.overlap_opt) || given(o.force_opt) || radii_mode)) {
    throw UsageError("--target-rt is answered for identical spheres: combine it only with --youngs, --poisson, --diameter");
  }
  if (radii_mode) {
    if (given(o.w_opt) || given(o.overlap_opt)) throw UsageError("--radii describes its own triad: drop --w and --overlap");
    check_material_flags(o, given(o.force_opt));
    return run_general_triad(o);
  }
  if (given(o.target_opt)) {
    const auto material = given(o.youngs_opt) ? std::optional(material_of(o)) : std::nullopt;
    return print(o, study::target_limits(o.target_rt, material, o.diameter));
  }
  check_material_flags(o, given(o.force_opt));
  if (given(o.w_opt)) {
    if (given(o.force_opt)) return print(o, study::pressed_extreme_triads(o.w, o.force, material_of(o), o.diameter));
    return print(o, study::extreme_triad_thresholds(o.w, given(o.overlap_opt) ? std::optional(o.overlap) : std::nullopt));
  }
  if (given(o.overlap_opt)) return print(o, study::overlap_threshold(o.overlap));
  if (given(o.force_opt)) return print(o, study::force_threshold(o.force, material_of(o), o.diameter));
  if (given(o.diameter_opt)) throw UsageError("--diameter is used only with --force, --target-rt or --radii");
  return print(o, study::paper_threshold_tables());
}

}  // namespace

Subcommand add_threshold_command(CLI::App& root) {
  auto o = std::make_shared<ThresholdOptions>();
  CLI::App* app = root.add_subcommand(
      "threshold",
      "Closed-form trapping thresholds R_t = D/d_p (Sections 2 and 3 of the paper). Without options: every\n"
      "number the paper states for them, beside poresift's.");
  app->footer(
      "Modes:\n"
      "  --w W                     the four extreme triads SSS, LLL, SLL, SSL of half-width W\n"
      "  --w W --overlap X         the same with every pair overlapping by X D\n"
      "  --w W --force F --youngs E  the same pressed by a pair force F (Hertz, per pair)\n"
      "  --overlap X               identical spheres overlapping by X D\n"
      "  --force F --youngs E [--poisson NU] [--diameter D]   identical spheres pressed by F (Hertz)\n"
      "  --target-rt R [--youngs E ...]  the overlap (and force) limits that keep R_t <= R\n"
      "  --radii R1,R2,R3 [--overlaps D12,D13,D23 | --force F --youngs E] [--diameter D]  any triad\n"
      "Add --json for one JSON object on standard output. Exit status 2 on bad input.");
  o->w_opt = app->add_option("--w", o->w, "Half-width of the size distribution: diameters (1-w)D to (1+w)D")
                 ->check(finite_in(0.0, 1.0, false, true));
  o->overlap_opt = app->add_option("--overlap", o->overlap,
                                   "Pair overlap delta/D of identical spheres (negative: a gap)")
                       ->check(finite_in(-1.0, 1.0, true, true));
  o->force_opt = app->add_option("--force", o->force, "Pair contact force F [N]")->check(nonnegative_finite());
  o->youngs_opt = app->add_option("--youngs", o->youngs, "Young's modulus E [Pa]")->check(positive_finite());
  o->poisson_opt = app->add_option("--poisson", o->poisson, "Poisson's ratio nu")
                       ->check(finite_in(-1.0, 0.5, true, true))
                       ->default_val(0.3);
  o->diameter_opt = app->add_option("--diameter", o->diameter,
                                    "Sphere diameter D [m] (with --radii: the reference diameter, default the mean)")
                        ->check(positive_finite())
                        ->default_val(0.004);
  o->target_opt = app->add_option("--target-rt", o->target_rt, "Target trapping threshold R_t for the inverse question")
                      ->check(positive_finite());
  o->radii_opt = app->add_option("--radii", o->radii, "Three sphere radii R1,R2,R3 [m] of a general triad");
  o->overlaps_opt = app->add_option("--overlaps", o->overlaps, "Pair overlaps D12,D13,D23 [m] of --radii (negative: gaps)");
  app->add_flag("--json", o->json, "Print one JSON object");
  return {app, [o] { return run(*o); }};
}

}  // namespace poresift::cli
