#include "poresift/study/threshold_tables.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "poresift/contact/hertz_thresholds.hpp"

namespace poresift::study {

namespace th = thresholds;

ExtremeTriadThresholds extreme_triad_thresholds(double w, std::optional<double> overlap_over_D) {
  ExtremeTriadThresholds out;
  out.w = w;
  out.overlap_over_D = overlap_over_D;
  const auto t = th::polydisperse_thresholds(w, overlap_over_D.value_or(0.0));
  for (std::size_t i = 0; i < th::kExtremeTriads.size(); ++i) {
    out.rt[i] = t.of(th::kExtremeTriads[i]);
    out.paper_equation[i] = overlap_over_D ? NAN : th::rt_extreme_closed_form(th::kExtremeTriads[i], w);
  }
  return out;
}

PressedExtremeTriads pressed_extreme_triads(double w, double force_n, const contact::ElasticMaterial& material,
                                            double diameter_m) {
  PressedExtremeTriads out{w, force_n, material, diameter_m, {}, {}};
  for (std::size_t i = 0; i < th::kExtremeTriads.size(); ++i) {
    const auto d = th::diameters_over_D(th::kExtremeTriads[i], w);
    out.triads[i] = th::hertz_triad({0.5 * d[0] * diameter_m, 0.5 * d[1] * diameter_m, 0.5 * d[2] * diameter_m}, force_n,
                                    material);
    out.rt[i] = th::rt_of_triad(out.triads[i], diameter_m);
  }
  return out;
}

OverlapThreshold overlap_threshold(double overlap_over_D) {
  const double rt = th::rt_of_overlap(overlap_over_D);
  return {overlap_over_D, std::max(0.0, th::throat_diameter_over_D(overlap_over_D)), rt, std::isinf(rt)};
}

ForceThreshold force_threshold(double force_n, const contact::ElasticMaterial& material, double diameter_m) {
  const double overlap = th::overlap_over_D_from_force(force_n, material, diameter_m);
  return {force_n, material, diameter_m, contact::effective_modulus(material, material), overlap, th::rt_of_overlap(overlap)};
}

TargetLimits target_limits(double target_rt, std::optional<contact::ElasticMaterial> material, double diameter_m) {
  TargetLimits out{target_rt, th::overlap_for_rt(target_rt), material, diameter_m, NAN};
  if (material) out.force_limit_n = th::force_for_rt(target_rt, *material, diameter_m);
  return out;
}

GeneralTriadThreshold general_triad_threshold(const th::TriadOverlaps& triad, std::optional<double> reference_diameter_m) {
  const auto& r = triad.radii_m;
  const double reference = reference_diameter_m.value_or(2.0 * (r[0] + r[1] + r[2]) / 3.0);
  return {triad, reference, th::triad_throat(triad), th::rt_of_triad(triad, reference)};
}

GeneralTriadThreshold pressed_triad_threshold(const std::array<double, 3>& radii_m, double force_n,
                                              const contact::ElasticMaterial& material,
                                              std::optional<double> reference_diameter_m) {
  return general_triad_threshold(th::hertz_triad(radii_m, force_n, material), reference_diameter_m);
}

PaperThresholdTables paper_threshold_tables() {
  PaperThresholdTables out;
  for (double w : {0.0, 0.1, 0.2, 0.3, 0.4, 0.5}) out.rt_vs_w.push_back(th::polydisperse_thresholds(w));
  for (double d : {0.0, 0.005, 0.01, 0.02, 0.05, 0.1}) out.rt_vs_overlap.push_back({d, th::rt_of_overlap(d)});
  for (double e : {1e8, 5e8, 1e9, 1e10}) {
    PaperThresholdTables::ForceRow row{e, {}};
    for (std::size_t k = 0; k < out.forces_n.size(); ++k)
      row.rt[k] = th::rt_of_force(out.forces_n[k], {e, out.poisson_ratio}, out.diameter_m);
    out.rt_vs_force.push_back(row);
  }
  out.comparisons = paper_closed_form_comparisons();
  return out;
}

}  // namespace poresift::study
