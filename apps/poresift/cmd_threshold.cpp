// poresift threshold: the closed-form trapping thresholds of Sections 2 and 3 of the paper.
#include <cmath>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "poresift/contact/hertz_thresholds.hpp"
#include "poresift/geometry/thresholds.hpp"
#include "poresift/study/paper_closed_forms.hpp"

namespace poresift::cli {
namespace {

namespace th = thresholds;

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

std::string rt_text(double rt) {
  if (std::isinf(rt)) return "sealed";
  if (std::isnan(rt)) return "-";
  return fmt::format("{:.4f}", rt);
}

contact::ElasticMaterial material_of(const ThresholdOptions& o) { return {o.youngs, o.poisson}; }

void check_material_flags(const ThresholdOptions& o, bool used) {
  if (!used && (given(o.youngs_opt) || given(o.poisson_opt))) {
    throw UsageError("--youngs and --poisson are used only with --force or --target-rt");
  }
}

int run_polydisperse(const ThresholdOptions& o) {
  double overlap = 0.0;
  if (given(o.force_opt)) {
    // Each pair of the triad gets its own Hertz overlap from its own r*; report them per triad.
    nlohmann::json j{{"w", o.w}, {"Rt0", th::kRt0}, {"force", o.force}, {"youngs", o.youngs},
                     {"poisson", o.poisson}, {"diameter", o.diameter}};
    std::string table;
    for (auto triad : th::kExtremeTriads) {
      const auto d = th::diameters_over_D(triad, o.w);
      const auto t = th::hertz_triad({0.5 * d[0] * o.diameter, 0.5 * d[1] * o.diameter, 0.5 * d[2] * o.diameter},
                                     o.force, material_of(o));
      const double rt = th::rt_of_triad(t, o.diameter);
      j[std::string(th::to_string(triad))] = number_or_null(rt);
      table += fmt::format("  {:<4} {:>10}   pair overlaps delta/D = {:.4g}, {:.4g}, {:.4g}\n", th::to_string(triad),
                           rt_text(rt), t.overlap12_m / o.diameter, t.overlap13_m / o.diameter,
                           t.overlap23_m / o.diameter);
    }
    if (o.json) {
      print_json(j);
    } else {
      std::cout << fmt::format("Trapping thresholds R_t = D/d_p, half-width w = {}, pair force F = {} N\n"
                               "(E = {} Pa, nu = {}, D = {} m; R_t0 = {:.4f})\n",
                               o.w, o.force, o.youngs, o.poisson, o.diameter, th::kRt0)
                << table;
    }
    return 0;
  }
  if (given(o.overlap_opt)) overlap = o.overlap;
  const auto t = th::polydisperse_thresholds(o.w, overlap);
  if (o.json) {
    nlohmann::json j{{"w", o.w}, {"Rt0", th::kRt0}};
    if (given(o.overlap_opt)) j["overlap"] = overlap;
    for (auto triad : th::kExtremeTriads) j[std::string(th::to_string(triad))] = number_or_null(t.of(triad));
    if (!given(o.overlap_opt)) {
      nlohmann::json eq;
      for (auto triad : th::kExtremeTriads) eq[std::string(th::to_string(triad))] = th::rt_extreme_closed_form(triad, o.w);
      j["paper_equations"] = eq;
    }
    print_json(j);
    return 0;
  }
  std::cout << fmt::format("Trapping thresholds R_t = D/d_p for size distribution half-width w = {}", o.w);
  if (given(o.overlap_opt)) std::cout << fmt::format(", every pair overlapping by delta/D = {}", overlap);
  std::cout << fmt::format("\n(R_t0 = {:.4f}; S = (1 - w) D, L = (1 + w) D)\n", th::kRt0);
  std::cout << fmt::format("  {:<5} {:>10}", "triad", "R_t");
  if (!given(o.overlap_opt)) std::cout << fmt::format(" {:>14}", "paper's Eq.");
  std::cout << '\n';
  for (auto triad : th::kExtremeTriads) {
    std::cout << fmt::format("  {:<5} {:>10}", th::to_string(triad), rt_text(t.of(triad)));
    if (!given(o.overlap_opt)) std::cout << fmt::format(" {:>14.4f}", th::rt_extreme_closed_form(triad, o.w));
    std::cout << '\n';
  }
  return 0;
}

int run_overlap(const ThresholdOptions& o) {
  const double rt = th::rt_of_overlap(o.overlap);
  const bool sealed = std::isinf(rt);
  if (o.json) {
    print_json({{"overlap", o.overlap}, {"Rt", number_or_null(rt)}, {"sealed", sealed},
                {"dp_over_D", std::max(0.0, th::throat_diameter_over_D(o.overlap))},
                {"sealing_overlap", th::kSealingOverlap}});
  } else {
    std::cout << fmt::format("Identical spheres overlapping by delta/D = {}\n", o.overlap)
              << fmt::format("  throat d_p/D      {:.6f}\n", std::max(0.0, th::throat_diameter_over_D(o.overlap)))
              << fmt::format("  R_t               {}\n", rt_text(rt))
              << fmt::format("  sealing overlap   {:.6f} (R_t0 = {:.4f} at zero overlap)\n", th::kSealingOverlap, th::kRt0);
  }
  return 0;
}

int run_force(const ThresholdOptions& o) {
  const auto m = material_of(o);
  const double overlap = th::overlap_over_D_from_force(o.force, m, o.diameter);
  const double rt = th::rt_of_overlap(overlap);
  const double e_star = contact::effective_modulus(m, m);
  if (o.json) {
    print_json({{"force", o.force}, {"youngs", o.youngs}, {"poisson", o.poisson}, {"diameter", o.diameter},
                {"effective_modulus", e_star}, {"overlap", overlap}, {"Rt", number_or_null(rt)},
                {"sealed", std::isinf(rt)}});
  } else {
    std::cout << fmt::format("Identical spheres, D = {} m, E = {} Pa, nu = {}, pair force F = {} N\n", o.diameter,
                             o.youngs, o.poisson, o.force)
              << fmt::format("  E* = E/(2(1-nu^2))  {:.6g} Pa\n", e_star)
              << fmt::format("  overlap delta/D     {:.6g}\n", overlap)
              << fmt::format("  R_t                 {}\n", rt_text(rt));
  }
  return 0;
}

int run_target(const ThresholdOptions& o) {
  const double overlap = th::overlap_for_rt(o.target_rt);
  const bool with_material = given(o.youngs_opt);
  const double force = with_material ? th::force_for_rt(o.target_rt, material_of(o), o.diameter) : NAN;
  if (o.json) {
    nlohmann::json j{{"target_Rt", o.target_rt}, {"overlap_limit", overlap}};
    if (with_material) {
      j["force_limit"] = number_or_null(force);
      j["youngs"] = o.youngs;
      j["poisson"] = o.poisson;
      j["diameter"] = o.diameter;
    }
    print_json(j);
    return 0;
  }
  std::cout << fmt::format("Identical spheres: R_t stays at or below {} while\n", o.target_rt);
  if (overlap < 0.0) {
    std::cout << fmt::format("  the spheres keep a gap of at least {:.6g} D (no overlap reaches it: R_t0 = {:.4f})\n",
                             -overlap, th::kRt0);
  } else {
    std::cout << fmt::format("  overlap delta/D <= {:.6g}\n", overlap);
    if (with_material) {
      std::cout << fmt::format("  pair force F <= {:.6g} N (E = {} Pa, nu = {}, D = {} m)\n", force, o.youngs,
                               o.poisson, o.diameter);
    }
  }
  return 0;
}

int run_general_triad(const ThresholdOptions& o) {
  const auto r = parse_number_list(o.radii, 3, "--radii");
  for (double v : r) {
    if (!(v > 0.0)) throw UsageError(fmt::format("--radii: every radius must be positive, got {}", v));
  }
  th::TriadOverlaps t{{r[0], r[1], r[2]}, 0.0, 0.0, 0.0};
  if (given(o.force_opt)) {
    if (given(o.overlaps_opt)) throw UsageError("give either --overlaps or --force with --radii, not both");
    t = th::hertz_triad(t.radii_m, o.force, material_of(o));
  } else if (given(o.overlaps_opt)) {
    const auto d = parse_number_list(o.overlaps, 3, "--overlaps");
    t.overlap12_m = d[0];
    t.overlap13_m = d[1];
    t.overlap23_m = d[2];
  }
  const double reference = given(o.diameter_opt) ? o.diameter : 2.0 * (r[0] + r[1] + r[2]) / 3.0;
  const PlanarThroat throat = th::triad_throat(t);
  const double rt = th::rt_of_triad(t, reference);
  if (o.json) {
    print_json({{"radii", r}, {"overlaps", {t.overlap12_m, t.overlap13_m, t.overlap23_m}},
                {"reference_diameter", reference}, {"status", std::string(to_string(throat.status))},
                {"radius", throat.status == ThroatStatus::open ? number_or_null(throat.signed_radius)
                                                                : nlohmann::json(throat.status == ThroatStatus::sealed ? 0.0 : NAN)},
                {"Rt", number_or_null(rt)}, {"sealed", throat.status == ThroatStatus::sealed},
                {"inside", throat.inside}});
  } else {
    std::cout << fmt::format("Triad of radii {} m, pair overlaps {:.6g}, {:.6g}, {:.6g} m (12, 13, 23)\n",
                             fmt::join(r, ", "), t.overlap12_m, t.overlap13_m, t.overlap23_m)
              << fmt::format("  status           {}\n", to_string(throat.status))
              << fmt::format("  throat radius    {:.9g} m\n", throat.status == ThroatStatus::open ? throat.signed_radius : 0.0)
              << fmt::format("  R_t              {} (reference diameter {} m)\n", rt_text(rt), reference);
  }
  return 0;
}

int run_paper_table(const ThresholdOptions& o) {
  const auto comparisons = study::paper_closed_form_comparisons();
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& c : comparisons) {
      list.push_back({{"id", c.id}, {"description", c.description}, {"paper", c.paper},
                      {"poresift", number_or_null(c.poresift)}, {"tolerance", c.tolerance}, {"agrees", c.agrees()},
                      {"note", c.note}});
    }
    print_json({{"Rt0", th::kRt0}, {"sealing_overlap", th::kSealingOverlap}, {"comparisons", list}});
    return 0;
  }
  std::cout << "Closed-form trapping thresholds of Vyas et al., Sections 2 and 3: the paper beside poresift\n\n";
  std::cout << fmt::format("R_t vs size distribution half-width w (Fig. 2; rigid spheres in contact)\n");
  std::cout << fmt::format("  {:>4} {:>9} {:>9} {:>9} {:>9}\n", "w", "SSS", "LLL", "SLL", "SSL");
  for (double w : {0.0, 0.1, 0.2, 0.3, 0.4, 0.5}) {
    const auto t = th::polydisperse_thresholds(w);
    std::cout << fmt::format("  {:>4.1f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", w, t.sss, t.lll, t.sll, t.ssl);
  }
  std::cout << "\nR_t vs overlap delta/D (Fig. 8; identical spheres)\n";
  for (double d : {0.0, 0.005, 0.01, 0.02, 0.05, 0.1}) {
    std::cout << fmt::format("  delta/D = {:<6} R_t = {}\n", d, rt_text(th::rt_of_overlap(d)));
  }
  std::cout << fmt::format("  sealed from delta/D = {:.6f}\n", th::kSealingOverlap);
  std::cout << "\nR_t vs pair force F (Fig. 9; D = 4 mm, nu = 0.3, E* = E/(2(1 - nu^2)))\n";
  std::cout << fmt::format("  {:>8} {:>10} {:>10} {:>10}\n", "E [GPa]", "F = 1 N", "F = 6 N", "F = 20 N");
  for (double e : {1e8, 5e8, 1e9, 1e10}) {
    std::cout << fmt::format("  {:>8} {:>10} {:>10} {:>10}\n", e / 1e9, rt_text(th::rt_of_force(1.0, {e, 0.3}, 0.004)),
                             rt_text(th::rt_of_force(6.0, {e, 0.3}, 0.004)),
                             rt_text(th::rt_of_force(20.0, {e, 0.3}, 0.004)));
  }
  std::cout << "\nEvery number the paper states, and ours (tolerance: the paper's printed precision)\n";
  int disagreements = 0;
  for (const auto& c : comparisons) {
    std::cout << fmt::format("  {:<8} {:>9.4f} {:>9.4f}  {}  {}\n", c.agrees() ? "agrees" : "DIFFERS", c.paper,
                             c.poresift, c.description, c.note.empty() ? "" : "[" + c.note + "]");
    disagreements += c.agrees() ? 0 : 1;
  }
  std::cout << fmt::format("\n{} of {} numbers agree", comparisons.size() - static_cast<std::size_t>(disagreements),
                           comparisons.size());
  if (disagreements > 0) {
    std::cout << fmt::format("; docs/conventions.md explains {}", disagreements == 1 ? "the one that does not" : "those that do not");
  }
  std::cout << ".\n";
  return 0;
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
  if (given(o.target_opt)) return run_target(o);
  check_material_flags(o, given(o.force_opt));
  if (given(o.w_opt)) return run_polydisperse(o);
  if (given(o.overlap_opt)) return run_overlap(o);
  if (given(o.force_opt)) return run_force(o);
  if (given(o.diameter_opt)) throw UsageError("--diameter is used only with --force, --target-rt or --radii");
  return run_paper_table(o);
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
