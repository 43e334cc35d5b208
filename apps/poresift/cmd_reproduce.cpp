// poresift reproduce: every figure and number of the paper from one command, with a report that
// sets ours beside theirs (report.md, report.html, report.json in --out).
//
// Sections run in the paper's order; each writes its CSV and PNG into DIR/<section>/ and adds a
// study::ReportSection. Expensive work (beds, fines runs) is cached by the hash of its
// configuration under DIR/cache (io/study_cache.hpp), so a rerun or an interrupted reproduce
// reuses what is finished. --quick runs the same studies at reduced size.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "job_pool.hpp"
#include "plotting.hpp"
#include "poresift/io/csv.hpp"
#include "poresift/io/paper_plan.hpp"
#include "poresift/io/study_cache.hpp"
#include "poresift/io/report.hpp"
#include "poresift/study/paper_closed_forms.hpp"
#include "poresift/study/paper_plan.hpp"
#include "poresift/study/report.hpp"
#include "poresift/study/threshold_curves.hpp"

namespace poresift::cli {
namespace {

struct ReproduceOptions {
  std::string out = "reproduce";
  std::string plan;  // empty: studies/paper.toml
  bool quick = false;
  bool no_plot = false;
  bool json = false;
  bool quiet = false;
  int jobs = 0;  // 0: one per hardware thread
};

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

// Figs. 2, 8, 9: closed forms; no cache needed (milliseconds).
std::vector<study::ReportSection> closed_form_sections(const std::filesystem::path& dir, const ReproduceOptions& o) {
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
  if (!o.no_plot) run_plot_script("thresholds.py", {sub.string()});
  const auto fig = [&](const char* name) { return o.no_plot ? std::vector<std::string>{} : std::vector<std::string>{std::string("thresholds/") + name}; };

  study::ReportSection fig2;
  fig2.id = "fig02";
  fig2.title = "Fig. 2: trapping threshold R_t vs size half-width w (SSS, LLL, SLL, SSL)";
  fig2.figures = fig("fig02_rt_vs_w.png");
  fig2.data = {"thresholds/fig02_rt_vs_w.csv"};
  fig2.numbers = closed_form_numbers([](const std::string& id) { return id == "Rt0" || starts_with(id, "Rt_w") || id == "Rt_pm10pct"; });
  // R_t rises with w for every triad type (the paper's Fig. 2): checked on the curve itself.
  bool rises = true;
  for (std::size_t c = 1; c < w.columns.size(); ++c)
    for (std::size_t r = 1; r < w.rows.size(); ++r)
      if (std::isfinite(w.rows[r][c]) && std::isfinite(w.rows[r - 1][c]) && w.rows[r][c] + 1e-12 < w.rows[r - 1][c] &&
          w.columns[c].find("SSS") != std::string::npos)
        rises = false;
  fig2.claims.push_back({"R_t of the SSS triad rises with w", rises, fmt::format("{} points of w in [0, 0.9]", w.rows.size())});

  study::ReportSection fig8;
  fig8.id = "fig08";
  fig8.title = "Fig. 8: R_t vs overlap delta/D of identical spheres (Eq. 7)";
  fig8.figures = fig("fig08_rt_vs_overlap.png");
  fig8.data = {"thresholds/fig08_rt_vs_overlap.csv"};
  fig8.numbers = closed_form_numbers([](const std::string& id) {
    return starts_with(id, "Rt_overlap") || id == "sealing_overlap" || id == "overlap_limit_Rt7";
  });
  const auto column = [](const study::Table& t, const std::string& name) {
    for (std::size_t c = 0; c < t.columns.size(); ++c)
      if (t.columns[c] == name) return c;
    throw std::logic_error("reproduce: no column " + name);
  };
  const std::size_t rt = column(overlap, "Rt");
  bool overlap_rises = true;
  for (std::size_t r = 1; r < overlap.rows.size(); ++r)
    if (std::isfinite(overlap.rows[r][rt]) && std::isfinite(overlap.rows[r - 1][rt]) &&
        overlap.rows[r][rt] < overlap.rows[r - 1][rt])
      overlap_rises = false;
  fig8.claims.push_back({"R_t rises with delta/D until the throat seals", overlap_rises,
                         fmt::format("{} points of delta/D", overlap.rows.size())});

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
  return {fig2, fig8, fig9};
}

// ---- the plan's studies: beds and fines runs as child processes, cached ----

std::filesystem::path default_plan() {
  if (const char* env = std::getenv("PORESIFT_STUDIES_DIR"); env && *env) return std::filesystem::path(env) / "paper.toml";
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "poresift" / "studies" / "paper.toml";
    if (std::filesystem::exists(installed)) return installed;
  }
  return std::filesystem::path(PORESIFT_STUDIES_DIR_SOURCE) / "paper.toml";
}

std::string number_text(double v) { return fmt::format("{:.17g}", v); }

// One bed or fines run of the plan.
struct CaseRun {
  bool bed = true;
  std::string name;
  std::string label;
  std::filesystem::path entry;  // its cache directory
  std::size_t job = 0;          // index into the job list
  bool cached = false;
  double wall_time_s = 0.0;
  nlohmann::json summary;  // what the child printed with --json
};

struct Runs {
  std::vector<CaseRun> cases;
  const CaseRun* find(std::string_view name) const {
    for (const auto& c : cases)
      if (c.name == name) return &c;
    return nullptr;
  }
};

// The job list of the plan: every bed, then every fines run, with their cache entries. Cached
// cases get no job (job = npos).
constexpr std::size_t kNoJob = static_cast<std::size_t>(-1);

struct Schedule {
  Runs runs;
  std::vector<ChildJob> jobs;
  std::vector<std::size_t> job_case;  // job -> index into runs.cases
};

Schedule schedule(const study::PaperPlan& plan, const ReproduceOptions& o, const std::filesystem::path& cache_root,
                  std::size_t threads_per_child) {
  const io::StudyCache cache(cache_root);
  std::error_code ec;
  const std::string exe = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("cannot find poresift's own executable (/proc/self/exe)");
  Schedule s;
  std::map<std::string, std::size_t> bed_index;  // case name -> runs.cases index
  const auto add_job = [&](std::size_t case_index, std::vector<std::string> argv, std::vector<std::size_t> after) {
    CaseRun& c = s.runs.cases[case_index];
    if (io::StudyCache::complete(c.entry)) {
      c.cached = true;
      c.job = kNoJob;
      return;
    }
    argv.insert(argv.begin(), exe);
    c.job = s.jobs.size();
    s.jobs.push_back({std::move(argv), c.entry / "result.json", c.entry / "log.txt", std::move(after)});
    s.job_case.push_back(case_index);
  };
  const std::string threads = std::to_string(threads_per_child);
  // Beds that grow their own packing first: the others name their entry's packing.csv.
  std::vector<const study::BedCase*> order;
  for (const auto& b : plan.beds)
    if (b.packing_from.empty()) order.push_back(&b);
  for (const auto& b : plan.beds)
    if (!b.packing_from.empty()) order.push_back(&b);
  for (const study::BedCase* b : order) {
    std::filesystem::path packing;
    std::vector<std::size_t> after;
    if (!b->packing_from.empty()) {
      const CaseRun& from = s.runs.cases[bed_index.at(b->packing_from)];
      // Relative to the derived recipe, which lives in its own entry: the cache can be moved.
      packing = std::filesystem::path("..") / from.entry.filename() / "packing.csv";
      if (from.job != kNoJob) after.push_back(from.job);
    }
    const std::string recipe = io::derived_bed_recipe(*b, packing);
    std::vector<std::string> args{"bed", "--config", "recipe.toml", "--json", "--quiet"};
    if (o.quick) {
      args.push_back("--particles");
      args.push_back(std::to_string(plan.quick.bed_particles));
    }
    std::string key = recipe;
    for (const auto& a : args) key += " " + a;
    CaseRun c;
    c.bed = true;
    c.name = b->name;
    c.label = b->label;
    c.entry = cache.entry(b->name, key);
    bed_index[b->name] = s.runs.cases.size();
    s.runs.cases.push_back(c);
    const std::filesystem::path entry = s.runs.cases.back().entry;
    io::write_file_atomically(entry / "recipe.toml", recipe);
    args[2] = (entry / "recipe.toml").string();
    for (const std::string& extra : {std::string("--out"), entry.string(), std::string("--threads"), threads}) args.push_back(extra);
    add_job(s.runs.cases.size() - 1, args, after);
  }
  for (const auto& f : plan.fines) {
    // A copy: the push_back below may move the cases, and a reference would then dangle (it did:
    // a fines run waited on a garbage job index and never started).
    const CaseRun bed = s.runs.cases[bed_index.at(f.bed)];
    const double time = o.quick ? f.time_s * plan.quick.time_factor : f.time_s;
    const std::size_t n = o.quick ? std::min(f.fines, plan.quick.fines) : f.fines;
    std::vector<std::string> args{"percolate", "--bed",      (bed.entry / "bed.csv").string(),
                                  "--R",       number_text(f.R), "--fines", std::to_string(n), "--time", number_text(time),
                                  "--snapshots", number_text(time), "--seed", "1", "--scheme", f.scheme,
                                  "--json", "--quiet", "--no-plot"};
    if (o.quick) args.push_back("--no-vtk");
    if (f.dt_s > 0.0) {
      args.push_back("--dt");
      args.push_back(number_text(f.dt_s));
    }
    // The bed's entry name carries its recipe's hash.
    std::string key = bed.entry.filename().string();
    for (const auto& a : args) key += " " + a;
    CaseRun c;
    c.bed = false;
    c.name = f.name;
    c.label = f.label;
    c.entry = cache.entry(f.name, key);
    s.runs.cases.push_back(c);
    for (const std::string& extra : {std::string("--out"), c.entry.string(), std::string("--threads"), threads}) args.push_back(extra);
    if (std::filesystem::exists(c.entry / "checkpoint.json")) {
      args.push_back("--resume");
      args.push_back((c.entry / "checkpoint.json").string());
    }
    add_job(s.runs.cases.size() - 1, args, bed.job != kNoJob ? std::vector<std::size_t>{bed.job} : std::vector<std::size_t>{});
  }
  return s;
}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("cannot read {}", path.string()));
  return nlohmann::json::parse(in);
}

std::string log_tail(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line, last;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  for (std::size_t i = lines.size() > 8 ? lines.size() - 8 : 0; i < lines.size(); ++i) last += "  " + lines[i] + "\n";
  return last;
}

// Runs the jobs with an overall progress display; throws on failure, returns false if interrupted.
bool run_schedule(Schedule& s, const ReproduceOptions& o, std::size_t parallel) {
  InterruptGuard interrupt;
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  std::size_t done = 0;
  const std::size_t total = s.jobs.size();
  const auto describe = [&](std::size_t j) {
    const CaseRun& c = s.runs.cases[s.job_case[j]];
    return fmt::format("{} {}", c.bed ? "bed" : "fines", c.name);
  };
  std::vector<ChildOutcome> outcomes;
  const PoolResult r = run_jobs(
      s.jobs, parallel, interrupt,
      [&](std::size_t j) {
        if (!o.quiet) std::cerr << fmt::format("  start {}\n", describe(j));
      },
      [&](std::size_t j, const ChildOutcome& out) {
        CaseRun& c = s.runs.cases[s.job_case[j]];
        c.wall_time_s = out.wall_time_s;
        if (out.exit_status == 0) {
          // Finished only if it printed its summary: then the entry is trusted from now on.
          c.summary = read_json_file(c.entry / "result.json");
          io::StudyCache::mark_complete(c.entry);
          ++done;
        }
        if (o.quiet) return;
        const double elapsed = std::chrono::duration<double>(clock::now() - t0).count();
        const double eta = done > 0 && done < total ? elapsed / static_cast<double>(done) * static_cast<double>(total - done) : 0.0;
        std::cerr << fmt::format("[{}/{}] {} {} in {:.1f} s (elapsed {}{})\n", done, total, describe(j),
                                 out.exit_status == 0 ? "done" : fmt::format("stopped (exit {})", out.exit_status),
                                 out.wall_time_s, format_duration(elapsed),
                                 done < total ? ", ETA " + format_duration(eta) : "");
      },
      outcomes);
  if (r == PoolResult::interrupted) return false;
  if (r == PoolResult::failed) {
    for (std::size_t j = 0; j < s.jobs.size(); ++j) {
      if (outcomes[j].exit_status <= 0) continue;
      const CaseRun& c = s.runs.cases[s.job_case[j]];
      throw std::runtime_error(fmt::format("{} failed (exit {}); its log {}:\n{}", describe(j), outcomes[j].exit_status,
                                           (c.entry / "log.txt").string(), log_tail(c.entry / "log.txt")));
    }
    throw std::runtime_error("a job could not run (a job it needs failed)");
  }
  for (auto& c : s.runs.cases)
    if (c.cached) c.summary = read_json_file(c.entry / "result.json");
  return true;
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

// Two columns of a poresift CSV ('#' comments, a header line).
Curve read_columns(const std::filesystem::path& path, const std::string& cx, const std::string& cy) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("cannot read {}", path.string()));
  std::string line;
  std::vector<std::string> header;
  Curve c;
  std::size_t ix = 0, iy = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (header.empty()) {
      header = cells;
      const auto col = [&](const std::string& n) {
        const auto it = std::find(header.begin(), header.end(), n);
        if (it == header.end()) throw std::runtime_error(fmt::format("{}: no column {}", path.string(), n));
        return static_cast<std::size_t>(it - header.begin());
      };
      ix = col(cx);
      iy = col(cy);
      continue;
    }
    c.x.push_back(std::stod(cells.at(ix)));
    c.y.push_back(std::stod(cells.at(iy)));
  }
  return c;
}

class Quantities {
 public:
  explicit Quantities(const Runs& runs) : runs_(runs) {}

  std::optional<double> operator()(std::string_view reference) const {
    const study::Reference r = study::split_reference(reference);
    const CaseRun* c = runs_.find(r.case_name);
    if (c == nullptr) return std::nullopt;
    const nlohmann::json& j = c->summary;
    const auto value = [](const nlohmann::json& v) -> std::optional<double> {
      if (v.is_number()) return v.get<double>();
      return std::nullopt;
    };
    if (!c->bed) {
      if (r.quantity == "normal_preferred")
        return j.at("depth_distribution").at("preferred").get<std::string>() == "normal" ? 1.0 : 0.0;
      return j.contains(r.quantity) ? value(j.at(r.quantity)) : std::nullopt;
    }
    if (r.quantity == "stress_zz") return value(j.at("stress").at(2).at(2));
    if (r.quantity == "full_passage_R" || r.quantity == "R_at_Pp_0999") {
      const auto& t = j.at("throats");
      // Closed throats: P_p never reaches 1 (JSON null for +inf).
      return t.at(r.quantity).is_null() ? std::numeric_limits<double>::infinity() : t.at(r.quantity).get<double>();
    }
    if (r.quantity.rfind("freq_", 0) == 0) return value(j.at("throats").at("configuration_frequencies").at(r.quantity.substr(5)));
    if (r.quantity == "Pp") return passing(*c).at(std::stod(r.argument));
    if (r.quantity == "Pp_maxdiff") {
      const CaseRun* other = runs_.find(r.argument);
      if (other == nullptr) return std::nullopt;
      const Curve& a = passing(*c);
      const Curve& b = passing(*other);
      double worst = 0.0;
      for (std::size_t k = 0; k < a.x.size(); ++k) worst = std::max(worst, std::abs(a.y[k] - b.at(a.x[k])));
      return worst;
    }
    if (r.quantity == "median_overlap" || r.quantity == "overlap_fraction_above") {
      // From the PDF's bins: the resolution of a bin (1/50 of the largest overlap).
      const Curve counts = read_columns(c->entry / "overlap_pdf.csv", "overlap_over_D", "count");
      double total = 0.0;
      for (const double n : counts.y) total += n;
      if (total <= 0.0) return std::nullopt;
      if (r.quantity == "overlap_fraction_above") {
        const double x = std::stod(r.argument);
        double above = 0.0;
        for (std::size_t k = 0; k < counts.x.size(); ++k)
          if (counts.x[k] > x) above += counts.y[k];
        return above / total;
      }
      double below = 0.0;
      for (std::size_t k = 0; k < counts.x.size(); ++k) {
        below += counts.y[k];
        if (below >= 0.5 * total) return counts.x[k];
      }
      return counts.x.back();
    }
    return j.contains(r.quantity) ? value(j.at(r.quantity)) : std::nullopt;
  }

  const Curve& passing(const CaseRun& c) const {
    auto it = passing_.find(c.name);
    if (it == passing_.end()) it = passing_.emplace(c.name, read_columns(c.entry / "passing.csv", "R", "Pp")).first;
    return it->second;
  }

 private:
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

const char* kind_name(study::FigureKind k) {
  switch (k) {
    case study::FigureKind::passing: return "passing";
    case study::FigureKind::overlaps: return "overlaps";
    case study::FigureKind::configurations: return "configurations";
    case study::FigureKind::snapshots: return "snapshots";
  }
  return "?";
}

// Writes the section's data (what its figures show, for users to load) and returns the figure
// manifests for plots/reproduce.py.
nlohmann::json section_data(const study::SectionSpec& sec, const Runs& runs, const Quantities& q,
                            const std::filesystem::path& dir, study::ReportSection& out) {
  const auto sub = dir / sec.id;
  std::filesystem::create_directories(sub);
  nlohmann::json figures = nlohmann::json::array();
  for (const auto& fig : sec.figures) {
    const std::string stem = fig.file.substr(0, fig.file.size() - 4);
    nlohmann::json m{{"kind", kind_name(fig.kind)}, {"out", (sub / fig.file).string()}, {"title", fig.title}};
    nlohmann::json series = nlohmann::json::array();
    const auto rel = [&](const std::string& name) {
      out.data.push_back(sec.id + "/" + name);
      return (sub / name).string();
    };
    switch (fig.kind) {
      case study::FigureKind::passing: {
        std::string csv = "# P_p(R) of the beds (columns by case)\nR";
        const Curve& first = q.passing(*runs.find(fig.cases.front()));
        for (const auto& name : fig.cases) csv += "," + name;
        csv += "\n";
        for (std::size_t k = 0; k < first.x.size(); ++k) {
          csv += fmt::format("{:.6g}", first.x[k]);
          for (const auto& name : fig.cases) csv += fmt::format(",{:.9g}", q.passing(*runs.find(name)).at(first.x[k]));
          csv += "\n";
        }
        const std::string path = rel(stem + ".csv");
        io::write_file_atomically(path, csv);
        m["csv"] = path;
        break;
      }
      case study::FigureKind::overlaps: {
        std::string csv = "# PDFs of the pair overlaps delta/D of the beds\ncase,overlap_over_D,pdf,count\n";
        for (const auto& name : fig.cases) {
          const CaseRun& c = *runs.find(name);
          const Curve pdf = read_columns(c.entry / "overlap_pdf.csv", "overlap_over_D", "pdf");
          const Curve count = read_columns(c.entry / "overlap_pdf.csv", "overlap_over_D", "count");
          for (std::size_t k = 0; k < pdf.x.size(); ++k)
            csv += fmt::format("{},{:.9g},{:.9g},{:.0f}\n", name, pdf.x[k], pdf.y[k], count.y[k]);
        }
        const std::string path = rel(stem + ".csv");
        io::write_file_atomically(path, csv);
        m["csv"] = path;
        break;
      }
      case study::FigureKind::configurations: {
        std::string csv = "# relative frequencies of the throat configurations (by the sizes of the three spheres)\ncase,LLL,SLL,SSL,SSS\n";
        for (const auto& name : fig.cases) {
          csv += name;
          for (const char* k : {"LLL", "SLL", "SSL", "SSS"}) csv += fmt::format(",{:.6g}", *q(name + ":freq_" + k));
          csv += "\n";
        }
        const std::string path = rel(stem + ".csv");
        io::write_file_atomically(path, csv);
        m["csv"] = path;
        break;
      }
      case study::FigureKind::snapshots: {
        for (const auto& name : fig.cases) {
          const CaseRun& c = *runs.find(name);
          const std::string snap = rel(name + "_snapshot.csv");
          const std::string depth = rel(name + "_depth.csv");
          std::filesystem::copy_file(latest_snapshot(c.entry, "snapshot_t"), snap, std::filesystem::copy_options::overwrite_existing);
          std::filesystem::copy_file(latest_snapshot(c.entry, "depth_t"), depth, std::filesystem::copy_options::overwrite_existing);
          series.push_back({{"case", name},
                            {"label", c.label},
                            {"snapshot", snap},
                            {"depth", depth},
                            {"trapped_fraction", c.summary.value("trapped_fraction", 0.0)},
                            {"time", c.summary.value("time", 0.0)}});
        }
        break;
      }
    }
    if (fig.kind != study::FigureKind::snapshots) {
      for (const auto& name : fig.cases) {
        const CaseRun& c = *runs.find(name);
        const bool dashed = std::find(fig.dashed.begin(), fig.dashed.end(), name) != fig.dashed.end();
        series.push_back({{"case", name}, {"label", c.label}, {"dashed", dashed}});
      }
    }
    m["series"] = series;
    figures.push_back(m);
    out.figures.push_back(sec.id + "/" + fig.file);
  }
  return figures;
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
    r.unit = n.unit;
    r.note = n.note;
    try {
      r.ours = study::evaluate_expression(n.expression, lookup);
    } catch (const std::exception& e) {
      r.note = fmt::format("not computed: {}. {}", e.what(), n.note);
    }
    out.numbers.push_back(std::move(r));
  }
  for (const auto& c : sec.claims) {
    study::ReportClaim r{c.claim, true, {}};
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

int run(ReproduceOptions& o) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  study::PaperPlan plan;
  try {
    plan = io::read_paper_plan(o.plan.empty() ? default_plan() : std::filesystem::path(o.plan));
  } catch (const io::InputError& e) {
    throw UsageError(std::string("--plan: ") + e.what());
  }
  const auto dir = prepare_output_directory(o.out);
  study::Report report;
  report.title = "poresift reproduces Vyas, Gao, Umbanhowar, Ottino & Lueptow, \"Impacts of packed bed polydispersity "
                 "and deformation on fine particle transport\"";
  report.quick = o.quick;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t parallel = o.jobs > 0 ? static_cast<std::size_t>(o.jobs) : hw;
  const std::size_t threads_per_child = std::max<std::size_t>(1, hw / parallel);
  report.machine = fmt::format("{} hardware threads; {} jobs at a time, {} thread{} each; plan {}", hw, parallel,
                               threads_per_child, threads_per_child == 1 ? "" : "s", plan.source.string());

  if (!o.quiet) std::cerr << "closed forms (Figs. 2, 8, 9)\n";
  std::vector<study::ReportSection> sections = closed_form_sections(dir, o);

  Schedule s;
  try {
    s = schedule(plan, o, dir / (o.quick ? "cache-quick" : "cache"), threads_per_child);
  } catch (const io::InputError& e) {
    throw UsageError(std::string("--plan: ") + e.what());
  }
  if (!o.quiet)
    std::cerr << fmt::format("{} beds and fines runs: {} cached, {} to run ({} at a time)\n", s.runs.cases.size(),
                             s.runs.cases.size() - s.jobs.size(), s.jobs.size(), parallel);
  if (!run_schedule(s, o, parallel)) {
    std::cerr << fmt::format("poresift reproduce: interrupted; finished beds and runs are kept under {} — the same "
                             "command resumes\n", (dir / (o.quick ? "cache-quick" : "cache")).string());
    return 130;
  }
  const Quantities q(s.runs);
  nlohmann::json manifest{{"figures", nlohmann::json::array()}};
  for (const auto& sec : plan.sections) {
    study::ReportSection out = evaluate_section(sec, q);
    nlohmann::json figs = section_data(sec, s.runs, q, dir, out);
    for (auto& f : figs) manifest["figures"].push_back(f);
    if (o.no_plot) out.figures.clear();
    bool cached = true;
    double wall = 0.0;
    for (const auto& c : s.runs.cases) {
      bool used = false;
      for (const auto& f : sec.figures) used = used || std::find(f.cases.begin(), f.cases.end(), c.name) != f.cases.end();
      if (!used) continue;
      cached = cached && c.cached;
      wall += c.wall_time_s;
    }
    out.cached = cached;
    out.wall_time_s = wall;
    sections.push_back(std::move(out));
  }
  std::stable_sort(sections.begin(), sections.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  report.sections = std::move(sections);
  if (!o.no_plot) {
    io::write_file_atomically(dir / "figures.json", manifest.dump(1) + "\n");
    run_plot_script("reproduce.py", {(dir / "figures.json").string()});
  }
  report.wall_time_s = std::chrono::duration<double>(clock::now() - t0).count();
  io::write_report(dir, report);
  const study::ReportTotals t = study::totals(report);
  if (o.json) {
    nlohmann::json j{{"out", dir.string()},
                     {"report", (dir / "report.md").string()},
                     {"quick", o.quick},
                     {"sections", report.sections.size()},
                     {"cases", s.runs.cases.size()},
                     {"cases_cached", s.runs.cases.size() - s.jobs.size()},
                     {"numbers_agree", t.numbers_agree},
                     {"numbers_differ", t.numbers_differ},
                     {"numbers_not_compared", t.numbers_not_compared},
                     {"claims_hold", t.claims_hold},
                     {"claims_fail", t.claims_fail},
                     {"wall_time_s", report.wall_time_s}};
    print_json(j);
  } else {
    std::cout << fmt::format("wrote {}/report.md, report.html, report.json: {} numbers agree, {} differ, {} not compared; "
                             "{} claims hold, {} fail ({})\n",
                             dir.string(), t.numbers_agree, t.numbers_differ, t.numbers_not_compared, t.claims_hold,
                             t.claims_fail, format_duration(report.wall_time_s));
  }
  return 0;
}

}  // namespace

Subcommand add_reproduce_command(CLI::App& root) {
  auto o = std::make_shared<ReproduceOptions>();
  CLI::App* app = root.add_subcommand(
      "reproduce", "Every figure and number of the paper, with a report (md, html, json) that sets ours beside theirs");
  app->add_option("--out", o->out, "Output directory (created if missing; finished work under it is reused)")
      ->default_val("reproduce");
  app->add_option("--plan", o->plan, "The plan: beds, fines runs, figures, the paper's numbers and claims (default: "
                                     "studies/paper.toml)");
  app->add_option("--jobs", o->jobs, "Beds and fines runs at a time (0: one per hardware thread; each gets the "
                                     "threads left)")
      ->check(CLI::Range(0, 64));
  app->add_flag("--quick", o->quick, "The same studies at reduced size (minutes): qualitative claims are checked");
  app->add_flag("--no-plot", o->no_plot, "Write the data and the report without running matplotlib");
  app->add_flag("--json", o->json, "Print a JSON summary on stdout");
  app->add_flag("--quiet", o->quiet, "No progress on stderr");
  return {app, [o]() -> int { return run(*o); }};
}

}  // namespace poresift::cli
