#include "cli_support.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <fstream>
#include <iostream>

#include <fmt/format.h>

#include "poresift/bed/bed.hpp"

namespace poresift::cli {

std::shared_ptr<run::Collective>& mpi_ranks() {
  static std::shared_ptr<run::Collective> ranks;
  return ranks;
}
namespace {

// std::from_chars accepts "nan" and "inf"; both are refused by the isfinite check below.
bool to_double(const std::string& text, double& value) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  while (first < last && *first == ' ') ++first;
  while (last > first && last[-1] == ' ') --last;
  if (first < last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && ptr == last && first != last;
}

std::string format_bound(double v) { return fmt::format("{:g}", v); }

}  // namespace

double parse_finite(const std::string& text, const std::string& what) {
  double v = 0.0;
  if (!to_double(text, v) || !std::isfinite(v)) {
    throw UsageError(fmt::format("{}: '{}' is not a finite number", what, text));
  }
  return v;
}

std::vector<double> parse_number_list(const std::string& text, std::size_t n, const std::string& what) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    values.push_back(parse_finite(item, what));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (values.size() != n) {
    throw UsageError(fmt::format("{}: expected {} comma-separated numbers, got {} in '{}'", what, n, values.size(), text));
  }
  return values;
}

CLI::Validator finite_in(double lo, double hi, bool lo_open, bool hi_open) {
  const std::string interval = fmt::format("{}{}, {}{}", lo_open ? '(' : '[', format_bound(lo), format_bound(hi),
                                           hi_open ? ')' : ']');
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0.0;
        if (!to_double(s, v) || !std::isfinite(v)) return fmt::format("'{}' is not a finite number; allowed: {}", s, interval);
        const bool ok_lo = lo_open ? v > lo : v >= lo;
        const bool ok_hi = hi_open ? v < hi : v <= hi;
        if (!ok_lo || !ok_hi) return fmt::format("{} is outside the allowed interval {}", s, interval);
        return {};
      },
      "in " + interval);
}

CLI::Validator positive_finite() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0.0;
        if (!to_double(s, v) || !std::isfinite(v)) return fmt::format("'{}' is not a finite number; allowed: > 0", s);
        if (!(v > 0.0)) return fmt::format("{} must be positive", s);
        return {};
      },
      "> 0");
}

CLI::Validator nonnegative_finite() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0.0;
        if (!to_double(s, v) || !std::isfinite(v)) return fmt::format("'{}' is not a finite number; allowed: >= 0", s);
        if (!(v >= 0.0)) return fmt::format("{} must not be negative", s);
        return {};
      },
      ">= 0");
}

std::array<bool, 3> periodic_option(const std::string& text) {
  const auto axes = bed::parse_periodic_axes(text);
  if (!axes) throw UsageError(fmt::format("--periodic: '{}' is not a set of axes; allowed: a combination of x, y, z, or none", text));
  return *axes;
}

std::filesystem::path prepare_output_directory(const std::string& out) {
  const std::filesystem::path dir(out);
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec)) {
    throw UsageError(fmt::format("--out: '{}' exists and is not a directory", out));
  }
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create directory '{}': {}", out, ec.message()));
  return dir;
}

nlohmann::json number_or_null(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

void print_json(const nlohmann::json& j) { std::cout << j.dump() << '\n'; }


std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  // Rounded once to the unit shown last, so that 119.6 s reads 2m00s, not 1m60s.
  const auto seconds = static_cast<long long>(std::llround(s));
  if (seconds < 60) return fmt::format("{}s", seconds);
  if (seconds < 3600) return fmt::format("{}m{:02}s", seconds / 60, seconds % 60);
  const auto minutes = static_cast<long long>(std::llround(s / 60));
  return fmt::format("{}h{:02}m", minutes / 60, minutes % 60);
}

namespace {
// Set by the handler only; read between steps. A lock-free atomic is what a handler may touch
// besides sig_atomic_t, and it is what run::StopToken reads.
std::atomic<int> g_signal = 0;
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void record_signal(int signo) { g_signal.store(signo, std::memory_order_relaxed); }
struct sigaction g_old_int {}, g_old_term {};
double monotonic_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

InterruptGuard::InterruptGuard() {
  struct sigaction sa {};
  sa.sa_handler = record_signal;
  sigemptyset(&sa.sa_mask);
  g_signal = 0;
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

int InterruptGuard::signal() const noexcept { return g_signal.load(std::memory_order_relaxed); }

run::StopToken InterruptGuard::token() const noexcept { return run::StopToken(&g_signal); }

ProgressBar::ProgressBar(bool quiet) : enabled_(!quiet && isatty(STDERR_FILENO)) {}

void ProgressBar::update(double fraction, double rate, const std::string& detail) {
  if (!enabled_) return;
  const double now = monotonic_seconds();
  if (last_draw_s_ >= 0 && now - last_draw_s_ < 0.25) return;
  last_draw_s_ = now;
  fraction = std::clamp(fraction, 0.0, 1.0);
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  std::cerr << fmt::format("\r[{}{}] {:5.1f}%  {}  ETA {}   ", std::string(static_cast<std::size_t>(filled), '#'),
                           std::string(static_cast<std::size_t>(kWidth - filled), ' '), 100 * fraction, detail,
                           format_duration(rate > 0 ? (1.0 - fraction) / rate : NAN));
  drawn_ = true;
}

run::ProgressCallback ProgressBar::callback() {
  if (!enabled_) return {};
  // The ETA from the rate since the first report of this invocation (the cost per step of a run
  // changes as it goes, so it is an estimate).
  return [this, start_s = -1.0, start_fraction = 0.0](const run::Progress& p) mutable {
    const double now = monotonic_seconds();
    if (start_s < 0) {
      start_s = now;
      start_fraction = p.fraction;
    }
    const double elapsed = now - start_s;
    update(p.fraction, elapsed > 0 ? (p.fraction - start_fraction) / elapsed : 0.0, p.detail);
  };
}

void ProgressBar::finish() {
  if (drawn_) std::cerr << "\n";
  drawn_ = false;
}
void add_long_run_options(CLI::App* app, int& threads, std::string& resume, bool& json, bool& quiet,
                          const std::string& json_description) {
  app->add_option("--threads", threads, "OpenMP threads (0: all; results do not depend on it)")
      ->check(nonnegative_finite())
      ->default_val(0);
  app->add_option("--resume", resume, "Continue from DIR/checkpoint.json, written when a run is interrupted (SIGINT/SIGTERM)");
  app->add_flag("--json", json, json_description);
  app->add_flag("--quiet", quiet, "No progress bar on standard error (it is drawn only when stderr is a terminal)");
}

nlohmann::json read_checkpoint_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError(fmt::format("--resume: cannot open '{}'", path));
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw UsageError(fmt::format("--resume: '{}' is not a checkpoint.json ({})", path, e.what()));
  }
}

}  // namespace poresift::cli
