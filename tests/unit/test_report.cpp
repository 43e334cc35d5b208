// The reproduce report (study/report.hpp, io/report.hpp): the headline counts the paper's numbers
// and claims only, our own checks apart; intervals, realisations and other readings reach every
// format; Wilson's interval against its closed form.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "poresift/io/report.hpp"
#include "poresift/study/report.hpp"

namespace {

using namespace poresift;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

study::Report two_origins() {
  study::ReportSection s;
  s.id = "fig03";
  s.title = "Fig. 3";
  study::ReportNumber paper_row;
  paper_row.quantity = "trapped fraction";
  paper_row.paper = 0.97;
  paper_row.ours = 0.91;
  paper_row.tolerance = 0.04;
  paper_row.tolerance_reason = "binomial and bed spread";
  paper_row.interval = study::wilson_interval(0.91, 30000, "fines");
  paper_row.replicates = {0.905, 0.915};
  paper_row.alternatives.push_back({"retained", 0.99, {}});
  study::ReportNumber check_row = paper_row;
  check_row.quantity = "built to the paper";
  check_row.ours = 0.97;
  check_row.origin = study::Origin::check;
  study::ReportNumber uncomparable;
  uncomparable.quantity = "snapshot only";
  uncomparable.paper = 1.0;
  s.numbers = {paper_row, check_row, uncomparable};
  s.claims = {{"paper's claim", true, "1 < 2", study::Origin::paper}, {"servo held P", false, "0.9", study::Origin::check}};
  study::Report r;
  r.title = "t";
  r.sections = {s};
  return r;
}

TEST(Report, HeadlineCountsThePapersRowsOnlyAndChecksApart) {
  const study::ReportTotals t = study::totals(two_origins());
  EXPECT_EQ(t.numbers_agree, 0);
  EXPECT_EQ(t.numbers_differ, 1);  // 0.91 vs 0.97 with +-0.04
  EXPECT_EQ(t.numbers_not_compared, 1);
  EXPECT_EQ(t.claims_hold, 1);
  EXPECT_EQ(t.claims_fail, 0);
  EXPECT_EQ(t.checks_hold, 1);  // the check number agrees
  EXPECT_EQ(t.checks_fail, 1);  // the check claim fails
}

TEST(Report, WilsonIntervalMatchesItsClosedForm) {
  // p = 0.5, n = 100: centre 0.5, half-width z sqrt(0.25/100 + z^2/40000) / (1 + z^2/100).
  const study::Interval i = study::wilson_interval(0.5, 100, "x");
  EXPECT_NEAR(i.lo, 0.40383153, 1e-6);
  EXPECT_NEAR(i.hi, 0.59616847, 1e-6);
  // Near 0 it stays inside [0, 1] and is not symmetric (the normal approximation would go below 0).
  const study::Interval z = study::wilson_interval(0.0, 5000, "fines");
  EXPECT_DOUBLE_EQ(z.lo, 0.0);
  EXPECT_NEAR(z.hi, 3.8415 / (5000 + 3.8415), 1e-6);
  EXPECT_FALSE(study::wilson_interval(0.5, 0, "x").present());
}

TEST(Report, EveryFormatShowsIntervalsRealisationsReadingsAndTheSplit) {
  const auto dir = std::filesystem::temp_directory_path() / "poresift_test_report";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  io::write_report(dir, two_origins());
  const std::string md = slurp(dir / "report.md");
  EXPECT_NE(md.find("0.91 [0.9067, 0.9132] (seeds: 0.905, 0.915)"), std::string::npos) << md;
  EXPECT_NE(md.find("retained: 0.99 (agrees)"), std::string::npos);
  EXPECT_NE(md.find("tolerance: binomial and bed spread"), std::string::npos);
  EXPECT_NE(md.find("Our own checks"), std::string::npos);
  EXPECT_LT(md.find("paper's claim"), md.find("Our own checks"));
  EXPECT_GT(md.find("servo held P"), md.find("Our own checks"));
  EXPECT_NE(md.find("0 agree with ours within their stated tolerance, 1 differ, 1 cannot be compared"), std::string::npos);
  const std::string json = slurp(dir / "report.json");
  EXPECT_NE(json.find("\"checks_hold\": 1, \"checks_fail\": 1"), std::string::npos);
  EXPECT_NE(json.find("\"origin\": \"check\""), std::string::npos);
  EXPECT_NE(json.find("\"replicates\": [0.90500000000000003, 0.91500000000000004]"), std::string::npos);
  EXPECT_NE(slurp(dir / "report.html").find("retained: 0.99"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
