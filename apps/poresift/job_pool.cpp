#include "job_pool.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "cli_support.hpp"

extern char** environ;

namespace poresift::cli {
namespace {

pid_t spawn(const ChildJob& job) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, job.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, job.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const auto& a : job.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error(fmt::format("cannot start {}: {}", job.argv[0], std::strerror(rc)));
  return pid;
}

}  // namespace

PoolResult run_jobs(const std::vector<ChildJob>& jobs, std::size_t parallel, const InterruptGuard& interrupt,
                    const std::function<void(std::size_t)>& on_start,
                    const std::function<void(std::size_t, const ChildOutcome&)>& on_done,
                    std::vector<ChildOutcome>& outcomes) {
  using clock = std::chrono::steady_clock;
  enum class State { waiting, running, succeeded, failed };
  for (const ChildJob& j : jobs)
    for (const std::size_t d : j.after)
      if (d >= jobs.size()) throw std::logic_error(fmt::format("run_jobs: a job waits on job {} of {}", d, jobs.size()));
  std::vector<State> state(jobs.size(), State::waiting);
  outcomes.assign(jobs.size(), ChildOutcome{});
  std::map<pid_t, std::pair<std::size_t, clock::time_point>> running;
  bool failed = false;
  int forwarded = 0;
  for (;;) {
    const int sig = interrupt.signal();
    if (sig != 0 && forwarded == 0) {
      // A terminal's Ctrl-C reaches the children too; a SIGTERM sent to us alone must be passed on.
      for (const auto& [pid, job] : running) kill(pid, sig);
      forwarded = sig;
    }
    if (sig == 0 && !failed) {
      for (std::size_t i = 0; i < jobs.size() && running.size() < std::max<std::size_t>(1, parallel); ++i) {
        if (state[i] != State::waiting) continue;
        bool ready = true;
        for (const std::size_t d : jobs[i].after) ready = ready && state[d] == State::succeeded;
        if (!ready) continue;
        on_start(i);
        running[spawn(jobs[i])] = {i, clock::now()};
        state[i] = State::running;
      }
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid == 0 || (pid < 0 && errno == EINTR)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (pid < 0) throw std::runtime_error(fmt::format("waitpid: {}", std::strerror(errno)));
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const std::size_t i = it->second.first;
    ChildOutcome& out = outcomes[i];
    out.wall_time_s = std::chrono::duration<double>(clock::now() - it->second.second).count();
    out.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    running.erase(it);
    state[i] = out.exit_status == 0 ? State::succeeded : State::failed;
    if (out.exit_status != 0 && interrupt.signal() == 0) failed = true;
    on_done(i, out);
  }
  if (interrupt.signal() != 0) return PoolResult::interrupted;
  if (failed) return PoolResult::failed;
  for (const State s : state)
    if (s != State::succeeded) return PoolResult::failed;  // unreachable dependencies
  return PoolResult::completed;
}

}  // namespace poresift::cli
