#pragma once
/// @file staged_dir.h
/// @brief An output folder built as FINAL.partial and renamed to FINAL by commit(), so an
/// interrupted or failed command never leaves a folder that looks complete. Without commit() the
/// destructor removes the staging folder. Used by `rolab run`/`replay`/`render`/`table`/`merge`
/// and `rolab live --record` (without --record, live's scratch folder is one never committed).
/// A study's runs use the suffix ".partial-PID" (tools/study_runs.h).
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

namespace rolab::tools {

struct StagedDir {
  std::filesystem::path final_dir, staging;
  bool committed = false;

  /// Creates FINAL<suffix> afresh (removing a stale one), with FINAL's parent folders.
  explicit StagedDir(std::filesystem::path f, const std::string& suffix = ".partial") : final_dir(std::move(f)) {
    staging = final_dir.string() + suffix;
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
