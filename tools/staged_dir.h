#pragma once
/// @file staged_dir.h
/// @brief An output folder built as FINAL.partial and renamed to FINAL by commit(), so an
/// interrupted or failed command never leaves a folder that looks complete. Without commit() the
/// destructor removes the staging folder. Used by `rolab run`/`replay`/`render`/`table`/`merge`
/// and `rolab live --record` (without --record, live's scratch folder is one never committed).
/// A study's runs use the suffix ".partial-PID" (tools/study_runs.h).
///
/// Ownership between processes: the staging folder is created already locked (flock on the
/// folder itself, taken on a private temporary name that is then renamed into place), and stays
/// locked until commit() or the destructor. A second process that finds FINAL.partial locked gets
/// OutputTaken (busy) and leaves it alone; one that finds it unlocked knows its owner died
/// (SIGKILL, power loss: the kernel drops the lock with the process) and removes it. commit()
/// renames without replacing, so two processes can never mix their files in one FINAL.
#include <filesystem>
#include <stdexcept>
#include <string>

namespace rolab::tools {

/// FINAL cannot be claimed: it exists already (`busy` false), or another live process is building
/// it (`busy` true). The message names the folder and what to do.
struct OutputTaken : std::runtime_error {
  OutputTaken(const std::string& what, bool is_busy) : std::runtime_error(what), busy(is_busy) {}
  bool busy;
};

struct StagedDir {
  std::filesystem::path final_dir, staging;
  bool committed = false;

  /// Claims FINAL: creates FINAL<suffix> afresh and locked, with FINAL's parent folders. Throws
  /// OutputTaken when FINAL exists (a file, folder or symlink, dangling included) or its staging
  /// folder is held by a live process; a stale staging folder of a dead process is removed.
  /// Throws std::runtime_error (naming the path and the system's reason) when the folders cannot
  /// be created.
  explicit StagedDir(std::filesystem::path final, const std::string& suffix = ".partial");
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;
  /// Renames the staging folder to FINAL (never over an existing FINAL: OutputTaken then, and the
  /// staging folder is kept for the destructor to remove) and releases the lock.
  void commit();
  ~StagedDir();

 private:
  int lock_fd_ = -1;
};

/// The folder an `--out`-style option names, checked before any work: not empty, trailing
/// slashes dropped ("c/" is the folder "c"), not a root or "." / "..". Throws UsageError naming
/// `option` otherwise.
std::filesystem::path outputFolder(const std::string& option, const std::string& text);

/// True when `p` names anything, a dangling symlink included.
bool pathTaken(const std::filesystem::path& p);

}  // namespace rolab::tools
