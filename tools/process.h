#pragma once
/// @file process.h
/// @brief Child processes of rolab, in one place: the helper-script launcher (tools/plot_run.py
/// for `rolab run`/`replay`, tools/plot_study.py for `rolab study`/`merge`) and the fork-based
/// worker pool of `rolab study`. POSIX only (fork, waitpid, process groups).
#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace rolab::tools {

/// A Python helper that draws PNGs into a folder.
struct PlotScript {
  std::string file;      ///< "plot_run.py": looked for beside the executable, then in the source tools/
  std::string env;       ///< an environment variable that names the script, looked at first
  std::string complete;  ///< what a failure leaves whole, e.g. "the run folder is complete"
};

/// Runs `script` on `dir` with /usr/bin/python3 (or python3 on PATH), its stdout discarded
/// (rolab's stdout is the folder's path alone), and waits. Never throws and never fails the
/// caller: a missing script, python3 or matplotlib prints at most one line on stderr, prefixed
/// "rolab CMD: " (exit status 3 means the script said matplotlib is missing itself). Returns true
/// when the script succeeded.
bool runPlotScript(const PlotScript& script, const std::filesystem::path& dir, const std::string& cmd);

/// Termination requests (SIGINT, SIGTERM, SIGHUP) set a flag instead of ending the process, from
/// trapInterrupts() on; interrupted() reads it. The pool's children get the default handlers back.
void trapInterrupts();
bool interrupted();

/// Forks a child that runs `body` and exits with its return value: own process group (a
/// terminal's Ctrl-C reaches the parent, which decides), killed when the parent dies
/// (PR_SET_PDEATHSIG), stdin from /dev/null, stdout and stderr into the given files, `close_fd`
/// (if >= 0) closed. Forking without exec saves loading the binary's libraries again; the caller
/// must be single-threaded so the child starts from a consistent state. Returns the child's pid;
/// throws std::runtime_error when fork fails.
pid_t forkChild(const std::function<int()>& body, const std::string& stdout_path, const std::string& stderr_path,
                int close_fd);

/// What the pool calls; tasks are 0 .. count−1, started in that order.
struct PoolHooks {
  std::function<pid_t(std::size_t task)> start;  ///< starts the task's child (forkChild), returns its pid
  /// The child ended: its wait status, whether the pool killed it for the time limit, and the
  /// seconds since it was started.
  std::function<void(std::size_t task, int status, bool timed_out, double wall_s)> finished;
  std::function<void(std::size_t task)> abandoned;  ///< killed and reaped after an interruption
  std::function<void(long executed)> tick;          ///< about every 20 ms and after each task
};
struct PoolOutcome {
  long executed = 0;  ///< tasks that finished (any status)
  bool interrupted = false;
};
/// Runs `count` tasks, at most `jobs` children at a time, each killed (its whole process group)
/// after `time_limit_s`. On interrupted() every running child is killed and abandoned and the
/// pool returns.
PoolOutcome runPool(std::size_t count, int jobs, double time_limit_s, const PoolHooks& hooks);

/// Seconds on the monotonic clock.
double monotonicSeconds();

}  // namespace rolab::tools
