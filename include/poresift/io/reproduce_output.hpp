#pragma once
// What `poresift reproduce` writes besides the report (io/report.hpp) and the cases' own files:
//   figures.json   write_figures_manifest: per figure of the plan, its kind, PNG, title, data CSV
//                  and series, which plots/reproduce.py draws
//   --json         reproduce_summary_json: where the report is, the case counts and the totals
// The reproduce layer fills the plain structs below; io writes them.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "poresift/study/paper_plan.hpp"
#include "poresift/study/report.hpp"

namespace poresift::io {

// One curve (or bar group, or snapshot) of a figure: a case of the plan.
struct FigureSeries {
  std::string case_name;
  std::string label;
  bool dashed = false;  // passing, overlaps, configurations
  // snapshots: the copied CSVs of the case's last snapshot, and its trapped fraction and time
  std::string snapshot;
  std::string depth;
  double trapped_fraction = 0.0;
  double time_s = 0.0;
};

struct FigureManifest {
  study::FigureKind kind = study::FigureKind::passing;
  std::string out;    // the PNG to draw
  std::string title;
  std::string csv;    // the figure's data ("" for snapshots, whose series name their files)
  std::vector<FigureSeries> series;
};

// "passing", "overlaps", "configurations", "snapshots": the kind as figures.json names it.
const char* figure_kind_name(study::FigureKind kind) noexcept;

// figures.json ({"figures": [...]}, one space of indent), atomically.
void write_figures_manifest(const std::filesystem::path& file, const std::vector<FigureManifest>& figures);

struct ReproduceSummary {
  std::filesystem::path out;  // the output folder; the report is out/report.md
  bool quick = false;
  std::size_t sections = 0;
  std::size_t cases = 0;
  std::size_t cases_cached = 0;
  study::ReportTotals totals;
  double wall_time_s = 0.0;
};

// What `poresift reproduce --json` prints; indent < 0: on one line.
std::string reproduce_summary_json(const ReproduceSummary& summary, int indent);

}  // namespace poresift::io
