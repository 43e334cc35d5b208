#include "poresift/io/reproduce_output.hpp"

#include <nlohmann/json.hpp>

#include "poresift/io/csv.hpp"

namespace poresift::io {

const char* figure_kind_name(study::FigureKind k) noexcept {
  switch (k) {
    case study::FigureKind::passing: return "passing";
    case study::FigureKind::overlaps: return "overlaps";
    case study::FigureKind::configurations: return "configurations";
    case study::FigureKind::snapshots: return "snapshots";
  }
  return "?";
}

void write_figures_manifest(const std::filesystem::path& file, const std::vector<FigureManifest>& figures) {
  nlohmann::json manifest{{"figures", nlohmann::json::array()}};
  for (const FigureManifest& fig : figures) {
    nlohmann::json m{{"kind", figure_kind_name(fig.kind)}, {"out", fig.out}, {"title", fig.title}};
    if (!fig.csv.empty()) m["csv"] = fig.csv;
    nlohmann::json series = nlohmann::json::array();
    for (const FigureSeries& s : fig.series) {
      if (fig.kind == study::FigureKind::snapshots)
        series.push_back({{"case", s.case_name},
                          {"label", s.label},
                          {"snapshot", s.snapshot},
                          {"depth", s.depth},
                          {"trapped_fraction", s.trapped_fraction},
                          {"time", s.time_s}});
      else
        series.push_back({{"case", s.case_name}, {"label", s.label}, {"dashed", s.dashed}});
    }
    m["series"] = series;
    manifest["figures"].push_back(m);
  }
  write_file_atomically(file, manifest.dump(1) + "\n");
}

std::string reproduce_summary_json(const ReproduceSummary& s, int indent) {
  const nlohmann::json j{{"out", s.out.string()},
                         {"report", (s.out / "report.md").string()},
                         {"quick", s.quick},
                         {"sections", s.sections},
                         {"cases", s.cases},
                         {"cases_cached", s.cases_cached},
                         {"numbers_agree", s.totals.numbers_agree},
                         {"numbers_differ", s.totals.numbers_differ},
                         {"numbers_not_compared", s.totals.numbers_not_compared},
                         {"claims_hold", s.totals.claims_hold},
                         {"claims_fail", s.totals.claims_fail},
                         {"checks_hold", s.totals.checks_hold},
                         {"checks_fail", s.totals.checks_fail},
                         {"wall_time_s", s.wall_time_s}};
  return j.dump(indent);
}

}  // namespace poresift::io
