// study/threshold_tables.hpp (what `poresift threshold` answers) against closed forms known
// independently, and io/threshold_output.hpp's shapes of them.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "poresift/io/threshold_output.hpp"
#include "poresift/study/threshold_tables.hpp"

using namespace poresift;

namespace {
// Three touching equal spheres of radius R: the inner Apollonius circle has radius
// (2/sqrt(3) - 1) R, so R_t = D/d_p = 1/(2/sqrt(3) - 1).
const double kApollonius = 2.0 / std::sqrt(3.0) - 1.0;  // 0.1547...
}  // namespace

TEST(ThresholdTables, MonodisperseIsTheApolloniusCircle) {
  const auto a = study::extreme_triad_thresholds(0.0);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(a.rt[i], 1.0 / kApollonius, 1e-12) << i;
    EXPECT_NEAR(a.paper_equation[i], 1.0 / kApollonius, 1e-12) << i;
  }
  EXPECT_NEAR(kApollonius, 0.1547, 1e-4);
  const auto equal = study::general_triad_threshold({{1.0, 1.0, 1.0}, 0.0, 0.0, 0.0});
  EXPECT_EQ(equal.reference_diameter_m, 2.0);  // the mean diameter
  EXPECT_NEAR(equal.throat.signed_radius, kApollonius, 1e-12);
  EXPECT_NEAR(equal.rt, 1.0 / kApollonius, 1e-12);
  const auto touching = study::overlap_threshold(0.0);
  EXPECT_NEAR(touching.rt, thresholds::kRt0, 1e-12);
  EXPECT_NEAR(touching.dp_over_D, kApollonius, 1e-12);  // d_p / D = rho / R
  EXPECT_FALSE(touching.sealed);
}

TEST(ThresholdTables, OverlapSealsAndTheInverseQuestionsInvert) {
  const auto sealed = study::overlap_threshold(0.2);
  EXPECT_TRUE(sealed.sealed);
  EXPECT_EQ(sealed.dp_over_D, 0.0);
  const auto limits = study::target_limits(7.0, contact::ElasticMaterial{1e9, 0.3}, 0.004);
  EXPECT_NEAR(thresholds::rt_of_overlap(limits.overlap_limit), 7.0, 1e-9);
  const auto pressed = study::force_threshold(limits.force_limit_n, {1e9, 0.3}, 0.004);
  EXPECT_NEAR(pressed.rt, 7.0, 1e-6);
  EXPECT_TRUE(std::isnan(study::target_limits(7.0, std::nullopt, 0.004).force_limit_n));
  // With an overlap the paper's equations (touching spheres) do not apply.
  EXPECT_TRUE(std::isnan(study::extreme_triad_thresholds(0.1, 0.01).paper_equation[0]));
}

TEST(ThresholdTables, PaperTablesHoldTheFiguresRows) {
  const auto t = study::paper_threshold_tables();
  ASSERT_EQ(t.rt_vs_w.size(), 6u);
  EXPECT_NEAR(t.rt_vs_w[0].sss, thresholds::kRt0, 1e-12);
  ASSERT_EQ(t.rt_vs_overlap.size(), 6u);
  EXPECT_NEAR(t.rt_vs_overlap[0].rt, thresholds::kRt0, 1e-12);
  ASSERT_EQ(t.rt_vs_force.size(), 4u);
  EXPECT_FALSE(t.comparisons.empty());
}

TEST(ThresholdOutput, JsonAndTableShapes) {
  const std::string j = io::threshold_json(study::extreme_triad_thresholds(0.0));
  EXPECT_EQ(j.rfind("{\"LLL\":", 0), 0u) << j;  // one object, keys sorted
  EXPECT_NE(j.find("\"Rt0\":6.464101615137752"), std::string::npos) << j;
  EXPECT_NE(j.find("\"paper_equations\":{"), std::string::npos) << j;
  EXPECT_EQ(j.find("overlap"), std::string::npos) << j;
  // Sealed: R_t is null in JSON and "sealed" in the table.
  const std::string sealed = io::threshold_json(study::overlap_threshold(0.2));
  EXPECT_NE(sealed.find("\"Rt\":null"), std::string::npos) << sealed;
  EXPECT_NE(sealed.find("\"sealed\":true"), std::string::npos) << sealed;
  EXPECT_NE(io::threshold_table(study::overlap_threshold(0.2)).find("  R_t               sealed\n"), std::string::npos);
  EXPECT_EQ(io::threshold_table(study::overlap_threshold(0.0)).rfind("Identical spheres overlapping by delta/D = 0\n", 0), 0u);
}
