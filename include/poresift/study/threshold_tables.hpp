#pragma once
// What `poresift threshold` answers, question by question, as numbers: the closed forms of
// geometry/thresholds.hpp and contact/hertz_thresholds.hpp applied to the options of one mode.
// io/threshold_output.hpp writes each answer as the command's JSON object or its table; the
// command maps its options onto these functions and prints.
#include <array>
#include <optional>
#include <vector>

#include "poresift/contact/hertz.hpp"
#include "poresift/geometry/thresholds.hpp"
#include "poresift/geometry/triad.hpp"
#include "poresift/study/paper_closed_forms.hpp"

namespace poresift::study {

// --w W [--overlap X]: the four extreme triads (thresholds::kExtremeTriads order), every pair
// overlapping by X D when an overlap is given.
struct ExtremeTriadThresholds {
  double w = 0.0;
  std::optional<double> overlap_over_D;
  std::array<double, 4> rt{};              // the general triad throat (+inf: sealed)
  std::array<double, 4> paper_equation{};  // Eqs. 1, 2, 4, 5 (touching spheres; with an overlap, NaN)
};
ExtremeTriadThresholds extreme_triad_thresholds(double w, std::optional<double> overlap_over_D = std::nullopt);

// --w W --force F: each pair of each extreme triad pressed by F, with its own Hertz overlap.
struct PressedExtremeTriads {
  double w = 0.0;
  double force_n = 0.0;
  contact::ElasticMaterial material;
  double diameter_m = 0.0;
  std::array<thresholds::TriadOverlaps, 4> triads{};  // radii and the pairs' overlaps, m
  std::array<double, 4> rt{};
};
PressedExtremeTriads pressed_extreme_triads(double w, double force_n, const contact::ElasticMaterial& material,
                                            double diameter_m);

// --overlap X: identical spheres overlapping by X D.
struct OverlapThreshold {
  double overlap_over_D = 0.0;
  double dp_over_D = 0.0;  // the throat, 0 once sealed
  double rt = 0.0;
  bool sealed = false;
};
OverlapThreshold overlap_threshold(double overlap_over_D);

// --force F: identical spheres pressed by F (Hertz).
struct ForceThreshold {
  double force_n = 0.0;
  contact::ElasticMaterial material;
  double diameter_m = 0.0;
  double effective_modulus_pa = 0.0;
  double overlap_over_D = 0.0;
  double rt = 0.0;
};
ForceThreshold force_threshold(double force_n, const contact::ElasticMaterial& material, double diameter_m);

// --target-rt R: the overlap (and, with a material, the force) that keeps R_t <= R.
struct TargetLimits {
  double target_rt = 0.0;
  double overlap_limit = 0.0;  // negative: a gap is needed
  std::optional<contact::ElasticMaterial> material;
  double diameter_m = 0.0;
  double force_limit_n = 0.0;  // with a material (non-finite where no force reaches it)
};
TargetLimits target_limits(double target_rt, std::optional<contact::ElasticMaterial> material, double diameter_m);

// --radii R1,R2,R3: any triad, its pair overlaps given or from a pair force (Hertz), R_t against
// the reference diameter (default: the mean diameter).
struct GeneralTriadThreshold {
  thresholds::TriadOverlaps triad;
  double reference_diameter_m = 0.0;
  PlanarThroat throat;
  double rt = 0.0;
};
GeneralTriadThreshold general_triad_threshold(const thresholds::TriadOverlaps& triad,
                                              std::optional<double> reference_diameter_m = std::nullopt);
GeneralTriadThreshold pressed_triad_threshold(const std::array<double, 3>& radii_m, double force_n,
                                              const contact::ElasticMaterial& material,
                                              std::optional<double> reference_diameter_m = std::nullopt);

// No options: Figs. 2, 8 and 9 in a few rows, and every closed-form number the paper states.
struct PaperThresholdTables {
  std::vector<thresholds::PolydisperseThresholds> rt_vs_w;  // w = 0, 0.1, ..., 0.5
  struct OverlapRow {
    double overlap_over_D = 0.0;
    double rt = 0.0;
  };
  std::vector<OverlapRow> rt_vs_overlap;  // delta/D = 0 ... 0.1
  std::array<double, 3> forces_n{1.0, 6.0, 20.0};
  double poisson_ratio = 0.3;
  double diameter_m = 0.004;
  struct ForceRow {
    double youngs_modulus_pa = 0.0;
    std::array<double, 3> rt{};  // at forces_n
  };
  std::vector<ForceRow> rt_vs_force;  // E = 0.1, 0.5, 1, 10 GPa
  std::vector<PaperComparison> comparisons;
};
PaperThresholdTables paper_threshold_tables();

}  // namespace poresift::study
