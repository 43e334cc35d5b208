#pragma once
// The shape every run of the library shares (a DEM scene, a bed recipe, a percolation run, a
// throat study, reproduce): a typed config struct in; run(progress, stop), which returns when the
// run is finished or was asked to stop; a result struct out; and, for the long ones, a checkpoint
// struct that io/ reads and writes and that restore() takes back, so that the run resumed
// continues bit for bit. Front ends (the CLI, Python, an MPI driver) only fill the config, pass
// these two and print the result.
//
// This folder is the bottom layer: it includes nothing of poresift.
#include <atomic>
#include <functional>
#include <string>

namespace poresift::run {

// How far a run is, for a progress bar: `fraction` of the whole in [0, 1] (an estimate where the
// cost per step changes), `detail` a short line of what it is doing.
struct Progress {
  double fraction = 0.0;
  std::string detail;
};
using ProgressCallback = std::function<void(const Progress&)>;

// What asks a run to stop: a flag that something else sets (a signal handler, another thread,
// a Python KeyboardInterrupt). Read between steps; the run finishes the step in progress.
// A default StopToken never asks. The flag holds 0 while no stop is asked, else a reason (the CLI
// stores the signal number).
class StopToken {
 public:
  StopToken() = default;
  explicit StopToken(const std::atomic<int>* flag) noexcept : flag_(flag) {}
  bool requested() const noexcept { return flag_ != nullptr && flag_->load(std::memory_order_relaxed) != 0; }
  int reason() const noexcept { return flag_ != nullptr ? flag_->load(std::memory_order_relaxed) : 0; }

 private:
  const std::atomic<int>* flag_ = nullptr;
};

enum class Outcome { finished, stopped };

}  // namespace poresift::run
