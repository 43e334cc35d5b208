// Every number Vyas et al. print for their closed forms (Sections 2 and 3), and the agreement of
// the paper's equations with the general triad throat. The paper's numbers are typed here again,
// independently of src/study/paper_closed_forms.cpp.
#include <gtest/gtest.h>

#include <cmath>

#include "poresift/contact/hertz_thresholds.hpp"
#include "poresift/geometry/thresholds.hpp"
#include "poresift/study/paper_closed_forms.hpp"

using namespace poresift;
using namespace poresift::thresholds;

TEST(PaperSection1, Rt0) {
  EXPECT_NEAR(kRt0, 6.464, 0.0005);
  EXPECT_DOUBLE_EQ(kRt0, std::sqrt(3.0) / (2 - std::sqrt(3.0)));
  // The general triad gives the same.
  EXPECT_NEAR(rt_extreme(ExtremeTriad::SSS, 0.0), kRt0, 1e-13);
}

TEST(PaperSection2, ThresholdsForHalfWidths) {
  EXPECT_NEAR(rt_extreme(ExtremeTriad::SSS, 0.1), 7.182, 0.0005);  // "R_t = 7.182" for w = 0.1
  EXPECT_NEAR(rt_extreme(ExtremeTriad::SSS, 0.2), 8.080, 0.0005);  // Sec. 2.2
  EXPECT_NEAR(rt_extreme(ExtremeTriad::SSS, 0.3), 9.234, 0.0005);  // Sec. 2.2
  EXPECT_NEAR(rt_extreme(ExtremeTriad::SSS, 0.1), 7.2, 0.05);      // Summary: +-10 % gives about 7.2
  // "R = 7 is never trapped in a monodisperse bed, but can be for w = 0.1."
  EXPECT_LT(kRt0, 7.0);
  EXPECT_GT(rt_extreme(ExtremeTriad::SSS, 0.1), 7.0);
}

TEST(PaperSection2, PaperEquationsAgreeWithTheGeneralTriad) {
  for (double w = 0.0; w <= 0.9; w += 0.01) {
    for (auto triad : kExtremeTriads) {
      const double geometric = rt_extreme(triad, w);
      const double paper = rt_extreme_closed_form(triad, w);
      ASSERT_NEAR(geometric, paper, 1e-12 * paper) << to_string(triad) << " w = " << w;
    }
  }
}

TEST(PaperSection2, SssAndLllBoundTheMixedTriads) {
  // "SSS and LLL determine the largest and the smallest values of R_t."
  for (double w = 0.01; w <= 0.5; w += 0.01) {
    const auto t = polydisperse_thresholds(w);
    EXPECT_GT(t.sss, t.ssl);
    EXPECT_GT(t.ssl, t.sll);
    EXPECT_GT(t.sll, t.lll);
  }
}

TEST(PaperSection3, OverlapFormulaAgreesWithTheGeneralTriad) {
  for (double d = 0.0; d < 0.13; d += 0.001) {
    const double geometric = rt_extreme(ExtremeTriad::SSS, 0.0, d);
    ASSERT_NEAR(geometric, rt_of_overlap(d), 1e-11 * rt_of_overlap(d)) << "delta/D = " << d;
    ASSERT_NEAR(throat_diameter_over_D(d), 1.0 / rt_of_overlap(d), 1e-15);
  }
}

TEST(PaperSection3, OverlapNumbers) {
  EXPECT_NEAR(rt_of_overlap(0.02), 7.6, 0.05);    // "with delta/D = 0.02 the threshold rises to 7.6"
  EXPECT_NEAR(rt_of_overlap(0.01), 7.0, 0.05);    // "an overlap of 1 % increases R_t to nearly 7"
  EXPECT_LT(rt_of_overlap(0.01), 7.0);            // ... nearly, not quite
  EXPECT_NEAR(kSealingOverlap, 0.134, 0.0005);    // "R_t diverges at delta/D = 0.134"
  EXPECT_TRUE(std::isinf(rt_of_overlap(kSealingOverlap)));
  EXPECT_TRUE(std::isinf(rt_extreme(ExtremeTriad::SSS, 0.0, kSealingOverlap + 1e-9)));
  EXPECT_TRUE(std::isfinite(rt_extreme(ExtremeTriad::SSS, 0.0, kSealingOverlap - 1e-9)));
  // Summary: "limiting the overlap to 1 % or less assures that R_t does not exceed 7."
  EXPECT_GT(overlap_for_rt(7.0), 0.01);
  EXPECT_NEAR(overlap_for_rt(7.0), 0.01, 0.0005);
}

TEST(PaperSection3, InverseQuestions) {
  for (double rt : {6.5, 7.0, 8.0, 10.0, 50.0}) {
    EXPECT_NEAR(rt_of_overlap(overlap_for_rt(rt)), rt, 1e-12 * rt);
    const contact::ElasticMaterial m{1e9, 0.3};
    EXPECT_NEAR(rt_of_force(force_for_rt(rt, m, 0.004), m, 0.004), rt, 1e-11 * rt);
  }
  EXPECT_LT(overlap_for_rt(6.0), 0.0);  // below R_t0 only a gap widens the throat enough
  EXPECT_TRUE(std::isnan(force_for_rt(6.0, {1e9, 0.3}, 0.004)));
}

TEST(PaperSection3, HertzExampleAtTenGigapascal) {
  // "for E = 10 GPa, at F = 6 N, the trapping threshold is R_t = 6.57" (D = 4 mm, nu = 0.3).
  // Reproduced with E* = E/(2(1 - nu^2)) (Eq. 9 for two spheres); the E/(1 - nu^2) written
  // under Eq. 11 would give 6.53 (docs/conventions.md).
  EXPECT_NEAR(rt_of_force(6.0, {1e10, 0.3}, 0.004), 6.57, 0.005);
  const double written = rt_of_overlap(std::pow(1.5 * 6.0 / (1e10 / 0.91 * 0.004 * 0.004), 2.0 / 3.0));
  EXPECT_GT(std::abs(written - 6.57), 0.03);
}

TEST(PaperSection3, HertzExampleAtAHundredMegapascalIsNotReproducedByAnyConvention) {
  // The paper says 9.84 for E = 0.1 GPa. Eq. 9 for two spheres gives 9.97; E/(1 - nu^2) gives
  // 8.31. The paper's value is R_t at F = 5.78 N instead of 6 N; documented as a discrepancy.
  const double ours = rt_of_force(6.0, {1e8, 0.3}, 0.004);
  EXPECT_NEAR(ours, 9.974, 0.0005);
  EXPECT_GT(std::abs(ours - 9.84), 0.1);
  EXPECT_NEAR(rt_of_force(5.78, {1e8, 0.3}, 0.004), 9.84, 0.005);
}

TEST(PaperSection3, MeanOverlapsOfTheCompressedBedsGiveThePrintedThresholds) {
  // Sec. 3.3: (stated mean delta/D, R_t the paper derives from it by Eq. 7). The overlaps are
  // printed rounded ("about 3 %"), so compare the overlap that gives the printed R_t with the
  // printed overlap, to the precision the paper prints it with.
  struct Case { double overlap, precision, rt; };
  for (const Case c : {Case{0.03, 0.005, 8.34}, Case{0.01, 0.005, 7.02}, Case{0.0065, 0.00005, 6.79},
                       Case{0.0015, 0.00005, 6.54}, Case{0.007, 0.0005, 6.80}, Case{0.030, 0.0005, 8.29},
                       Case{0.047, 0.0005, 9.91}}) {
    // The R_t is printed to 0.01: carry that half unit into overlap too.
    const double d_overlap_d_rt = (overlap_for_rt(c.rt + 0.005) - overlap_for_rt(c.rt - 0.005)) / 2;
    EXPECT_NEAR(overlap_for_rt(c.rt), c.overlap, c.precision + d_overlap_d_rt) << "R_t = " << c.rt;
  }
}

TEST(PaperSection3, PolydispersityAndOverlapTogether) {
  // With both, the threshold exceeds each effect alone, and at w = 0 reduces to Eq. 7.
  const double both = rt_extreme(ExtremeTriad::SSS, 0.2, 0.01);
  EXPECT_GT(both, rt_extreme(ExtremeTriad::SSS, 0.2));
  EXPECT_GT(both, rt_of_overlap(0.01));
  // An SSS triad is an identical triad of diameter (1 - w) D: Eq. 7 in its own units.
  EXPECT_NEAR(both, rt_of_overlap(0.01 / 0.8) / 0.8, 1e-12 * both);
}

TEST(PaperComparisons, EveryStatedNumberAgreesExceptTheDocumentedOne) {
  int differs = 0;
  for (const auto& c : study::paper_closed_form_comparisons()) {
    if (c.id == "Rt_F6N_E0.1GPa") {
      EXPECT_FALSE(c.agrees());
      EXPECT_FALSE(c.note.empty());
      ++differs;
    } else {
      EXPECT_TRUE(c.agrees()) << c.id << ": paper " << c.paper << " poresift " << c.poresift;
    }
  }
  EXPECT_EQ(differs, 1);
}
