#pragma once
/// @file study_runs.h
/// @brief The runs of `rolab study` (tools/study.h describes the folder): which units are still
/// to do, and running them as child processes through the worker pool (tools/process.h), each
/// finished one renamed into runs/vVVV/rRRRRR/ with its entry.json.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "eval/study_summary.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

/// One unit of a study to run.
struct StudyJob {
  long unit = 0;
  int variation = 0, run = 0;
  std::uint64_t seed = 0;
  std::filesystem::path final_dir;
  /// FINAL.partial-PID while the unit runs (created when it starts, renamed when it ends, removed
  /// when the study is interrupted).
  std::unique_ptr<StagedDir> dir;
};

/// The folder of unit (variation, run) under the study folder `root`.
std::filesystem::path unitDir(const std::filesystem::path& root, int variation, int run);

/// The units of s's shard without an entry.json under `root`, in unit order; `in_shard` gets how
/// many units the shard has in all.
std::vector<StudyJob> pendingJobs(const eval::StudyInfo& s, const std::filesystem::path& root, long* in_shard);

struct StudyPoolResult {
  long executed = 0, failed = 0;
  bool interrupted = false;
};
/// Runs `pending`, at most `jobs` at a time, each a fork of this binary running `rolab run`
/// (runCommand) with the unit's seed and overrides, so a crash or a hang ends that run only;
/// `lock_fd` (the folder lock) is closed in the children. Progress and failures on stderr unless
/// `quiet`. Interrupted (tools/process.h), it removes the unfinished staging folders and returns.
StudyPoolResult runStudyJobs(const eval::StudyInfo& s, std::vector<StudyJob> pending, int jobs, bool quiet,
                             int lock_fd);

}  // namespace rolab::tools
