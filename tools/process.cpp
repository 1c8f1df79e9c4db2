#include "tools/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <stdexcept>

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

volatile sig_atomic_t g_interrupted = 0;
extern "C" void onTerminationSignal(int) { g_interrupted = 1; }

fs::path executableDir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p.parent_path();
}

/// The script: $ENV, else beside the executable (CMake copies it into the binary folder), else
/// the source tree's tools/ (ROLAB_TOOLS_DIR); empty when none exists.
fs::path findScript(const PlotScript& s) {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv(s.env.c_str())) candidates.emplace_back(env);
  if (const fs::path d = executableDir(); !d.empty()) candidates.push_back(d / s.file);
#ifdef ROLAB_TOOLS_DIR
  candidates.push_back(fs::path(ROLAB_TOOLS_DIR) / s.file);
#endif
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) return c;
  }
  return {};
}

}  // namespace

double monotonicSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

bool runPlotScript(const PlotScript& s, const fs::path& dir, const std::string& cmd) {
  const fs::path script = findScript(s);
  if (script.empty()) {
    std::fprintf(stderr, "rolab %s: plots skipped: %s not found beside rolab or in tools/ (set %s)\n", cmd.c_str(),
                 s.file.c_str(), s.env.c_str());
    return false;
  }
  // Debian's /usr/bin/python3 has python3-matplotlib; another python3 first on PATH may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    std::fprintf(stderr, "rolab %s: plots skipped: cannot start %s\n", cmd.c_str(), python.c_str());
    return false;
  }
  if (pid == 0) {
    // The plots die with rolab: a killed run leaves no drawing child behind.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(126);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, STDOUT_FILENO);
    execlp(python.c_str(), python.c_str(), script.c_str(), dir.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  bool stopped = false;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    // A termination request (trapInterrupts) stops the plots too; the caller then gives up.
    if (interrupted() && !stopped) {
      kill(pid, SIGTERM);
      stopped = true;
    }
  }
  if (stopped || interrupted()) return false;
  if (!WIFEXITED(status) || WEXITSTATUS(status) == 127) {
    std::fprintf(stderr, "rolab %s: plots skipped: could not run %s (install python3 and python3-matplotlib)\n",
                 cmd.c_str(), python.c_str());
    return false;
  }
  if (WEXITSTATUS(status) == 3) return false;  // the script said matplotlib is missing (one line)
  if (WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "rolab %s: %s failed (exit status %d); %s\n", cmd.c_str(), s.file.c_str(),
                 WEXITSTATUS(status), s.complete.c_str());
    return false;
  }
  return true;
}

void trapInterrupts() {
  struct sigaction sa {};
  sa.sa_handler = onTerminationSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
}

bool interrupted() { return g_interrupted != 0; }

pid_t forkChild(const std::function<int()>& body, const std::string& stdout_path, const std::string& stderr_path,
                int close_fd) {
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGHUP, SIG_DFL);
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(126);  // the parent died before prctl took effect
    if (close_fd >= 0) close(close_fd);
    const int in = open("/dev/null", O_RDONLY);
    const int out = open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || err < 0) _exit(126);
    dup2(in, 0);
    dup2(out, 1);
    dup2(err, 2);
    const int rc = body();
    std::fflush(stdout);
    std::fflush(stderr);
    _exit(rc);
  }
  setpgid(pid, pid);  // also here: the parent may signal the group before the child ran setpgid
  return pid;
}

PoolOutcome runPool(std::size_t count, int jobs, double time_limit_s, const PoolHooks& hooks) {
  struct Running {
    std::size_t task;
    double start_s;
    bool timed_out;
  };
  PoolOutcome result;
  std::map<pid_t, Running> running;
  std::size_t next = 0;
  while (next < count || !running.empty()) {
    if (interrupted()) {
      for (auto& [pid, r] : running) kill(-pid, SIGKILL);
      for (auto& [pid, r] : running) {
        int st;
        while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
        }
        hooks.abandoned(r.task);
      }
      result.interrupted = true;
      break;
    }
    while (static_cast<int>(running.size()) < jobs && next < count) {
      const pid_t pid = hooks.start(next);
      running.emplace(pid, Running{next, monotonicSeconds(), false});
      ++next;
    }
    int status = 0;
    const pid_t done = waitpid(-1, &status, WNOHANG);
    if (done > 0) {
      auto it = running.find(done);
      if (it == running.end()) continue;
      const Running r = it->second;
      running.erase(it);
      hooks.finished(r.task, status, r.timed_out, monotonicSeconds() - r.start_s);
      ++result.executed;
      hooks.tick(result.executed);
      continue;
    }
    const double now = monotonicSeconds();
    for (auto& [pid, r] : running) {
      if (!r.timed_out && now - r.start_s > time_limit_s) {
        r.timed_out = true;
        kill(-pid, SIGKILL);
        kill(pid, SIGKILL);
      }
    }
    hooks.tick(result.executed);
    const timespec pause{0, 20'000'000};
    nanosleep(&pause, nullptr);
  }
  return result;
}

}  // namespace rolab::tools
