#include "poresift/study/threshold_curves.hpp"

#include <cmath>

#include "poresift/contact/hertz_thresholds.hpp"
#include "poresift/geometry/thresholds.hpp"

namespace poresift::study {
namespace {
double lerp_grid(double lo, double hi, int i, int n) { return n > 1 ? lo + (hi - lo) * i / (n - 1) : lo; }
}  // namespace

Table rt_vs_w(double w_max, int points) {
  using thresholds::ExtremeTriad;
  Table t{{"w", "SSS", "LLL", "SLL", "SSL", "SSS_eq", "LLL_eq", "SLL_eq", "SSL_eq"}, {}};
  for (int i = 0; i < points; ++i) {
    const double w = lerp_grid(0.0, w_max, i, points);
    std::vector<double> row{w};
    for (auto triad : thresholds::kExtremeTriads) row.push_back(thresholds::rt_extreme(triad, w));
    for (auto triad : thresholds::kExtremeTriads) row.push_back(thresholds::rt_extreme_closed_form(triad, w));
    t.rows.push_back(std::move(row));
  }
  return t;
}

Table rt_vs_overlap(double overlap_max, int points) {
  Table t{{"overlap_over_D", "dp_over_D", "Rt"}, {}};
  for (int i = 0; i < points; ++i) {
    const double d = lerp_grid(0.0, overlap_max, i, points);
    t.rows.push_back({d, thresholds::throat_diameter_over_D(d), thresholds::rt_of_overlap(d)});
  }
  return t;
}

Table rt_vs_force(const ForceCurveSpec& spec) {
  Table t{{"youngs_pa", "force_n", "overlap_over_D", "Rt"}, {}};
  const double log_lo = std::log10(spec.force_min_n);
  const double log_hi = std::log10(spec.force_max_n);
  for (double e : spec.youngs_moduli_pa) {
    const contact::ElasticMaterial material{e, spec.poisson_ratio};
    for (int i = 0; i < spec.points_per_modulus; ++i) {
      const double f = std::pow(10.0, lerp_grid(log_lo, log_hi, i, spec.points_per_modulus));
      const double d = thresholds::overlap_over_D_from_force(f, material, spec.diameter_m);
      t.rows.push_back({e, f, d, thresholds::rt_of_overlap(d)});
    }
  }
  return t;
}

}  // namespace poresift::study
