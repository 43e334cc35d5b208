// poresift reproduce: every figure and number of the paper from one command, with a report that
// sets ours beside theirs (report.md, report.html, report.json in --out).
//
// The run is reproduce::ReproduceRun (reproduce/reproduce.hpp): the plan's beds and fines runs in
// worker threads of this process, cached under DIR/cache by the hash of their configuration (a
// rerun or an interrupted reproduce reuses what is finished; interrupted cases resume from their
// checkpoints), then the report. This file maps the options, draws the figures (plots/thresholds.py,
// plots/reproduce.py) and prints. --quick runs the same studies at reduced size.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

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
  int jobs = 0;  // 0: one per hardware thread
};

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
  config.out = prepare_output_directory(o.out);
  config.quick = o.quick;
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
  if (run.run(o.quiet ? run::ProgressCallback{} : progress, interrupt.token()) == run::Outcome::stopped) {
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
