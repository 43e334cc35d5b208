#include "poresift/reproduce/reproduce.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "poresift/bed/size_distribution.hpp"
#include "poresift/geometry/thresholds.hpp"
#include "poresift/io/bed_config.hpp"
#include "poresift/io/bed_file.hpp"
#include "poresift/io/bed_output.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/flat_json.hpp"
#include "poresift/io/paper_plan.hpp"
#include "poresift/io/percolation_output.hpp"
#include "poresift/io/report.hpp"
#include "poresift/io/reproduce_output.hpp"
#include "poresift/io/study_cache.hpp"
#include "poresift/percolation/run.hpp"
#include "poresift/study/bed_recipe_run.hpp"
#include "poresift/study/paper_closed_forms.hpp"
#include "poresift/study/threshold_curves.hpp"

namespace poresift::reproduce {
namespace {

// The paper's closed-form numbers that belong to a figure, as report rows.
std::vector<study::ReportNumber> closed_form_numbers(const std::function<bool(const std::string&)>& belongs) {
  std::vector<study::ReportNumber> rows;
  for (const auto& c : study::paper_closed_form_comparisons()) {
    if (!belongs(c.id)) continue;
    study::ReportNumber n;
    n.quantity = c.description;
    n.paper = c.paper;
    n.ours = c.poresift;
    n.tolerance = c.tolerance;
    n.note = c.note.empty() ? "tolerance: half a unit of the paper's last printed digit" : c.note;
    rows.push_back(n);
  }
  return rows;
}

bool starts_with(const std::string& s, std::string_view p) { return s.rfind(p, 0) == 0; }

// The index of a named column; `where` names the table in the error.
std::size_t column_index(const study::Table& t, std::string_view name, std::string_view where) {
  const auto it = std::find(t.columns.begin(), t.columns.end(), name);
  if (it == t.columns.end()) throw std::runtime_error(fmt::format("{}: no column {}", where, name));
  return static_cast<std::size_t>(it - t.columns.begin());
}

// Sec. 2.1's shares of the largest and smallest diameters at w = 0.5, from the distribution it
// describes (equal volume per 0.05 mm class, 15,000 spheres, exact counts).
study::ReportSection size_distribution_section() {
  bed::SizeDistribution d;
  d.kind = bed::SizeDistributionKind::uniform;
  d.basis = bed::FractionBasis::volume;
  d.diameter_m = 5e-3;
  d.half_width = 0.5;
  const std::vector<bed::ClassCount> counts = bed::class_counts(d, 15000);
  // The paper's pair matches, instead, the end twentieths of the range (a 20-bin histogram):
  // the classes within 2wD/20 of an end, the class on the bin edge excluded.
  const std::size_t per_bin = (counts.size() - 1) / 20;
  std::size_t small_bin = 0, large_bin = 0;
  for (std::size_t k = 0; k < per_bin; ++k) {
    small_bin += counts[k].count;
    large_bin += counts[counts.size() - 1 - k].count;
  }
  const double n = 15000.0;
  study::ReportSection sec;
  sec.id = "sec21";
  sec.title = "Sec. 2.1: the beds' size distribution at w = 0.5 (101 classes of 0.05 mm, equal volume each)";
  const auto row = [&](const std::string& what, double paper, double per_class, double bin) {
    study::ReportNumber r;
    r.quantity = what;
    r.paper = paper;
    r.ours = per_class;
    r.tolerance = 0.0005;
    r.tolerance_reason = "half a unit of the paper's last printed digit (a share of 15,000 is exact to 1/15000)";
    r.note = "equal volume per class makes the number share of a class proportional to d^-3; no rounding turns 4.40 % and "
             "0.16 % into the paper's pair, whose ratio 22.9 is not (7.5/2.5)^3 = 27 (tests/validation/"
             "test_size_distribution_paper.cpp)";
    r.alternatives.push_back({"end twentieth of the range (0.25 mm bin)", bin, {}});
    return r;
  };
  const auto share = [&](std::size_t count) { return static_cast<double>(count) / n; };
  sec.numbers.push_back(row("share of the 7.5 mm spheres, w = 0.5", 0.0087, share(counts.back().count), share(large_bin)));
  sec.numbers.push_back(row("share of the 2.5 mm spheres, w = 0.5", 0.1989, share(counts.front().count), share(small_bin)));
  for (const double w : {0.1, 0.5}) {
    bed::SizeDistribution u = d;
    u.half_width = w;
    study::ReportNumber r;
    r.quantity = fmt::format("distinct diameters (0.05 mm apart) for w = {}", w);
    r.paper = w == 0.1 ? 21.0 : 101.0;
    r.ours = static_cast<double>(bed::size_classes(u).size());
    r.tolerance = 0.0;
    r.tolerance_reason = "a count";
    sec.numbers.push_back(r);
  }
  sec.discussion = "The paper's 0.87 % and 19.89 % are not the shares of single 0.05 mm classes of the distribution it "
                   "describes (ours: exact counts by largest remainder); they match the end twentieths of the range, as a "
                   "20-bin histogram of the bed would show them. The beds are built from the described distribution.";
  return sec;
}

// Figs. 2, 8, 9: closed forms; no cache needed (milliseconds).
std::vector<study::ReportSection> closed_form_sections(const std::filesystem::path& dir, bool figures) {
  const auto sub = dir / "thresholds";
  std::filesystem::create_directories(sub);
  const study::ForceCurveSpec force_spec;
  const study::Table w = study::rt_vs_w();
  const study::Table overlap = study::rt_vs_overlap();
  const study::Table force = study::rt_vs_force(force_spec);
  io::write_csv(sub / "fig02_rt_vs_w.csv", w, {"Vyas et al. Fig. 2: R_t vs size distribution half-width w"});
  io::write_csv(sub / "fig08_rt_vs_overlap.csv", overlap, {"Vyas et al. Fig. 8: R_t vs overlap delta/D; empty = sealed"});
  io::write_csv(sub / "fig09_rt_vs_force.csv", force,
                {fmt::format("Vyas et al. Fig. 9: R_t vs pair force F; D = {} m, nu = {}, E* = E/(2(1-nu^2))",
                             force_spec.diameter_m, force_spec.poisson_ratio)});
  const auto fig = [&](const char* name) { return !figures ? std::vector<std::string>{} : std::vector<std::string>{std::string("thresholds/") + name}; };

  study::ReportSection fig2;
  fig2.id = "fig02";
  fig2.title = "Fig. 2: trapping threshold R_t vs size half-width w (SSS, LLL, SLL, SSL)";
  fig2.figures = fig("fig02_rt_vs_w.png");
  fig2.data = {"thresholds/fig02_rt_vs_w.csv"};
  fig2.numbers = closed_form_numbers([](const std::string& id) { return id == "Rt0" || starts_with(id, "Rt_w") || id == "Rt_pm10pct"; });
  // The paper's Fig. 2: the mixed triads' thresholds lie between those of the extreme ones, at
  // every w of the curve (the four are computed independently, triad by triad).
  const auto col = [&](const char* name) { return column_index(w, name, "rt_vs_w"); };
  const std::size_t sss = col("SSS"), lll = col("LLL"), sll = col("SLL"), ssl = col("SSL");
  std::size_t between = 0, compared = 0;
  for (std::size_t r = 1; r < w.rows.size(); ++r) {
    const auto& row = w.rows[r];
    if (!std::isfinite(row[sss])) continue;
    ++compared;
    between += row[lll] <= row[sll] && row[sll] <= row[ssl] && row[ssl] <= row[sss];
  }
  fig2.claims.push_back({"SLL and SSL lie between LLL and SSS (LLL <= SLL <= SSL <= SSS) at every w > 0", between == compared,
                         fmt::format("{} of {} points of w in (0, 0.9] with a finite SSS threshold", between, compared)});

  study::ReportSection fig8;
  fig8.id = "fig08";
  fig8.title = "Fig. 8: R_t vs overlap delta/D of identical spheres (Eq. 7)";
  fig8.figures = fig("fig08_rt_vs_overlap.png");
  fig8.data = {"thresholds/fig08_rt_vs_overlap.csv"};
  fig8.numbers = closed_form_numbers([](const std::string& id) {
    return starts_with(id, "Rt_overlap") || id == "sealing_overlap" || id == "overlap_limit_Rt7";
  });
  // (No claim that R_t rises with delta/D: the curve is Eq. 7 itself, it could not fail.)

  study::ReportSection fig9;
  fig9.id = "fig09";
  fig9.title = "Fig. 9: R_t vs pair force F for E = 0.1, 0.5, 1, 10 GPa (Hertz)";
  fig9.figures = fig("fig09_rt_vs_force.png");
  fig9.data = {"thresholds/fig09_rt_vs_force.csv"};
  fig9.numbers = closed_form_numbers([](const std::string& id) { return starts_with(id, "Rt_F") || starts_with(id, "Rt_meanoverlap"); });
  fig9.discussion =
      "The paper's R_t = 9.84 at F = 6 N, E = 0.1 GPa is not reproduced by any convention for E* (poresift: 9.97; the "
      "paper's value is R_t at F = 5.78 N, probably read off its Fig. 9). Its 6.57 at E = 10 GPa needs E* = "
      "E/(2(1 - nu^2)) (its Eq. 9), not the E/(1 - nu^2) written under its Eq. 11 (docs/conventions.md).";
  return {fig2, fig8, fig9, size_distribution_section()};
}

// ---- the plan's cases: beds and fines runs, cached ----

std::string number_text(double v) { return fmt::format("{:.17g}", v); }

// One bed or fines run of the plan: a case, or one further realisation of it (another bed seed
// or release seed), named CASE.bedK.seedS / CASE.seedK.
struct CaseRun {
  bool bed = true;
  std::string name;
  std::string plan_case;  // the plan's case this run realises
  std::string label;
  std::filesystem::path entry;  // its cache directory
  std::size_t job = 0;          // index into the job list
  bool cached = false;
  double wall_time_s = 0.0;
  double estimate_core_s = 0.0;  // what it should cost on one core (estimate_core_seconds)
  io::FlatJson summary;  // its result.json
  // Its work, into its entry (also a cached case's: a rank serving cases looks them up by index).
  std::function<run::Outcome(const run::StopToken&)> work;
};

struct Runs {
  std::vector<CaseRun> cases;
  std::map<std::string, std::vector<std::size_t>> realisations;  // plan case -> its runs, the first the case's own
  const CaseRun* find(std::string_view name) const {
    const auto it = realisations.find(std::string(name));
    return it == realisations.end() ? nullptr : &cases[it->second.front()];
  }
  std::vector<const CaseRun*> all(std::string_view name) const {
    std::vector<const CaseRun*> out;
    if (const auto it = realisations.find(std::string(name)); it != realisations.end())
      for (const std::size_t k : it->second) out.push_back(&cases[k]);
    return out;
  }
};

// A case to run (its work is the case's) and the jobs it waits for.
struct Job {
  std::size_t case_index = 0;
  std::vector<std::size_t> after;
};

constexpr std::size_t kNoJob = static_cast<std::size_t>(-1);

struct Schedule {
  Runs runs;
  std::vector<Job> jobs;
};

void write_result(const std::filesystem::path& entry, const std::string& summary) {
  io::write_file_atomically(entry / "result.json", summary + "\n");
}

// `poresift bed --config entry/recipe.toml --out entry` in this process: resumed from the entry's
// checkpoint when there is one, written into the entry.
run::Outcome run_bed_case(const std::filesystem::path& entry, std::optional<std::size_t> particles, int threads,
                          const run::StopToken& stop) {
  const std::filesystem::path recipe_path = entry / "recipe.toml";
  packing::BedRecipe recipe = io::read_bed_config(recipe_path);
  if (particles) packing::set_particles(recipe, *particles);
  std::optional<packing::ProtocolCheckpoint> checkpoint;
  if (std::filesystem::is_regular_file(entry / "checkpoint.json")) {
    checkpoint = io::read_bed_checkpoint(entry / "checkpoint.json", recipe);
    packing::continue_from(recipe, *checkpoint);
  }
  recipe.settling.threads = recipe.compression.threads = threads;
  std::optional<bed::Bed> packing = io::read_recipe_packing(recipe);
  study::BedRecipeRun bed_run(std::move(recipe), std::move(packing));
  if (checkpoint) bed_run.restore(std::move(*checkpoint));
  if (bed_run.run({}, stop) == run::Outcome::stopped) {
    io::write_bed_checkpoint(entry, bed_run);
    return run::Outcome::stopped;
  }
  io::remove_bed_checkpoint(entry);
  const io::BedOutputLabels labels{recipe_path.string(), entry.string()};
  io::write_bed_outputs(entry, bed_run, labels);
  write_result(entry, io::bed_summary_json(bed_run, labels, -1));
  return run::Outcome::finished;
}

// A fines case's settings that its realisations share: the config (all but the seed and the bed)
// and the options that end its cache key, in `poresift percolate`'s spelling.
struct FinesSettings {
  percolation::PercolationConfig config;
  std::string options;
};

FinesSettings fines_settings(const study::FinesCase& f, const study::PaperPlan& plan, bool quick, int threads) {
  FinesSettings s;
  percolation::PercolationConfig& c = s.config;
  c.R = f.R;
  c.n_fines = quick ? std::min(f.fines, plan.quick.fines) : f.fines;
  c.time_s = quick ? f.time_s * plan.quick.time_factor : f.time_s;
  c.snapshot_times_s = {c.time_s};
  c.scheme = f.scheme == "standard" ? contact::TangentialScheme::standard : contact::TangentialScheme::synchronized;
  c.threads = threads;
  if (quick) s.options += " --no-vtk";
  if (f.dt_s > 0.0) {
    c.dt_s = f.dt_s;
    s.options += " --dt " + number_text(f.dt_s);
  }
  if (f.trap_window_s > 0.0) {
    c.trapping.window_s = f.trap_window_s;
    s.options += " --trap-window " + number_text(f.trap_window_s);
  }
  if (f.trap_displacement_over_D > 0.0) {
    c.trapping.displacement_over_D = f.trap_displacement_over_D;
    s.options += " --trap-displacement " + number_text(f.trap_displacement_over_D);
  }
  if (f.layer_over_D > 0.0) {
    c.release_layer_over_D = f.layer_over_D;
    s.options += " --layer " + number_text(f.layer_over_D);
  }
  if (!f.limit_force) {
    c.limit_force = false;
    s.options += " --no-limit-force";
  }
  // The bed's own material in the fine-bed pairs (Sec. 3: bed E, nu; the fines keep theirs).
  if (f.bed_youngs_Pa > 0.0 || f.bed_poisson >= 0.0)
    c.bed_material = percolation::bed_material_from(
        c.fine_material, f.bed_youngs_Pa > 0.0 ? std::optional<double>(f.bed_youngs_Pa) : std::nullopt,
        f.bed_poisson >= 0.0 ? std::optional<double>(f.bed_poisson) : std::nullopt);
  if (f.bed_youngs_Pa > 0.0) s.options += " --bed-youngs " + number_text(f.bed_youngs_Pa);
  if (f.bed_poisson >= 0.0) s.options += " --bed-poisson " + number_text(f.bed_poisson);
  return s;
}

// `poresift percolate --bed BED --out entry ...` in this process, likewise.
run::Outcome run_fines_case(const std::filesystem::path& entry, const std::filesystem::path& bed_file,
                            percolation::PercolationConfig config, bool vtk, const run::StopToken& stop) {
  config.bed_source = bed_file.string();
  percolation::PercolationRun fines(io::read_bed(bed_file), std::move(config));
  if (std::filesystem::is_regular_file(entry / "checkpoint.json"))
    fines.restore(io::read_percolation_checkpoint(entry / "checkpoint.json", fines));
  if (fines.run({}, stop) == run::Outcome::stopped) {
    io::write_percolation_checkpoint(entry, fines);
    return run::Outcome::stopped;
  }
  io::write_percolation_outputs(entry, fines, {vtk, entry.string()});
  write_result(entry, io::percolation_summary_json(fines.config(), fines.result(), entry.string(), -1));
  return run::Outcome::finished;
}

// What a case costs on one core of the 2-core machine this was measured on (the full run of
// 2026-12-25, docs/reproduce.md "Sizing an allocation"), to within about a factor of 2: a user
// sizes an allocation with it (`reproduce --dry-run`), nothing waits on it.
// Fines: 4 ns per fine-step (5000 fines for 1.5 s at 5 us took 4.5-9.6 s at R = 6-9).
// Settled beds: 9 ms per sphere at w = 0 (138 s for 15,000), growing with the smallest sphere's
// share of the time step as (D / d_min)^1.5 (w = 0.4: 432 s measured, 290 s estimated; the
// bidisperse beds 1.3-1.7x high).
// Compressed beds: 8.5 ms per sphere with their own LS packing (75-95 s for 10,000), 0.7 ms from
// another case's packing (2-8 s).
double fines_estimate_core_seconds(const percolation::PercolationConfig& c) {
  return 4e-9 * static_cast<double>(c.n_fines) * (c.time_s / c.dt_s);
}

double bed_estimate_core_seconds(const packing::BedRecipe& recipe, std::optional<std::size_t> particles) {
  const double n = static_cast<double>(particles ? *particles : recipe.particles());
  if (recipe.protocol == packing::BedProtocol::compression) return (recipe.packing.empty() ? 8.5e-3 : 0.7e-3) * n;
  const bed::SizeDistribution& d = recipe.settling.distribution;
  const double ratio = bed::reference_diameter(d) / bed::size_classes(d).front().diameter_m;
  return 9e-3 * n * std::pow(ratio, 1.5);
}

// Every bed, then every fines run, with their cache entries; cached cases get no job. An entry's
// key is the command line a case is (`bed --config recipe.toml ...`, `percolate --bed ...`), so
// that entries stay valid across front ends. A case's first realisation keeps the key it had
// before realisations existed, so that caches stay valid too.
// write_entries: false for a dry run, and on the ranks that only serve cases (rank 0 makes the
// entries and writes their recipes before it hands any case out).
Schedule schedule(const study::PaperPlan& plan, bool quick, const std::filesystem::path& cache_root, int threads,
                  bool write_entries) {
  const io::StudyCache cache(cache_root);
  Schedule s;
  const auto add_case = [&](CaseRun c, std::vector<std::size_t> after, std::function<run::Outcome(const run::StopToken&)> work) {
    const std::size_t index = s.runs.cases.size();
    s.runs.realisations[c.plan_case].push_back(index);
    c.work = std::move(work);
    s.runs.cases.push_back(std::move(c));
    CaseRun& added = s.runs.cases.back();
    if (io::StudyCache::complete(added.entry)) {
      added.cached = true;
      added.job = kNoJob;
      return;
    }
    added.job = s.jobs.size();
    s.jobs.push_back({index, std::move(after)});
  };
  // Beds that grow their own packing first: the others name their entry's packing.csv.
  std::vector<const study::BedCase*> order;
  for (const auto& b : plan.beds)
    if (b.packing_from.empty()) order.push_back(&b);
  for (const auto& b : plan.beds)
    if (!b.packing_from.empty()) order.push_back(&b);
  for (const study::BedCase* b : order) {
    // --quick: one realisation of every case (its numbers are indicative anyway; the suite runs it).
    const std::size_t realisations = quick ? 1 : b->seeds;
    for (std::size_t k = 0; k < realisations; ++k) {
      std::filesystem::path packing;
      std::vector<std::size_t> after;
      if (!b->packing_from.empty()) {
        const auto& from_runs = s.runs.realisations.at(b->packing_from);
        const CaseRun& from = s.runs.cases[from_runs[std::min(k, from_runs.size() - 1)]];
        // Relative to the derived recipe, which lives in its own entry: the cache can be moved.
        packing = std::filesystem::path("..") / from.entry.filename() / "packing.csv";
        if (from.job != kNoJob) after.push_back(from.job);
      }
      const std::string recipe = io::derived_bed_recipe(*b, packing, k);
      std::string key = recipe + " bed --config recipe.toml --json --quiet";
      if (quick) key += " --particles " + std::to_string(plan.quick.bed_particles);
      CaseRun c;
      c.bed = true;
      c.plan_case = b->name;
      c.name = k == 0 ? b->name : fmt::format("{}.seed{}", b->name, k + 1);
      c.label = b->label;
      c.entry = cache.entry(c.name, key, write_entries);
      const std::filesystem::path entry = c.entry;
      const std::optional<std::size_t> particles = quick ? std::optional<std::size_t>(plan.quick.bed_particles) : std::nullopt;
      c.estimate_core_s = bed_estimate_core_seconds(io::parse_bed_config(recipe, entry / "recipe.toml"), particles);
      if (write_entries) io::write_file_atomically(entry / "recipe.toml", recipe);
      add_case(std::move(c), after,
               [entry, particles, threads](const run::StopToken& stop) { return run_bed_case(entry, particles, threads, stop); });
    }
  }
  for (const auto& f : plan.fines) {
    if (f.scheme != "synchronized" && f.scheme != "standard")
      throw std::invalid_argument(fmt::format("fines case {}: scheme '{}'; allowed: synchronized, standard", f.name, f.scheme));
    const FinesSettings settings = fines_settings(f, plan, quick, threads);
    const percolation::PercolationConfig& base = settings.config;
    // Copies: the add_case below may move the cases, and a reference would then dangle.
    const std::vector<std::size_t> beds = s.runs.realisations.at(f.bed);
    for (std::size_t b = 0; b < beds.size(); ++b) {
      const CaseRun bed = s.runs.cases[beds[b]];
      const std::filesystem::path bed_file = bed.entry / "bed.csv";
      for (std::size_t seed = 1; seed <= (quick ? 1 : f.seeds); ++seed) {
        const std::string key = bed.entry.filename().string() + " percolate --bed " + bed_file.string() + " --R " +
                                number_text(f.R) + " --fines " + std::to_string(base.n_fines) + " --time " +
                                number_text(base.time_s) + " --snapshots " + number_text(base.time_s) + " --seed " +
                                std::to_string(seed) + " --scheme " + f.scheme + " --json --quiet --no-plot" + settings.options;
        percolation::PercolationConfig config = base;
        config.seed = seed;
        CaseRun c;
        c.bed = false;
        c.plan_case = f.name;
        c.name = b == 0 && seed == 1 ? f.name : fmt::format("{}.bed{}.seed{}", f.name, b + 1, seed);
        c.label = f.label;
        c.entry = cache.entry(c.name, key, write_entries);
        c.estimate_core_s = fines_estimate_core_seconds(config);
        const std::filesystem::path entry = c.entry;
        add_case(std::move(c), bed.job != kNoJob ? std::vector<std::size_t>{bed.job} : std::vector<std::size_t>{},
                 [entry, bed_file, config, vtk = !quick](const run::StopToken& stop) {
                   return run_fines_case(entry, bed_file, config, vtk, stop);
                 });
      }
    }
  }
  return s;
}

enum class JobState : std::uint8_t { waiting, running, done, stopped, failed };

// The messages between rank 0 and the ranks that serve cases (spread over MPI): a case to run,
// by its index in the schedule every rank builds alike (kNoJob: no more), and what became of it.
std::vector<std::uint8_t> case_message(std::size_t case_index) {
  std::vector<std::uint8_t> m(sizeof(std::uint64_t));
  const auto k = static_cast<std::uint64_t>(case_index);
  std::memcpy(m.data(), &k, sizeof k);
  return m;
}

struct CaseOutcome {
  std::size_t case_index = 0;
  JobState state = JobState::done;
  double wall_s = 0.0;
  std::string error;
};

std::vector<std::uint8_t> outcome_message(const CaseOutcome& o) {
  const auto k = static_cast<std::uint64_t>(o.case_index);
  std::vector<std::uint8_t> m(sizeof k + 1 + sizeof(double) + o.error.size());
  std::memcpy(m.data(), &k, sizeof k);
  m[sizeof k] = static_cast<std::uint8_t>(o.state);
  std::memcpy(m.data() + sizeof k + 1, &o.wall_s, sizeof(double));
  std::memcpy(m.data() + sizeof k + 1 + sizeof(double), o.error.data(), o.error.size());
  return m;
}

CaseOutcome read_outcome(const std::vector<std::uint8_t>& m) {
  CaseOutcome o;
  std::uint64_t k = 0;
  if (m.size() < sizeof k + 1 + sizeof(double)) throw std::runtime_error("a rank sent a malformed reply");
  std::memcpy(&k, m.data(), sizeof k);
  o.case_index = static_cast<std::size_t>(k);
  o.state = static_cast<JobState>(m[sizeof k]);
  std::memcpy(&o.wall_s, m.data() + sizeof k + 1, sizeof(double));
  o.error.assign(m.begin() + sizeof k + 1 + sizeof(double), m.end());
  return o;
}

CaseOutcome run_case(CaseRun& c, std::size_t case_index, const run::StopToken& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseOutcome o{case_index, JobState::done, 0.0, {}};
  try {
    o.state = c.work(stop) == run::Outcome::finished ? JobState::done : JobState::stopped;
  } catch (const std::exception& e) {
    o.state = JobState::failed;
    o.error = e.what();
  }
  o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return o;
}

// How long rank 0 and a serving rank sleep between looks for a message: MPI's blocking receive
// spins a core, which the cases on that node need.
constexpr auto kPoll = std::chrono::milliseconds(5);

// Runs the jobs in dependency order, `local` at a time in threads of this process and, spread
// over ranks, one more at a time on each other rank (serve_cases), which rank 0 hands out and
// collects here, on the thread that calls MPI. Stops starting new ones after a failure or a stop
// (the running ones checkpoint and return); a job whose prerequisite did not finish never starts.
// Returns false when stopped; throws the first failure.
bool run_schedule(Schedule& s, std::size_t local, run::Collective* ranks, const run::ProgressCallback& progress,
                  const run::StopToken& stop) {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<CaseOutcome> finished_locally;  // under mutex
  std::vector<JobState> state(s.jobs.size(), JobState::waiting);
  std::vector<std::size_t> job_of(s.runs.cases.size(), kNoJob);
  for (std::size_t j = 0; j < s.jobs.size(); ++j) job_of[s.jobs[j].case_index] = j;
  std::size_t running = 0, done = 0;
  std::string failure;
  const std::size_t total = s.jobs.size();
  const auto describe = [&](std::size_t j) {
    const CaseRun& c = s.runs.cases[s.jobs[j].case_index];
    return fmt::format("{} {}", c.bed ? "bed" : "fines", c.name);
  };
  const auto ready = [&](std::size_t j) {
    for (std::size_t a : s.jobs[j].after)
      if (state[a] != JobState::done) return false;
    return true;
  };
  const auto fraction = [&] { return static_cast<double>(done) / static_cast<double>(std::max<std::size_t>(total, 1)); };
  // Where jobs run: this process's threads (rank 0), then one slot per other rank.
  struct Slot {
    int rank = 0;
    std::size_t job = kNoJob;
  };
  std::vector<Slot> slots(std::max<std::size_t>(1, std::min(local, total)));
  for (int r = 1; ranks != nullptr && r < ranks->size(); ++r) slots.push_back({r, kNoJob});
  std::vector<std::thread> threads;

  const auto finish = [&](const CaseOutcome& o) {
    const std::size_t j = job_of[o.case_index];
    CaseRun& c = s.runs.cases[o.case_index];
    c.wall_time_s = o.wall_s;
    state[j] = o.state;
    --running;
    for (Slot& slot : slots)
      if (slot.job == j) slot.job = kNoJob;
    if (o.state == JobState::done) {
      // Finished only once its summary is written: from now on the entry is trusted.
      io::StudyCache::mark_complete(c.entry);
      ++done;
    } else if (o.state == JobState::failed && failure.empty()) {
      failure = fmt::format("{} failed: {}", describe(j), o.error);
    }
    if (progress)
      progress({fraction(), fmt::format("[{}/{}] {} {} in {:.1f} s", done, total, describe(j),
                                        o.state == JobState::done ? "done" : (o.state == JobState::stopped ? "stopped" : "failed"),
                                        o.wall_s)});
  };

  while (true) {
    if (failure.empty() && !stop.requested())
      for (Slot& slot : slots) {
        if (slot.job != kNoJob) continue;
        std::size_t next = kNoJob;
        for (std::size_t j = 0; j < total && next == kNoJob; ++j)
          if (state[j] == JobState::waiting && ready(j)) next = j;
        if (next == kNoJob) break;
        state[next] = JobState::running;
        slot.job = next;
        ++running;
        if (progress)
          progress({fraction(), slot.rank == 0 ? fmt::format("  start {}", describe(next))
                                               : fmt::format("  start {} on rank {}", describe(next), slot.rank)});
        const std::size_t case_index = s.jobs[next].case_index;
        if (slot.rank == 0) {
          threads.emplace_back([&, case_index] {
            CaseOutcome o = run_case(s.runs.cases[case_index], case_index, stop);
            const std::lock_guard lock(mutex);
            finished_locally.push_back(std::move(o));
            changed.notify_all();
          });
        } else {
          ranks->send(slot.rank, case_message(case_index));
        }
      }
    if (running == 0) break;
    std::vector<CaseOutcome> outcomes;
    {
      std::unique_lock lock(mutex);
      if (ranks == nullptr || ranks->size() == 1) changed.wait(lock, [&] { return !finished_locally.empty(); });
      else changed.wait_for(lock, kPoll, [&] { return !finished_locally.empty(); });
      outcomes.swap(finished_locally);
    }
    if (ranks != nullptr && ranks->size() > 1)
      while (auto message = ranks->try_receive()) outcomes.push_back(read_outcome(message->second));
    for (const CaseOutcome& o : outcomes) finish(o);
  }
  for (auto& t : threads) t.join();
  for (int r = 1; ranks != nullptr && r < ranks->size(); ++r) ranks->send(r, case_message(kNoJob));
  if (!failure.empty()) throw std::runtime_error(failure);
  if (done < total) return false;
  for (auto& c : s.runs.cases) c.summary = io::read_flat_json(c.entry / "result.json");
  return true;
}

// A rank other than 0 spread over MPI: runs the cases rank 0 hands it, one at a time, until told
// there are no more.
void serve_cases(Schedule& s, run::Collective& ranks, const run::StopToken& stop) {
  while (true) {
    std::optional<std::pair<int, std::vector<std::uint8_t>>> message;
    while (!(message = ranks.try_receive())) std::this_thread::sleep_for(kPoll);
    std::uint64_t k = 0;
    if (message->second.size() != sizeof k) throw std::runtime_error("rank 0 sent a malformed case");
    std::memcpy(&k, message->second.data(), sizeof k);
    if (static_cast<std::size_t>(k) == kNoJob) return;
    if (k >= s.runs.cases.size()) throw std::runtime_error("rank 0 sent a case this rank's plan does not have");
    ranks.send(0, outcome_message(run_case(s.runs.cases[k], static_cast<std::size_t>(k), stop)));
  }
}

// ---- the quantities the plan's references name (study/paper_plan.hpp) ----

struct Curve {
  std::vector<double> x, y;
  double at(double v) const {
    if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
    if (v <= x.front()) return y.front();
    if (v >= x.back()) return y.back();
    const auto it = std::upper_bound(x.begin(), x.end(), v);
    const std::size_t k = static_cast<std::size_t>(it - x.begin());
    const double f = (v - x[k - 1]) / (x[k] - x[k - 1]);
    return y[k - 1] + f * (y[k] - y[k - 1]);
  }
};

// Two columns of a table written by io::write_csv, read back by io::read_csv.
Curve read_columns(const std::filesystem::path& path, const std::string& cx, const std::string& cy) {
  const study::Table t = io::read_csv(path);
  const std::size_t ix = column_index(t, cx, path.string()), iy = column_index(t, cy, path.string());
  Curve c;
  for (const auto& row : t.rows) {
    c.x.push_back(row[ix]);
    c.y.push_back(row[iy]);
  }
  return c;
}

class Quantities {
 public:
  explicit Quantities(const Runs& runs) : runs_(runs) {}

  // A case's quantity: the mean over its realisations (bed seeds x release seeds).
  std::optional<double> operator()(std::string_view reference) const { return mean(replicates(reference)); }

  // The quantity of every realisation of the case, in order (empty when it cannot be had).
  std::vector<double> replicates(std::string_view reference) const {
    const study::Reference r = study::split_reference(reference);
    const std::vector<const CaseRun*> runs = runs_.all(r.case_name);
    std::vector<double> out;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const std::optional<double> v = value(*runs[k], k, r);
      if (!v) return {};
      out.push_back(*v);
    }
    return out;
  }

  // Ours' 95 % interval: Wilson's for a fraction of fines (pooled over the realisations) or of
  // throats (P_p: the throats are not independent, so this is a lower bound on the error; the
  // spread over bed seeds shows the rest); the range over realisations otherwise.
  // `values`: the reference's replicates (what replicates() gives), so that they are read once.
  study::Interval interval(std::string_view reference, const std::vector<double>& values) const {
    const study::Reference r = study::split_reference(reference);
    const std::vector<const CaseRun*> runs = runs_.all(r.case_name);
    const std::optional<double> m = mean(values);
    if (runs.empty() || !m) return {};
    const auto total = [&](const char* key) {
      double n = 0.0;
      for (const CaseRun* c : runs) n += c->summary.number(key).value_or(0.0);
      return n;
    };
    if (!runs.front()->bed && (r.quantity == "trapped_fraction" || r.quantity == "passed_fraction"))
      return study::wilson_interval(*m, total("n_fines"), "fines");
    if (runs.front()->bed && r.quantity == "Pp") return study::wilson_interval(*m, total("throats.n_throats"), "throats");
    study::Interval i;
    if (values.size() < 2) return i;
    i.lo = *std::min_element(values.begin(), values.end());
    i.hi = *std::max_element(values.begin(), values.end());
    i.basis = fmt::format("range over {} {}", values.size(), runs.front()->bed ? "bed seeds" : "seeds");
    return i;
  }

  const Curve& passing(const CaseRun& c) const {
    auto it = passing_.find(c.name);
    if (it == passing_.end()) it = passing_.emplace(c.name, read_columns(c.entry / "passing.csv", "R", "Pp")).first;
    return it->second;
  }

 private:
  // One realisation's value; `k`: its index (a Pp_maxdiff compares realisations of equal index).
  std::optional<double> value(const CaseRun& c, std::size_t k, const study::Reference& r) const {
    const io::FlatJson& j = c.summary;
    if (!c.bed) {
      if (r.quantity == "normal_preferred") return j.text("depth_distribution.preferred") == "normal" ? 1.0 : 0.0;
      return j.number(r.quantity);
    }
    if (r.quantity == "stress_zz") return j.number("stress.2.2");
    if (r.quantity == "n_throats") return j.number("throats.n_throats");
    if (r.quantity == "full_passage_R" || r.quantity == "R_at_Pp_0999" || r.quantity == "R_at_Pp_09999") {
      // Closed throats: P_p never reaches 1 (JSON null for +inf).
      const std::string key = "throats." + r.quantity;
      if (j.is_null(key)) return std::numeric_limits<double>::infinity();
      return j.number(key);
    }
    if (r.quantity == "Rt_mean_overlap") {
      const std::optional<double> overlap = j.number("mean_overlap");
      if (!overlap) return std::nullopt;
      return thresholds::rt_of_overlap(*overlap);
    }
    if (r.quantity.rfind("freq_", 0) == 0) return j.number("throats.configuration_frequencies." + r.quantity.substr(5));
    if (r.quantity == "Pp") return passing(c).at(std::stod(r.argument));
    if (r.quantity == "Pp_maxdiff") {
      const std::vector<const CaseRun*> others = runs_.all(r.argument);
      if (others.empty()) return std::nullopt;
      const Curve& a = passing(c);
      const Curve& b = passing(*others[std::min(k, others.size() - 1)]);
      double worst = 0.0;
      for (std::size_t i = 0; i < a.x.size(); ++i) worst = std::max(worst, std::abs(a.y[i] - b.at(a.x[i])));
      return worst;
    }
    if (r.quantity == "median_overlap" || r.quantity == "overlap_fraction_above" || r.quantity == "overlap_cv") {
      // From the PDF's bins: the resolution of a bin (1/50 of the largest overlap).
      const Curve counts = read_columns(c.entry / "overlap_pdf.csv", "overlap_over_D", "count");
      double total = 0.0;
      for (const double n : counts.y) total += n;
      if (total <= 0.0) return std::nullopt;
      if (r.quantity == "overlap_fraction_above") {
        const double x = std::stod(r.argument);
        double above = 0.0;
        for (std::size_t i = 0; i < counts.x.size(); ++i)
          if (counts.x[i] > x) above += counts.y[i];
        return above / total;
      }
      if (r.quantity == "overlap_cv") {
        double m1 = 0.0, m2 = 0.0;
        for (std::size_t i = 0; i < counts.x.size(); ++i) {
          m1 += counts.y[i] * counts.x[i];
          m2 += counts.y[i] * counts.x[i] * counts.x[i];
        }
        m1 /= total;
        m2 /= total;
        return m1 > 0.0 ? std::sqrt(std::max(0.0, m2 - m1 * m1)) / m1 : std::numeric_limits<double>::quiet_NaN();
      }
      double below = 0.0;
      for (std::size_t i = 0; i < counts.x.size(); ++i) {
        below += counts.y[i];
        if (below >= 0.5 * total) return counts.x[i];
      }
      return counts.x.back();
    }
    return j.number(r.quantity);
  }

  static std::optional<double> mean(const std::vector<double>& v) {
    if (v.empty()) return std::nullopt;
    double sum = 0.0;
    for (const double x : v) sum += x;
    return sum / static_cast<double>(v.size());
  }

  const Runs& runs_;
  mutable std::map<std::string, Curve> passing_;
};

// ---- sections: their data files, their figures (one matplotlib run for all), the report ----

std::filesystem::path latest_snapshot(const std::filesystem::path& entry, const char* prefix) {
  std::filesystem::path best;
  double best_t = -1.0;
  for (const auto& f : std::filesystem::directory_iterator(entry)) {
    const std::string name = f.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || f.path().extension() != ".csv") continue;
    const double t = std::atof(name.substr(std::strlen(prefix)).c_str());
    if (t > best_t) best_t = t, best = f.path();
  }
  if (best.empty()) throw std::runtime_error(fmt::format("no {}*.csv in {}", prefix, entry.string()));
  return best;
}

// Writes the section's data (what its figures show, for users to load) and returns the figure
// manifests for plots/reproduce.py (io::write_figures_manifest).
std::vector<io::FigureManifest> section_data(const study::SectionSpec& sec, const Runs& runs, const Quantities& q,
                                             const std::filesystem::path& dir, study::ReportSection& out) {
  const auto sub = dir / sec.id;
  std::filesystem::create_directories(sub);
  std::vector<io::FigureManifest> figures;
  for (const auto& fig : sec.figures) {
    const std::string stem = fig.file.substr(0, fig.file.size() - 4);
    io::FigureManifest m{fig.kind, (sub / fig.file).string(), fig.title, {}, {}};
    const auto rel = [&](const std::string& name) {
      out.data.push_back(sec.id + "/" + name);
      return (sub / name).string();
    };
    switch (fig.kind) {
      case study::FigureKind::passing: {
        io::LabelledTable t{"P_p(R) of the beds (columns by case)", {"R"}, {}, {}, {".6g"}};
        const Curve& first = q.passing(*runs.find(fig.cases.front()));
        for (const auto& name : fig.cases) {
          t.columns.push_back(name);
          t.formats.push_back(".9g");
        }
        for (std::size_t k = 0; k < first.x.size(); ++k) {
          std::vector<double> row{first.x[k]};
          for (const auto& name : fig.cases) row.push_back(q.passing(*runs.find(name)).at(first.x[k]));
          t.rows.push_back(std::move(row));
        }
        const std::string path = rel(stem + ".csv");
        io::write_labelled_csv(path, t);
        m.csv = path;
        break;
      }
      case study::FigureKind::overlaps: {
        io::LabelledTable t{"PDFs of the pair overlaps delta/D of the beds", {"case", "overlap_over_D", "pdf", "count"}, {}, {},
                            {".9g", ".9g", ".0f"}};
        for (const auto& name : fig.cases) {
          const CaseRun& c = *runs.find(name);
          const Curve pdf = read_columns(c.entry / "overlap_pdf.csv", "overlap_over_D", "pdf");
          const Curve count = read_columns(c.entry / "overlap_pdf.csv", "overlap_over_D", "count");
          for (std::size_t k = 0; k < pdf.x.size(); ++k) {
            t.labels.push_back(name);
            t.rows.push_back({pdf.x[k], pdf.y[k], count.y[k]});
          }
        }
        const std::string path = rel(stem + ".csv");
        io::write_labelled_csv(path, t);
        m.csv = path;
        break;
      }
      case study::FigureKind::configurations: {
        io::LabelledTable t{"relative frequencies of the throat configurations (by the sizes of the three spheres)",
                            {"case", "LLL", "SLL", "SSL", "SSS"}, {}, {}, {".6g", ".6g", ".6g", ".6g"}};
        for (const auto& name : fig.cases) {
          t.labels.push_back(name);
          std::vector<double> row;
          for (const char* k : {"LLL", "SLL", "SSL", "SSS"}) row.push_back(*q(name + ":freq_" + k));
          t.rows.push_back(std::move(row));
        }
        const std::string path = rel(stem + ".csv");
        io::write_labelled_csv(path, t);
        m.csv = path;
        break;
      }
      case study::FigureKind::snapshots: {
        for (const auto& name : fig.cases) {
          const CaseRun& c = *runs.find(name);
          const std::string snap = rel(name + "_snapshot.csv");
          const std::string depth = rel(name + "_depth.csv");
          std::filesystem::copy_file(latest_snapshot(c.entry, "snapshot_t"), snap, std::filesystem::copy_options::overwrite_existing);
          std::filesystem::copy_file(latest_snapshot(c.entry, "depth_t"), depth, std::filesystem::copy_options::overwrite_existing);
          m.series.push_back({name, c.label, false, snap, depth, c.summary.number("trapped_fraction").value_or(0.0),
                              c.summary.number("time").value_or(0.0)});
        }
        break;
      }
    }
    if (fig.kind != study::FigureKind::snapshots) {
      for (const auto& name : fig.cases) {
        const CaseRun& c = *runs.find(name);
        const bool dashed = std::find(fig.dashed.begin(), fig.dashed.end(), name) != fig.dashed.end();
        m.series.push_back({name, c.label, dashed, {}, {}, 0.0, 0.0});
      }
    }
    figures.push_back(std::move(m));
    out.figures.push_back(sec.id + "/" + fig.file);
  }
  return figures;
}

std::set<std::string> section_cases(const study::SectionSpec& sec) {
  std::set<std::string> cases;
  for (const auto& f : sec.figures) cases.insert(f.cases.begin(), f.cases.end());
  const auto add = [&](const std::string& text) {
    if (text.empty()) return;
    for (const auto& ref : study::references(text)) {
      const study::Reference r = study::split_reference(ref);
      cases.insert(r.case_name);
      if (r.quantity == "Pp_maxdiff") cases.insert(r.argument);
    }
  };
  for (const auto& n : sec.numbers) {
    add(n.expression);
    for (const auto& a : n.alternatives) add(a.expression);
  }
  for (const auto& c : sec.claims)
    for (const auto& cond : c.conditions) add(cond);
  return cases;
}

// The single reference an expression is, e.g. "{settled-w0:Pp(6)}" (empty when it is more).
std::string sole_reference(const std::string& expression) {
  const std::vector<std::string> refs = study::references(expression);
  if (refs.size() != 1) return {};
  std::string trimmed;
  for (const char c : expression)
    if (c != ' ') trimmed += c;
  return trimmed == "{" + refs.front() + "}" ? refs.front() : std::string{};
}

study::ReportSection evaluate_section(const study::SectionSpec& sec, const Quantities& q) {
  study::ReportSection out;
  out.id = sec.id;
  out.title = sec.title;
  out.discussion = sec.discussion;
  const study::QuantityLookup lookup = [&](std::string_view ref) { return q(ref); };
  for (const auto& n : sec.numbers) {
    study::ReportNumber r;
    r.quantity = n.quantity;
    r.paper = n.paper;
    r.tolerance = n.tolerance;
    r.tolerance_reason = n.tolerance_reason;
    r.unit = n.unit;
    r.note = n.note;
    r.origin = n.check ? study::Origin::check : study::Origin::paper;
    if (!n.not_compared.empty()) {
      r.note = "not compared: " + n.not_compared + (n.note.empty() ? "" : ". " + n.note);
      out.numbers.push_back(std::move(r));
      continue;
    }
    try {
      r.ours = study::evaluate_expression(n.expression, lookup);
      if (const std::string ref = sole_reference(n.expression); !ref.empty()) {
        const std::vector<double> v = q.replicates(ref);
        r.interval = q.interval(ref, v);
        if (v.size() > 1) r.replicates = v;
      }
    } catch (const std::exception& e) {
      r.note = fmt::format("not computed: {}. {}", e.what(), n.note);
    }
    for (const auto& a : n.alternatives) {
      study::Alternative alt;
      alt.label = a.label;
      try {
        alt.value = study::evaluate_expression(a.expression, lookup);
        if (const std::string ref = sole_reference(a.expression); !ref.empty()) alt.interval = q.interval(ref, q.replicates(ref));
      } catch (const std::exception&) {
        // NaN: shown as not computed.
      }
      r.alternatives.push_back(std::move(alt));
    }
    out.numbers.push_back(std::move(r));
  }
  for (const auto& c : sec.claims) {
    study::ReportClaim r{c.claim, true, {}, c.check ? study::Origin::check : study::Origin::paper};
    for (const auto& cond : c.conditions) {
      try {
        const study::ConditionResult cr = study::evaluate_condition(cond, lookup);
        r.holds = r.holds && cr.holds;
        r.evidence += (r.evidence.empty() ? "" : "; ") + cr.evidence;
      } catch (const std::exception& e) {
        r.holds = false;
        r.evidence += (r.evidence.empty() ? "" : "; ") + fmt::format("not computed: {}", e.what());
      }
    }
    out.claims.push_back(std::move(r));
  }
  return out;
}

}  // namespace

struct ReproduceRun::Impl {
  ReproduceConfig config;
  ReproduceResult result;
};

ReproduceRun::ReproduceRun(ReproduceConfig config) : impl_(std::make_unique<Impl>()) {
  impl_->config = std::move(config);
  if (impl_->config.out.empty()) throw std::invalid_argument("reproduce: no output folder");
}
ReproduceRun::~ReproduceRun() = default;
const ReproduceResult& ReproduceRun::result() const noexcept { return impl_->result; }
const ReproduceConfig& ReproduceRun::config() const noexcept { return impl_->config; }

run::Outcome ReproduceRun::run(const run::ProgressCallback& progress, const run::StopToken& stop) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const ReproduceConfig& o = impl_->config;
  const study::PaperPlan& plan = o.plan;
  const std::filesystem::path& dir = o.out;
  std::filesystem::create_directories(dir);
  ReproduceResult& result = impl_->result;
  result = {};
  study::Report& report = result.report;
  report.title = "poresift reproduces Vyas, Gao, Umbanhowar, Ottino & Lueptow, \"Impacts of packed bed polydispersity "
                 "and deformation on fine particle transport\"";
  report.quick = o.quick;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  run::Collective* ranks = o.ranks && o.ranks->size() > 1 ? o.ranks.get() : nullptr;
  const std::size_t parallel = o.jobs > 0 ? o.jobs : (ranks != nullptr ? 1 : hw);
  // Spread: each rank runs one case at a time (rank 0 `parallel`), sharing its node's threads.
  const std::size_t sharing = ranks != nullptr ? static_cast<std::size_t>(ranks->node_size()) - 1 + parallel : parallel;
  const std::size_t threads_per_case = std::max<std::size_t>(1, hw / sharing);
  const std::filesystem::path cache_root = dir / (o.quick ? "cache-quick" : "cache");
  if (ranks != nullptr && ranks->rank() != 0) {
    Schedule s = schedule(plan, o.quick, cache_root, static_cast<int>(threads_per_case), false);
    serve_cases(s, *ranks, stop);
    return stop.requested() ? run::Outcome::stopped : run::Outcome::finished;
  }
  report.machine = fmt::format("{} hardware threads; {} jobs at a time, {} thread{} each; plan {}", hw, parallel,
                               threads_per_case, threads_per_case == 1 ? "" : "s", plan.source.string());
  if (ranks != nullptr)
    report.machine += fmt::format("; spread over {} MPI ranks (rank 0's node: {} hardware threads)", ranks->size(), hw);

  if (progress) progress({0.0, "closed forms (Figs. 2, 8, 9)"});
  std::vector<study::ReportSection> sections = closed_form_sections(dir, o.figures);
  result.thresholds_dir = dir / "thresholds";

  Schedule s = schedule(plan, o.quick, cache_root, static_cast<int>(threads_per_case), true);
  result.cases_cached = s.runs.cases.size() - s.jobs.size();
  const std::size_t slots = parallel + (ranks != nullptr ? static_cast<std::size_t>(ranks->size() - 1) : 0);
  if (progress)
    progress({0.0, fmt::format("{} beds and fines runs: {} cached, {} to run ({} at a time)", s.runs.cases.size(),
                               result.cases_cached, s.jobs.size(), slots)});
  const bool finished = run_schedule(s, parallel, ranks, progress, stop);
  for (const auto& c : s.runs.cases) result.cases.push_back({c.name, c.bed, c.cached, c.wall_time_s});
  if (!finished) return run::Outcome::stopped;

  const Quantities q(s.runs);
  std::vector<io::FigureManifest> manifest;
  for (const auto& sec : plan.sections) {
    study::ReportSection out = evaluate_section(sec, q);
    for (auto& f : section_data(sec, s.runs, q, dir, out)) manifest.push_back(std::move(f));
    if (!o.figures) out.figures.clear();
    // The cases a section rests on: its figures' and those its numbers and claims name (a section
    // without figures, e.g. the sensitivity study, is no less made of runs).
    std::set<std::string> used = section_cases(sec);
    bool cached = !used.empty();
    double wall = 0.0;
    for (const auto& c : s.runs.cases) {
      if (used.count(c.plan_case) == 0) continue;
      cached = cached && c.cached;
      wall += c.wall_time_s;
    }
    out.cached = cached;
    out.wall_time_s = wall;
    sections.push_back(std::move(out));
  }
  std::stable_sort(sections.begin(), sections.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  report.sections = std::move(sections);
  if (o.figures) {
    result.figures_manifest = dir / "figures.json";
    io::write_figures_manifest(result.figures_manifest, manifest);
    if (o.draw_figures) o.draw_figures(result.thresholds_dir, result.figures_manifest);
  }
  report.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count();
  io::write_report(dir, report);
  result.totals = study::totals(report);
  return run::Outcome::finished;
}

std::vector<PlannedCase> planned_cases(const ReproduceConfig& config) {
  const std::filesystem::path cache_root = config.out / (config.quick ? "cache-quick" : "cache");
  const Schedule s = schedule(config.plan, config.quick, cache_root, 1, false);
  std::vector<PlannedCase> out;
  std::vector<std::size_t> order;  // the jobs first, in the order they start, then the cached cases
  for (const Job& j : s.jobs) order.push_back(j.case_index);
  for (std::size_t k = 0; k < s.runs.cases.size(); ++k)
    if (s.runs.cases[k].cached) order.push_back(k);
  for (const std::size_t k : order) {
    const CaseRun& c = s.runs.cases[k];
    PlannedCase p{c.name, c.bed, c.cached, c.cached ? 0.0 : c.estimate_core_s, {}};
    if (c.job != kNoJob)
      for (const std::size_t a : s.jobs[c.job].after) p.after.push_back(s.runs.cases[s.jobs[a].case_index].name);
    out.push_back(std::move(p));
  }
  return out;
}

std::string summary_json(const ReproduceRun& run, int indent) {
  const ReproduceResult& r = run.result();
  return io::reproduce_summary_json({run.config().out, run.config().quick, r.report.sections.size(), r.cases.size(),
                                     r.cases_cached, r.totals, r.report.wall_time_s},
                                    indent);
}

}  // namespace poresift::reproduce
