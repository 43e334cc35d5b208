#pragma once
// Child processes run a few at a time, in dependency order: `poresift reproduce` runs its beds
// and fines runs as `poresift bed` / `poresift percolate` children, so that each keeps its own
// checkpointing, progress and output contract, and two small jobs fill two cores.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace poresift::cli {

class InterruptGuard;

struct ChildJob {
  std::vector<std::string> argv;  // argv[0]: the executable
  std::filesystem::path stdout_path;
  std::filesystem::path stderr_path;
  std::vector<std::size_t> after;  // jobs that must have succeeded first
};

struct ChildOutcome {
  int exit_status = -1;  // 128 + signal when killed by one
  double wall_time_s = 0.0;
};

enum class PoolResult { completed, failed, interrupted };

// Runs every job (at most `parallel` at once). Stops starting new ones after a failure or a
// signal (SIGINT/SIGTERM seen by `interrupt`, forwarded to the running children, which
// checkpoint and exit); waits for the running ones. on_start(i) and on_done(i, outcome) are
// called from this thread. outcomes[i] is filled for every job that ran.
PoolResult run_jobs(const std::vector<ChildJob>& jobs, std::size_t parallel, const InterruptGuard& interrupt,
                    const std::function<void(std::size_t)>& on_start,
                    const std::function<void(std::size_t, const ChildOutcome&)>& on_done,
                    std::vector<ChildOutcome>& outcomes);

}  // namespace poresift::cli
