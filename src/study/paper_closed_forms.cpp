#include "poresift/study/paper_closed_forms.hpp"

#include <cmath>

#include "poresift/contact/hertz_thresholds.hpp"
#include "poresift/geometry/thresholds.hpp"

namespace poresift::study {
namespace {

using thresholds::ExtremeTriad;

// Half a unit in the last digit of a number printed with `decimals` decimals.
double half_unit(int decimals) { return 0.5 * std::pow(10.0, -decimals); }

// R_t from a rounded overlap: the tolerance carries the rounding of the overlap through Eq. 7.
PaperComparison overlap_case(const std::string& id, const std::string& where, double overlap_stated,
                             int overlap_percent_decimals, double rt_paper, int rt_decimals) {
  const double d_overlap = half_unit(overlap_percent_decimals) / 100.0;
  const double rt = thresholds::rt_of_overlap(overlap_stated);
  const double slope = (thresholds::rt_of_overlap(overlap_stated + d_overlap) -
                        thresholds::rt_of_overlap(overlap_stated - d_overlap)) / 2.0;
  return {id, where, rt_paper, rt, std::abs(slope) + half_unit(rt_decimals), ""};
}

}  // namespace

bool PaperComparison::agrees() const noexcept { return std::abs(paper - poresift) <= tolerance; }

std::vector<PaperComparison> paper_closed_form_comparisons() {
  std::vector<PaperComparison> out;
  out.push_back({"Rt0", "R_t0 = sqrt(3)/(2 - sqrt(3)), three identical touching spheres (Sec. 1)", 6.464,
                 thresholds::kRt0, half_unit(3), ""});
  out.push_back({"Rt_w0.1_SSS", "R_t for w = 0.1, SSS triad (Sec. 2, Eq. 1)", 7.182,
                 thresholds::rt_extreme(ExtremeTriad::SSS, 0.1), half_unit(3), ""});
  out.push_back({"Rt_w0.2_SSS", "R_t for w = 0.2, SSS triad (Sec. 2.2)", 8.080,
                 thresholds::rt_extreme(ExtremeTriad::SSS, 0.2), half_unit(3), ""});
  out.push_back({"Rt_w0.3_SSS", "R_t for w = 0.3, SSS triad (Sec. 2.2)", 9.234,
                 thresholds::rt_extreme(ExtremeTriad::SSS, 0.3), half_unit(3), ""});
  out.push_back({"Rt_pm10pct", "a +-10 % size variation raises R_t to about 7.2 (Summary)", 7.2,
                 thresholds::rt_extreme(ExtremeTriad::SSS, 0.1), half_unit(1), ""});
  out.push_back({"Rt_overlap0.02", "R_t at delta/D = 0.02 (Sec. 3, Eq. 7)", 7.6, thresholds::rt_of_overlap(0.02),
                 half_unit(1), ""});
  out.push_back({"Rt_overlap0.01", "an overlap of 1 % raises R_t to nearly 7 (Sec. 3)", 7.0,
                 thresholds::rt_of_overlap(0.01), 0.05, "'nearly 7' read as 7.0 +- 0.05"});
  out.push_back({"sealing_overlap", "R_t diverges at delta/D = (2 - sqrt(3))/2 (Sec. 3)", 0.134,
                 thresholds::kSealingOverlap, half_unit(3), ""});
  out.push_back({"overlap_limit_Rt7", "limiting the overlap to 1 % keeps R_t below 7 (Summary)", 0.01,
                 thresholds::overlap_for_rt(7.0), half_unit(2),
                 "the exact limit is 1.03 %: 1 % is the rounded rule of thumb"});

  const double diameter = 0.004;
  const double poisson = 0.3;
  out.push_back({"Rt_F6N_E10GPa", "R_t at F = 6 N, E = 10 GPa, D = 4 mm, nu = 0.3 (Sec. 3.1)", 6.57,
                 thresholds::rt_of_force(6.0, {1e10, poisson}, diameter), half_unit(2),
                 "reproduced only with E* = E/(2(1 - nu^2)), Eq. 9 for two spheres; the E/(1 - nu^2) "
                 "the paper writes gives 6.53 (docs/conventions.md)"});
  out.push_back({"Rt_F6N_E0.1GPa", "R_t at F = 6 N, E = 0.1 GPa, D = 4 mm, nu = 0.3 (Sec. 3.1)", 9.84,
                 thresholds::rt_of_force(6.0, {1e8, poisson}, diameter), half_unit(2),
                 "no E* convention gives 9.84: E/(2(1 - nu^2)) gives 9.97, E/(1 - nu^2) gives 8.31; 9.84 is "
                 "R_t at F = 5.78 N, probably read off Fig. 9 (docs/conventions.md)"});

  // Sec. 3.3: mean overlaps of the compressed beds and the R_t the paper derives from them.
  out.push_back(overlap_case("Rt_meanoverlap_E0.1GPa_P1e3", "R_t from mean delta/D ~ 3 % (E = 0.1 GPa, P = 1e3 Pa)",
                             0.03, 0, 8.34, 2));
  out.push_back(overlap_case("Rt_meanoverlap_E0.5GPa_P1e3", "R_t from mean delta/D ~ 1 % (E = 0.5 GPa, P = 1e3 Pa)",
                             0.01, 0, 7.02, 2));
  out.push_back(overlap_case("Rt_meanoverlap_E1GPa_P1e3", "R_t from mean delta/D ~ 0.65 % (E = 1 GPa, P = 1e3 Pa)",
                             0.0065, 2, 6.79, 2));
  out.push_back(overlap_case("Rt_meanoverlap_E10GPa_P1e3", "R_t from mean delta/D ~ 0.15 % (E = 10 GPa, P = 1e3 Pa)",
                             0.0015, 2, 6.54, 2));
  out.push_back(overlap_case("Rt_meanoverlap_E10GPa_P1e4", "R_t from mean delta/D ~ 0.7 % (E = 10 GPa, P = 1e4 Pa)",
                             0.007, 1, 6.80, 2));
  out.push_back(overlap_case("Rt_meanoverlap_E1GPa_P1e4", "R_t from mean delta/D ~ 3.0 % (E = 1 GPa, P = 1e4 Pa)",
                             0.030, 1, 8.29, 2));
  out.push_back(overlap_case("Rt_meanoverlap_E0.5GPa_P1e4", "R_t from mean delta/D ~ 4.7 % (E = 0.5 GPa, P = 1e4 Pa)",
                             0.047, 1, 9.91, 2));
  return out;
}

}  // namespace poresift::study
