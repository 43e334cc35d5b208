// poresift reproduce: every figure and number of the paper from one command, with a report that
// sets ours beside theirs (report.md, report.html, report.json in --out).
//
// The run is reproduce::ReproduceRun (reproduce/reproduce.hpp): the plan's beds and fines runs in
// worker threads of this process, cached under DIR/cache by the hash of their configuration (a
// rerun or an interrupted reproduce reuses what is finished; interrupted cases resume from their
// checkpoints), then the report. This file maps the options, draws the figures (plots/thresholds.py,
// plots/reproduce.py) and prints. --quick runs the same studies at reduced size. Under
// `mpirun -np N` (or srun) the cases are spread over the ranks (rank 0 hands them out and writes
// the report; the cache must be on a shared file system); --dry-run lists the cases and their
// estimated cost without running anything, to size an allocation.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "commands.hpp"
#include "plotting.hpp"
#include "poresift/io/input_error.hpp"
#include "poresift/io/paper_plan.hpp"
#include "poresift/reproduce/reproduce.hpp"

namespace poresift::cli {
namespace {

struct ReproduceOptions {
  std::string out = "reproduce";
  std::string plan;  // empty: studies/paper.toml
  bool quick = false;
  bool no_plot = false;
  bool json = false;
  bool quiet = false;
  bool dry_run = false;
  int jobs = 0;  // 0: one per hardware thread
};

// The cases, what they cost and what they wait for; the total, and what it means for an allocation.
int print_dry_run(const reproduce::ReproduceConfig& config, bool json) {
  const std::vector<reproduce::PlannedCase> cases = reproduce::planned_cases(config);
  // The longest chain of cases that wait for each other bounds the wall time from below however
  // many ranks run it (planned_cases lists a case after those it waits for).
  double total = 0.0, longest_chain = 0.0;
  std::size_t to_run = 0;
  std::map<std::string, double> chain_end;
  for (const auto& c : cases) {
    total += c.estimate_core_s;
    double start = 0.0;
    for (const auto& a : c.after) start = std::max(start, chain_end[a]);
    chain_end[c.name] = start + c.estimate_core_s;
    longest_chain = std::max(longest_chain, chain_end[c.name]);
    to_run += c.cached ? 0 : 1;
  }
  if (json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& c : cases)
      list.push_back({{"name", c.name}, {"kind", c.bed ? "bed" : "fines"}, {"cached", c.cached},
                      {"estimate_core_s", c.estimate_core_s}, {"after", c.after}});
    std::cout << nlohmann::json{{"out", config.out.string()}, {"quick", config.quick}, {"cases", list},
                                {"to_run", to_run}, {"estimate_core_s", total}, {"longest_chain_s", longest_chain}}
                     .dump()
              << '\n';
    return 0;
  }
  std::cout << fmt::format("{:<44} {:<5} {:>10}  {}\n", "case", "kind", "core-s", "after");
  for (const auto& c : cases) {
    std::string after;
    for (const auto& a : c.after) after += (after.empty() ? "" : ", ") + a;
    std::cout << fmt::format("{:<44} {:<5} {:>10}  {}\n", c.name, c.bed ? "bed" : "fines",
                             c.cached ? std::string("cached") : fmt::format("{:.0f}", c.estimate_core_s), after);
  }
  std::cout << fmt::format("{} cases, {} to run: about {} on one core (estimates within ~2x); the longest chain of "
                           "cases that wait for each other, {}, is the least it can take on any number of ranks\n",
                           cases.size(), to_run, format_duration(total), format_duration(longest_chain));
  return 0;
}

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

int run(ReproduceOptions& o) {
  reproduce::ReproduceConfig config;
  try {
    config.plan = io::read_paper_plan(o.plan.empty() ? default_plan() : std::filesystem::path(o.plan));
  } catch (const io::InputError& e) {
    throw UsageError(std::string("--plan: ") + e.what());
  }
  config.quick = o.quick;
  if (o.dry_run) {
    config.out = o.out;
    try {
      return is_root() ? print_dry_run(config, o.json) : 0;
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--plan: ") + e.what());
    }
  }
  config.out = is_root() ? prepare_output_directory(o.out) : std::filesystem::path(o.out);
  config.ranks = mpi_ranks();
  config.jobs = static_cast<std::size_t>(o.jobs);
  config.figures = !o.no_plot;
  config.draw_figures = [](const std::filesystem::path& thresholds, const std::filesystem::path& manifest) {
    run_plot_script("thresholds.py", {thresholds.string()});
    run_plot_script("reproduce.py", {manifest.string()});
  };
  std::optional<reproduce::ReproduceRun> run_storage;
  try {
    run_storage.emplace(std::move(config));
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--plan: ") + e.what());
  }
  reproduce::ReproduceRun& run = *run_storage;
  InterruptGuard interrupt;
  const run::ProgressCallback progress = [](const run::Progress& p) { std::cerr << p.detail << "\n"; };
  const bool stopped =
      run.run(o.quiet || !is_root() ? run::ProgressCallback{} : progress, interrupt.token()) == run::Outcome::stopped;
  if (!is_root()) return stopped ? 130 : 0;
  if (stopped) {
    std::cerr << fmt::format("poresift reproduce: interrupted; finished beds and runs are kept under {} — the same "
                             "command resumes\n",
                             (run.config().out / (o.quick ? "cache-quick" : "cache")).string());
    return 130;
  }
  const reproduce::ReproduceResult& r = run.result();
  if (o.json) {
    std::cout << reproduce::summary_json(run, -1) << '\n';
  } else {
    const study::ReportTotals& t = r.totals;
    std::cout << fmt::format("wrote {}/report.md, report.html, report.json: of the paper's numbers {} agree, {} differ, {} "
                             "cannot be compared; of its claims {} hold, {} fail; our own checks: {} hold, {} fail ({})\n",
                             run.config().out.string(), t.numbers_agree, t.numbers_differ, t.numbers_not_compared,
                             t.claims_hold, t.claims_fail, t.checks_hold, t.checks_fail, format_duration(r.report.wall_time_s));
  }
  return 0;
}

}  // namespace

Subcommand add_reproduce_command(CLI::App& root) {
  auto o = std::make_shared<ReproduceOptions>();
  CLI::App* app = root.add_subcommand(
      "reproduce", "Every figure and number of the paper, with a report (md, html, json) that sets ours beside theirs.\n"
                   "Under mpirun -np N (or srun) the cases are spread over the ranks; --dry-run sizes an allocation");
  app->add_option("--out", o->out, "Output directory (created if missing; finished work under it is reused)")
      ->default_val("reproduce");
  app->add_option("--plan", o->plan, "The plan: beds, fines runs, figures, the paper's numbers and claims (default: "
                                     "studies/paper.toml)");
  app->add_option("--jobs", o->jobs, "Beds and fines runs at a time (0: one per hardware thread; each gets the "
                                     "threads left)")
      ->check(CLI::Range(0, 64));
  app->add_flag("--dry-run", o->dry_run, "List the cases, which are cached, their estimated cost (core-seconds) and "
                                         "what each waits for; run nothing (to size an allocation: mpirun / srun)");
  app->add_flag("--quick", o->quick, "The same studies at reduced size (minutes): qualitative claims are checked");
  app->add_flag("--no-plot", o->no_plot, "Write the data and the report without running matplotlib");
  app->add_flag("--json", o->json, "Print a JSON summary on stdout");
  app->add_flag("--quiet", o->quiet, "No progress on stderr");
  return {app, [o]() -> int { return run(*o); }};
}

}  // namespace poresift::cli
