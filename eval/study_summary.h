#pragma once
/// @file study_summary.h
/// @brief A Monte-Carlo study folder as data, and its summary: what study.json and each run's
/// entry.json hold (written by `rolab study`, tools/study.h documents the folder), and the summary
/// files computed from them and the runs' outputs (pose_errors.csv, beacon_errors.csv,
/// metrics.json). The statistics' definitions are in tools/study.h; the arithmetic in
/// eval/consistency.h.
///
/// The summary is a function of study.json as read back (parseStudyJson) and of the run records,
/// sorted by variation and run, so a study, a resumed study and a merge of its shards give the
/// same bytes. These functions read files but write none: the caller writes the texts.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eval/json.h"

namespace rolab::eval {

/// Slice K of N (1-based K) of a study's runs.
struct Shard {
  int index = 1;
  int count = 1;
};
/// Parses "K/N" with 1 <= K <= N; throws std::invalid_argument with the reason (naming --shard).
Shard parseShard(const std::string& text);
/// Unit u (= variation·runs + run) belongs to shard K of N when u mod N = K − 1.
bool inShard(long unit, const Shard& shard);

struct VariationInfo {
  std::string name;
  std::vector<std::string> overrides;
  std::vector<std::string> estimators;  ///< labels, in scenario order
  std::string scenario_hash;
};

/// What study.json holds; the summary is computed from this (read back from disk) alone, so that
/// a study and a merge of its shards start from the same bytes.
struct StudyInfo {
  std::string name, study_file, scenario, scenario_path;
  int runs = 0;
  std::uint64_t seed = 0;
  double divergence_threshold_m = 0.0, time_limit_s = 0.0, burn_in_s = 0.0;
  std::vector<VariationInfo> variations;
  Shard shard;

  long units() const { return static_cast<long>(variations.size()) * runs; }
};

/// The part of study.json two folders must share to hold the same study (no paths, no shard).
Json fingerprintJson(const StudyInfo& s);
/// The text of study.json (format rolab-study-1).
std::string studyJson(const StudyInfo& s);
/// Reads study.json back; throws std::runtime_error naming `path` when it is not one.
StudyInfo parseStudyJson(const std::filesystem::path& path);

/// One finished unit of a study (its entry.json).
struct RunRecord {
  int variation = 0, run = 0;
  std::uint64_t seed = 0;
  bool ok = false;
  std::string reason;
  std::filesystem::path folder;  ///< runs/vVVV/rRRRRR
};
/// The record in `folder`, or nullopt when it has no entry.json (not finished).
std::optional<RunRecord> readRecord(const std::filesystem::path& folder);
/// Every finished unit under `root`, sorted by variation and run (staging folders are skipped).
std::vector<RunRecord> scanRecords(const std::filesystem::path& root);

/// The summary's files, as text.
struct SummaryFiles {
  std::string json, csv, anees_csv, md;  ///< summary.json, summary.csv, anees.csv, summary.md
};
/// Summarizes the finished runs `records` of study `s` (definitions in tools/study.h). Throws
/// std::runtime_error when a finished run's outputs cannot be read.
SummaryFiles summarizeStudy(const StudyInfo& s, const std::vector<RunRecord>& records);
/// runs.csv: variation,run,seed,status,reason,folder, one row per record.
std::string runsCsv(const std::vector<RunRecord>& records, const StudyInfo& s);

}  // namespace rolab::eval
