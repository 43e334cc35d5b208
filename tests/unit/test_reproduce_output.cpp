// io/reproduce_output.hpp: figures.json (what plots/reproduce.py reads) and the --json summary of
// `poresift reproduce`, from the plain structs the reproduce layer fills.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "poresift/io/reproduce_output.hpp"

using namespace poresift;

TEST(ReproduceOutput, FiguresManifestIsTheShapeThePlotScriptReads) {
  const auto dir = std::filesystem::temp_directory_path() / "poresift_test_reproduce_output";
  std::filesystem::create_directories(dir);
  io::FigureManifest passing{study::FigureKind::passing, "a/fig04.png", "P_p", "a/fig04.csv", {}};
  passing.series.push_back({"w0", "w = 0", true, {}, {}, 0.0, 0.0});
  io::FigureManifest snapshots{study::FigureKind::snapshots, "a/fig03.png", "fines", {}, {}};
  snapshots.series.push_back({"R6", "R = 6", false, "a/R6_snapshot.csv", "a/R6_depth.csv", 0.878, 1.5});
  io::write_figures_manifest(dir / "figures.json", {passing, snapshots});
  std::ifstream f(dir / "figures.json");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, R"({
 "figures": [
  {
   "csv": "a/fig04.csv",
   "kind": "passing",
   "out": "a/fig04.png",
   "series": [
    {
     "case": "w0",
     "dashed": true,
     "label": "w = 0"
    }
   ],
   "title": "P_p"
  },
  {
   "kind": "snapshots",
   "out": "a/fig03.png",
   "series": [
    {
     "case": "R6",
     "depth": "a/R6_depth.csv",
     "label": "R = 6",
     "snapshot": "a/R6_snapshot.csv",
     "time": 1.5,
     "trapped_fraction": 0.878
    }
   ],
   "title": "fines"
  }
 ]
}
)");
  std::filesystem::remove_all(dir);
}

TEST(ReproduceOutput, SummaryNamesTheReportAndTheTotals) {
  io::ReproduceSummary s;
  s.out = "out";
  s.quick = true;
  s.sections = 3;
  s.cases = 5;
  s.cases_cached = 2;
  s.totals.numbers_agree = 7;
  s.totals.claims_fail = 1;
  s.totals.checks_hold = 4;
  s.wall_time_s = 2.5;
  EXPECT_EQ(io::reproduce_summary_json(s, -1),
            R"({"cases":5,"cases_cached":2,"checks_fail":0,"checks_hold":4,"claims_fail":1,"claims_hold":0,"numbers_agree":7,"numbers_differ":0,)"
            R"("numbers_not_compared":0,"out":"out","quick":true,"report":"out/report.md","sections":3,"wall_time_s":2.5})");
}
