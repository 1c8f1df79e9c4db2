#include "tools/study_runs.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "scenarios/study.h"
#include "tools/commands.h"
#include "tools/pipeline.h"
#include "tools/process.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

std::string padded(const char* prefix, long value, int width) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s%0*ld", prefix, width, value);
  return buf;
}

std::string shellQuote(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("-_./=:,+%@", c) != nullptr;
  });
  if (plain) return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// The command that re-runs one unit alone (entry.json's "command").
std::string runCommandLine(const eval::StudyInfo& s, int variation, std::uint64_t seed) {
  std::string cmd = "rolab run " + shellQuote(s.scenario_path) + " --seed " + std::to_string(seed);
  for (const auto& o : s.variations[static_cast<std::size_t>(variation)].overrides) cmd += " --set " + shellQuote(o);
  return cmd + " --no-video --no-plots";
}

std::string lastLine(const fs::path& p) {
  std::ifstream in(p);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  constexpr std::size_t kLongest = 300;
  if (last.size() > kLongest) last = last.substr(0, kLongest) + "...";
  return last;
}

pid_t startRun(const eval::StudyInfo& s, StudyJob& job, int lock_fd) {
  job.dir = std::make_unique<StagedDir>(job.final_dir, ".partial-" + std::to_string(getpid()));
  const fs::path& staging = job.dir->staging;
  // --no-plots: the study plots its summary; per-run plots would cost seconds of Python per run.
  std::vector<std::string> args = {s.scenario_path, "--quiet", "--no-video", "--no-plots", "--seed", std::to_string(job.seed)};
  for (const auto& o : s.variations[static_cast<std::size_t>(job.variation)].overrides) {
    args.push_back("--set");
    args.push_back(o);
  }
  args.push_back("--out");
  args.push_back((staging / "run").string());
  // Forking without exec saves loading the binary's libraries again, which costs more CPU
  // (~0.2 s) than a short run itself.
  return forkChild([&args] { return runCommand(args); }, (staging / "stdout.txt").string(),
                   (staging / "stderr.txt").string(), lock_fd);
}

std::string describeStatus(int status, bool timed_out, const StudyJob& job, double limit_s) {
  if (timed_out) {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", limit_s);
    return "time limit of " + std::string(limit) + " s exceeded (killed)";
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return "killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0) {
    std::string r = "exit status " + std::to_string(WEXITSTATUS(status));
    const std::string last = lastLine(job.dir->staging / "stderr.txt");
    if (!last.empty()) r += ": " + last;
    return r;
  }
  return {};
}

/// Writes the unit's entry.json and renames its staging folder into place; returns the reason it
/// failed (empty when it finished).
std::string finishRun(StudyJob& job, int status, bool timed_out, double wall_s, const eval::StudyInfo& s) {
  const fs::path& staging = job.dir->staging;
  std::string reason = describeStatus(status, timed_out, job, s.time_limit_s);
  if (reason.empty() && !fs::is_regular_file(staging / "run" / "metrics.json")) reason = "no run folder written";
  std::error_code ec;
  fs::remove(staging / "stdout.txt", ec);
  if (!reason.empty()) fs::remove_all(staging / "run.partial", ec);
  eval::Json e = eval::Json::object();
  e["variation"] = job.variation;
  e["variation_name"] = s.variations[static_cast<std::size_t>(job.variation)].name;
  e["run"] = job.run;
  e["seed"] = std::to_string(job.seed);
  e["status"] = reason.empty() ? "ok" : "failed";
  e["reason"] = reason;
  e["command"] = runCommandLine(s, job.variation, job.seed);
  e["wall_s"] = wall_s;
  writeFileAtomic(staging / "entry.json", e.dump() + "\n");
  job.dir->commit();
  return reason;
}

}  // namespace

fs::path unitDir(const fs::path& root, int variation, int run) {
  return root / "runs" / padded("v", variation, 3) / padded("r", run, 5);
}

std::vector<StudyJob> pendingJobs(const eval::StudyInfo& s, const fs::path& root, long* in_shard) {
  std::vector<StudyJob> pending;
  *in_shard = 0;
  for (int v = 0; v < static_cast<int>(s.variations.size()); ++v) {
    for (int i = 0; i < s.runs; ++i) {
      const long unit = static_cast<long>(v) * s.runs + i;
      if (!eval::inShard(unit, s.shard)) continue;
      ++*in_shard;
      const fs::path final_dir = unitDir(root, v, i);
      if (fs::is_regular_file(final_dir / "entry.json")) continue;
      StudyJob job;
      job.unit = unit;
      job.variation = v;
      job.run = i;
      job.seed = scenarios::runSeed(s.seed, i);
      job.final_dir = final_dir;
      pending.push_back(std::move(job));
    }
  }
  return pending;
}

StudyPoolResult runStudyJobs(const eval::StudyInfo& s, std::vector<StudyJob> pending, int jobs, bool quiet,
                             int lock_fd) {
  StudyPoolResult result;
  Progress progress("study", static_cast<long>(pending.size()), !quiet);
  PoolHooks hooks;
  hooks.start = [&](std::size_t t) { return startRun(s, pending[t], lock_fd); };
  hooks.finished = [&](std::size_t t, int status, bool timed_out, double wall_s) {
    StudyJob& job = pending[t];
    const std::string reason = finishRun(job, status, timed_out, wall_s, s);
    if (reason.empty()) return;
    ++result.failed;
    if (!quiet)
      std::fprintf(stderr, "%srolab study: %s run %d failed: %s\n", isatty(STDERR_FILENO) == 1 ? "\r\033[K" : "",
                   s.variations[static_cast<std::size_t>(job.variation)].name.c_str(), job.run, reason.c_str());
  };
  hooks.abandoned = [&](std::size_t t) { pending[t].dir.reset(); };  // removes the staging folder
  hooks.tick = [&](long executed) { progress.update(executed); };
  const PoolOutcome out = runPool(pending.size(), jobs, s.time_limit_s, hooks);
  result.executed = out.executed;
  result.interrupted = out.interrupted;
  if (!result.interrupted) progress.finish();
  return result;
}

}  // namespace rolab::tools
