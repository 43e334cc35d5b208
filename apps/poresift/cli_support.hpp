#pragma once
// Shared pieces of the command line: input checking with messages that say what is wrong and
// what is allowed, and output helpers. Exit codes: 0 success, 1 runtime failure, 2 bad input.
#include <array>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "poresift/io/input_error.hpp"
#include "poresift/run/collective.hpp"
#include "poresift/run/control.hpp"
#include "poresift/run/enum_names.hpp"

namespace poresift::cli {

inline constexpr int kExitRuntimeError = 1;
inline constexpr int kExitUsage = 2;

// Bad input found after parsing (a combination of flags, a value list). Reported like a parse
// error: one line, exit status 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The processes this invocation runs on: null when alone, else mpirun's ranks (main sets it once,
// before any command runs). Only rank 0 prints and writes.
std::shared_ptr<run::Collective>& mpi_ranks();
inline bool is_root() { return !mpi_ranks() || mpi_ranks()->rank() == 0; }

// Parses a whole string as a finite double; throws UsageError naming `what` otherwise.
double parse_finite(const std::string& text, const std::string& what);

// Parses "a,b,c" into exactly n finite numbers.
std::vector<double> parse_number_list(const std::string& text, std::size_t n, const std::string& what);

// CLI11 validators. The description after the option name in --help states what is allowed.
// An interval; lo_open / hi_open exclude the end point.
CLI::Validator finite_in(double lo, double hi, bool lo_open, bool hi_open);
CLI::Validator positive_finite();
CLI::Validator nonnegative_finite();

// The value named `value` in an enum's name table (the library's: run/enum_names.hpp); UsageError
// "OPTION: 'VALUE'; allowed: a, b, c" otherwise.
template <class E, std::size_t N>
E named_choice(const std::string& option, const std::string& value, const std::array<run::NamedValue<E>, N>& table) {
  if (const auto v = run::parse_name(table, value)) return *v;
  throw UsageError(option + ": '" + value + "'; allowed: " + run::allowed_names(table));
}

// --periodic: the axes named ("xy", "xyz", "none"); a UsageError saying what is allowed otherwise.
std::array<bool, 3> periodic_option(const std::string& text);

// Creates the output directory `out` (given by --out) if missing. A path that exists and is not a
// directory is a UsageError; failing to create it is a runtime error.
std::filesystem::path prepare_output_directory(const std::string& out);

// The options every long run (dem, bed, percolate) shares: --threads, --resume, --json, --quiet.
void add_long_run_options(CLI::App* app, int& threads, std::string& resume, bool& json, bool& quiet,
                          const std::string& json_description = "Print one JSON object");

// --resume CHECKPOINT (nothing when empty): `restore(checkpoint)` reads it and restores the run from
// it; what they refuse (an io::InputError naming the file, a std::invalid_argument saying what does
// not fit) becomes a UsageError "--resume: ...".
template <class Restore>
void resume_run(const std::string& checkpoint, Restore&& restore) {
  if (checkpoint.empty()) return;
  try {
    restore(checkpoint);
  } catch (const io::InputError& e) {
    throw UsageError(std::string("--resume: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--resume: ") + e.what());
  }
}

// A checkpoint.json given to --resume, parsed; UsageError ("--resume: ...") if it cannot be
// opened or is not JSON. The caller checks that it is its own kind of checkpoint.
nlohmann::json read_checkpoint_json(const std::string& path);

// JSON null for non-finite values (JSON has no inf or NaN).
nlohmann::json number_or_null(double value);

// Prints `j` on one line of standard output.
void print_json(const nlohmann::json& j);

// "42s", "3m07s", "2h05m"; "?" when not finite. For ETAs.
std::string format_duration(double seconds);

// While alive, SIGINT and SIGTERM only record the signal (the previous handlers are restored on
// destruction): a long run checks signal() between steps, finishes the step, writes a checkpoint
// and exits with 128 + signal. One at a time per process.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  int signal() const noexcept;  // 0 while none arrived
  run::StopToken token() const noexcept;  // what a library run polls
};

// A one-line progress bar on stderr, redrawn at most four times a second, only when stderr is a
// terminal and not `quiet`: "[#####     ]  45.3%  <detail>  ETA 1m02s".
class ProgressBar {
 public:
  explicit ProgressBar(bool quiet);
  // fraction in [0, 1] of the whole run; rate_fraction_per_s: how fast it advances now (for the ETA).
  void update(double fraction, double rate_fraction_per_s, const std::string& detail);
  void finish();  // ends the line, if one was drawn
  // A library run's progress drawn on this bar (empty when the bar is off); the bar must outlive it.
  run::ProgressCallback callback();
  bool enabled() const noexcept { return enabled_; }

 private:
  bool enabled_ = false;
  bool drawn_ = false;
  double last_draw_s_ = -1.0;
};

}  // namespace poresift::cli
