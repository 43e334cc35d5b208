#include "poresift/io/threshold_output.hpp"

#include <cmath>
#include <cstddef>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "json_support.hpp"

namespace poresift::io {
namespace {

namespace th = thresholds;
using detail::number_or_null;

std::string rt_text(double rt) {
  if (std::isinf(rt)) return "sealed";
  if (std::isnan(rt)) return "-";
  return fmt::format("{:.4f}", rt);
}

std::string triad_name(std::size_t i) { return std::string(th::to_string(th::kExtremeTriads[i])); }

}  // namespace

std::string threshold_json(const study::ExtremeTriadThresholds& a) {
  nlohmann::json j{{"w", a.w}, {"Rt0", th::kRt0}};
  if (a.overlap_over_D) j["overlap"] = *a.overlap_over_D;
  for (std::size_t i = 0; i < a.rt.size(); ++i) j[triad_name(i)] = number_or_null(a.rt[i]);
  if (!a.overlap_over_D) {
    nlohmann::json eq;
    for (std::size_t i = 0; i < a.rt.size(); ++i) eq[triad_name(i)] = a.paper_equation[i];
    j["paper_equations"] = eq;
  }
  return j.dump();
}

std::string threshold_table(const study::ExtremeTriadThresholds& a) {
  const bool paper = !a.overlap_over_D;
  std::string s = fmt::format("Trapping thresholds R_t = D/d_p for size distribution half-width w = {}", a.w);
  if (!paper) s += fmt::format(", every pair overlapping by delta/D = {}", *a.overlap_over_D);
  s += fmt::format("\n(R_t0 = {:.4f}; S = (1 - w) D, L = (1 + w) D)\n", th::kRt0);
  s += fmt::format("  {:<5} {:>10}", "triad", "R_t");
  if (paper) s += fmt::format(" {:>14}", "paper's Eq.");
  s += '\n';
  for (std::size_t i = 0; i < a.rt.size(); ++i) {
    s += fmt::format("  {:<5} {:>10}", triad_name(i), rt_text(a.rt[i]));
    if (paper) s += fmt::format(" {:>14.4f}", a.paper_equation[i]);
    s += '\n';
  }
  return s;
}

std::string threshold_json(const study::PressedExtremeTriads& a) {
  nlohmann::json j{{"w", a.w}, {"Rt0", th::kRt0}, {"force", a.force_n}, {"youngs", a.material.youngs_modulus_pa},
                   {"poisson", a.material.poisson_ratio}, {"diameter", a.diameter_m}};
  for (std::size_t i = 0; i < a.rt.size(); ++i) j[triad_name(i)] = number_or_null(a.rt[i]);
  return j.dump();
}

std::string threshold_table(const study::PressedExtremeTriads& a) {
  std::string s = fmt::format("Trapping thresholds R_t = D/d_p, half-width w = {}, pair force F = {} N\n"
                              "(E = {} Pa, nu = {}, D = {} m; R_t0 = {:.4f})\n",
                              a.w, a.force_n, a.material.youngs_modulus_pa, a.material.poisson_ratio, a.diameter_m, th::kRt0);
  for (std::size_t i = 0; i < a.rt.size(); ++i) {
    const auto& t = a.triads[i];
    s += fmt::format("  {:<4} {:>10}   pair overlaps delta/D = {:.4g}, {:.4g}, {:.4g}\n", triad_name(i), rt_text(a.rt[i]),
                     t.overlap12_m / a.diameter_m, t.overlap13_m / a.diameter_m, t.overlap23_m / a.diameter_m);
  }
  return s;
}

std::string threshold_json(const study::OverlapThreshold& a) {
  const nlohmann::json j{{"overlap", a.overlap_over_D}, {"Rt", number_or_null(a.rt)}, {"sealed", a.sealed},
                         {"dp_over_D", a.dp_over_D}, {"sealing_overlap", th::kSealingOverlap}};
  return j.dump();
}

std::string threshold_table(const study::OverlapThreshold& a) {
  return fmt::format("Identical spheres overlapping by delta/D = {}\n", a.overlap_over_D) +
         fmt::format("  throat d_p/D      {:.6f}\n", a.dp_over_D) + fmt::format("  R_t               {}\n", rt_text(a.rt)) +
         fmt::format("  sealing overlap   {:.6f} (R_t0 = {:.4f} at zero overlap)\n", th::kSealingOverlap, th::kRt0);
}

std::string threshold_json(const study::ForceThreshold& a) {
  const nlohmann::json j{{"force", a.force_n}, {"youngs", a.material.youngs_modulus_pa}, {"poisson", a.material.poisson_ratio},
                         {"diameter", a.diameter_m}, {"effective_modulus", a.effective_modulus_pa},
                         {"overlap", a.overlap_over_D}, {"Rt", number_or_null(a.rt)}, {"sealed", std::isinf(a.rt)}};
  return j.dump();
}

std::string threshold_table(const study::ForceThreshold& a) {
  return fmt::format("Identical spheres, D = {} m, E = {} Pa, nu = {}, pair force F = {} N\n", a.diameter_m,
                     a.material.youngs_modulus_pa, a.material.poisson_ratio, a.force_n) +
         fmt::format("  E* = E/(2(1-nu^2))  {:.6g} Pa\n", a.effective_modulus_pa) +
         fmt::format("  overlap delta/D     {:.6g}\n", a.overlap_over_D) + fmt::format("  R_t                 {}\n", rt_text(a.rt));
}

std::string threshold_json(const study::TargetLimits& a) {
  nlohmann::json j{{"target_Rt", a.target_rt}, {"overlap_limit", a.overlap_limit}};
  if (a.material) {
    j["force_limit"] = number_or_null(a.force_limit_n);
    j["youngs"] = a.material->youngs_modulus_pa;
    j["poisson"] = a.material->poisson_ratio;
    j["diameter"] = a.diameter_m;
  }
  return j.dump();
}

std::string threshold_table(const study::TargetLimits& a) {
  std::string s = fmt::format("Identical spheres: R_t stays at or below {} while\n", a.target_rt);
  if (a.overlap_limit < 0.0) {
    s += fmt::format("  the spheres keep a gap of at least {:.6g} D (no overlap reaches it: R_t0 = {:.4f})\n", -a.overlap_limit,
                     th::kRt0);
  } else {
    s += fmt::format("  overlap delta/D <= {:.6g}\n", a.overlap_limit);
    if (a.material)
      s += fmt::format("  pair force F <= {:.6g} N (E = {} Pa, nu = {}, D = {} m)\n", a.force_limit_n,
                       a.material->youngs_modulus_pa, a.material->poisson_ratio, a.diameter_m);
  }
  return s;
}

std::string threshold_json(const study::GeneralTriadThreshold& a) {
  const auto& t = a.triad;
  const PlanarThroat& throat = a.throat;
  const nlohmann::json j{
      {"radii", t.radii_m},
      {"overlaps", {t.overlap12_m, t.overlap13_m, t.overlap23_m}},
      {"reference_diameter", a.reference_diameter_m},
      {"status", std::string(to_string(throat.status))},
      {"radius", throat.status == ThroatStatus::open ? number_or_null(throat.signed_radius)
                                                     : nlohmann::json(throat.status == ThroatStatus::sealed ? 0.0 : NAN)},
      {"Rt", number_or_null(a.rt)},
      {"sealed", throat.status == ThroatStatus::sealed},
      {"inside", throat.inside}};
  return j.dump();
}

std::string threshold_table(const study::GeneralTriadThreshold& a) {
  const auto& t = a.triad;
  return fmt::format("Triad of radii {} m, pair overlaps {:.6g}, {:.6g}, {:.6g} m (12, 13, 23)\n", fmt::join(t.radii_m, ", "),
                     t.overlap12_m, t.overlap13_m, t.overlap23_m) +
         fmt::format("  status           {}\n", to_string(a.throat.status)) +
         fmt::format("  throat radius    {:.9g} m\n", a.throat.status == ThroatStatus::open ? a.throat.signed_radius : 0.0) +
         fmt::format("  R_t              {} (reference diameter {} m)\n", rt_text(a.rt), a.reference_diameter_m);
}

std::string threshold_json(const study::PaperThresholdTables& tables) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& c : tables.comparisons)
    list.push_back({{"id", c.id}, {"description", c.description}, {"paper", c.paper}, {"poresift", number_or_null(c.poresift)},
                    {"tolerance", c.tolerance}, {"agrees", c.agrees()}, {"note", c.note}});
  const nlohmann::json j{{"Rt0", th::kRt0}, {"sealing_overlap", th::kSealingOverlap}, {"comparisons", list}};
  return j.dump();
}

std::string threshold_table(const study::PaperThresholdTables& tables) {
  std::string s = "Closed-form trapping thresholds of Vyas et al., Sections 2 and 3: the paper beside poresift\n\n";
  s += "R_t vs size distribution half-width w (Fig. 2; rigid spheres in contact)\n";
  s += fmt::format("  {:>4} {:>9} {:>9} {:>9} {:>9}\n", "w", "SSS", "LLL", "SLL", "SSL");
  for (const auto& t : tables.rt_vs_w)
    s += fmt::format("  {:>4.1f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", t.w, t.sss, t.lll, t.sll, t.ssl);
  s += "\nR_t vs overlap delta/D (Fig. 8; identical spheres)\n";
  for (const auto& r : tables.rt_vs_overlap) s += fmt::format("  delta/D = {:<6} R_t = {}\n", r.overlap_over_D, rt_text(r.rt));
  s += fmt::format("  sealed from delta/D = {:.6f}\n", th::kSealingOverlap);
  s += fmt::format("\nR_t vs pair force F (Fig. 9; D = {:g} mm, nu = {}, E* = E/(2(1 - nu^2)))\n", tables.diameter_m * 1e3,
                   tables.poisson_ratio);
  s += fmt::format("  {:>8} {:>10} {:>10} {:>10}\n", "E [GPa]", fmt::format("F = {:g} N", tables.forces_n[0]),
                   fmt::format("F = {:g} N", tables.forces_n[1]), fmt::format("F = {:g} N", tables.forces_n[2]));
  for (const auto& r : tables.rt_vs_force)
    s += fmt::format("  {:>8} {:>10} {:>10} {:>10}\n", r.youngs_modulus_pa / 1e9, rt_text(r.rt[0]), rt_text(r.rt[1]),
                     rt_text(r.rt[2]));
  s += "\nEvery number the paper states, and ours (tolerance: the paper's printed precision)\n";
  std::size_t disagreements = 0;
  for (const auto& c : tables.comparisons) {
    s += fmt::format("  {:<8} {:>9.4f} {:>9.4f}  {}  {}\n", c.agrees() ? "agrees" : "DIFFERS", c.paper, c.poresift,
                     c.description, c.note.empty() ? "" : "[" + c.note + "]");
    disagreements += c.agrees() ? 0 : 1;
  }
  s += fmt::format("\n{} of {} numbers agree", tables.comparisons.size() - disagreements, tables.comparisons.size());
  if (disagreements > 0)
    s += fmt::format("; docs/conventions.md explains {}", disagreements == 1 ? "the one that does not" : "those that do not");
  s += ".\n";
  return s;
}

}  // namespace poresift::io
