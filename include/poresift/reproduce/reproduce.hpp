#pragma once
// `reproduce` as a run of the library (run/control.hpp): the paper's plan (study/paper_plan.hpp,
// read by io/paper_plan.hpp) -> its cases (beds: study::BedRecipeRun; fines runs:
// percolation::PercolationRun) run N at a time in worker threads of this process, each written
// into its cache entry by io's writers (io/study_cache.hpp: finished work is reused, a stopped
// case resumes from its checkpoint) -> the quantities the plan's numbers and claims name, read
// back through io's readers (io/flat_json.hpp, io::read_csv) -> every section of the report
// (study/report.hpp; the closed-form Figs. 2, 8, 9 computed here) -> the report files
// (io/report.hpp), each section's data CSVs, and figures.json, the manifest plots/reproduce.py
// draws from (the front end runs the plot scripts).
//
// This folder sits above io: it drives the runs and the readers and writers together.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "poresift/run/collective.hpp"
#include "poresift/run/control.hpp"
#include "poresift/study/paper_plan.hpp"
#include "poresift/study/report.hpp"

namespace poresift::reproduce {

struct ReproduceConfig {
  study::PaperPlan plan;      // io::read_paper_plan
  std::filesystem::path out;  // the report and the sections' data; the cache in out/cache (out/cache-quick)
  bool quick = false;         // every bed at plan.quick.bed_particles, every fines run at plan.quick.fines, one realisation each
  std::size_t jobs = 0;       // cases at a time (0: one per hardware thread); each gets the threads left
  // Spread over these processes (`mpirun -np N poresift reproduce`; null or of size 1: this one
  // alone). Rank 0 hands the cases out, one at a time to every other rank and `jobs` (default 1)
  // to itself, and alone writes the report; every rank's case gets the hardware threads over the
  // ranks on its node. The cache must be on a file system every rank sees. Every rank calls run().
  std::shared_ptr<run::Collective> ranks;
  bool figures = true;        // the report names the figures and figures.json is written (false: data only)
  // With figures: draws them before the report embeds them (the front end runs the plot scripts:
  // plots/thresholds.py on the thresholds folder, plots/reproduce.py on the manifest).
  std::function<void(const std::filesystem::path& thresholds_dir, const std::filesystem::path& manifest)> draw_figures;
};

struct CaseReport {
  std::string name;
  bool bed = true;
  bool cached = false;  // finished by an earlier run
  double wall_time_s = 0.0;
};

// A case as `reproduce --dry-run` lists it, before anything runs.
struct PlannedCase {
  std::string name;
  bool bed = true;
  bool cached = false;              // finished in the cache: costs nothing
  double estimate_core_s = 0.0;     // on one core, to within about a factor of 2 (docs/reproduce.md)
  std::vector<std::string> after;   // the cases it waits for (its bed, or the bed whose packing it takes)
};

// The cases a run of `config` would run, in the order it would start them, without running or
// writing anything. Throws std::invalid_argument as ReproduceRun's constructor does.
std::vector<PlannedCase> planned_cases(const ReproduceConfig& config);

struct ReproduceResult {
  study::Report report;
  study::ReportTotals totals;
  std::vector<CaseReport> cases;
  std::size_t cases_cached = 0;
  std::filesystem::path figures_manifest;  // out/figures.json (empty without figures)
  std::filesystem::path thresholds_dir;    // out/thresholds: the closed forms' CSVs (plots/thresholds.py)
};

class ReproduceRun {
 public:
  // Throws std::invalid_argument for a plan whose cases cannot be scheduled.
  explicit ReproduceRun(ReproduceConfig config);
  ~ReproduceRun();

  // Runs every case not yet in the cache, then writes the report (spread over ranks: rank 0's
  // result; the others serve cases and return with an empty one). Stopped: the cases running
  // have written their checkpoints into their entries, finished ones are kept; the same run again
  // continues. A case that fails throws std::runtime_error naming it (the others finish first).
  // progress: a line per case started and finished, and per phase.
  run::Outcome run(const run::ProgressCallback& progress = {}, const run::StopToken& stop = {});

  const ReproduceResult& result() const noexcept;
  const ReproduceConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What `poresift reproduce --json` prints: where the report is, the case counts and the totals;
// indent < 0: on one line.
std::string summary_json(const ReproduceRun& run, int indent);

}  // namespace poresift::reproduce
