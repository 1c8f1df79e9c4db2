#pragma once
/// @file staged_dir.h
/// @brief An output folder built as FINAL.partial and renamed to FINAL by commit(), so an
/// interrupted or failed command never leaves a folder that looks complete. Without commit() the
/// destructor removes the staging folder. Used by `rolab run`/`replay`/`render`/`table`/`merge`
/// and `rolab live --record` (without --record, live's scratch folder is one never committed).
/// A study's runs are staged as FINAL.partial-PID by the study's pool instead (tools/study_runs.h),
/// which renames or removes them itself when each child ends.
#include <filesystem>
#include <system_error>
#include <utility>

namespace rolab::tools {

struct StagedDir {
  std::filesystem::path final_dir, staging;
  bool committed = false;

  /// Creates FINAL.partial afresh (removing a stale one).
  explicit StagedDir(std::filesystem::path f) : final_dir(std::move(f)) {
    staging = final_dir.string() + ".partial";
    std::filesystem::remove_all(staging);
    std::filesystem::create_directories(staging);
  }
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;
  void commit() {
    std::filesystem::rename(staging, final_dir);
    committed = true;
  }
  ~StagedDir() {
    std::error_code ec;
    if (!committed) std::filesystem::remove_all(staging, ec);
  }
};

}  // namespace rolab::tools
