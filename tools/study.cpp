#include "tools/study.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <thread>

#include "core/rng.h"
#include "eval/json.h"
#include "eval/study_summary.h"
#include "scenarios/loader.h"
#include "scenarios/study.h"
#include "tools/cli.h"
#include "tools/pipeline.h"
#include "tools/process.h"
#include "tools/report.h"
#include "tools/staged_dir.h"
#include "tools/study_runs.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

using eval::RunRecord;
using eval::Shard;
using eval::StudyInfo;
using eval::VariationInfo;
using eval::fingerprintJson;
using eval::parseStudyJson;
using eval::scanRecords;
using eval::studyJson;

const PlotScript kPlotStudy{"plot_study.py", "ROLAB_PLOT_SCRIPT", "the summary files are complete"};

std::string hex64(std::uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

StudyInfo resolveStudy(const scenarios::StudySpec& spec, const Shard& shard) {
  StudyInfo s;
  s.name = spec.name;
  s.study_file = spec.source_path;
  s.scenario = spec.scenario;
  s.scenario_path = fs::absolute(spec.scenario_path).lexically_normal().string();
  s.runs = spec.runs;
  s.seed = spec.seed;
  s.divergence_threshold_m = spec.divergence_threshold_m;
  s.time_limit_s = spec.time_limit_s;
  s.burn_in_s = spec.burn_in_s;
  s.shard = shard;
  for (const auto& v : spec.variations) {
    VariationInfo info;
    info.name = v.name;
    info.overrides = v.overrides;
    const Scenario scn = scenarios::loadScenarioFile(spec.scenario_path, v.overrides);
    for (const auto& e : scn.estimators) info.estimators.push_back(e.label.empty() ? e.name : e.label);
    // Shards on other machines must have run the same scenario: compare the resolved text.
    info.scenario_hash = hex64(hashName(scenarios::dumpScenario(scn)));
    s.variations.push_back(std::move(info));
  }
  return s;
}

/// Writes summary.json, summary.csv, summary.md, anees.csv and runs.csv into `out`.
void writeSummary(const StudyInfo& s, const std::vector<RunRecord>& records, const fs::path& out) {
  const eval::SummaryFiles f = eval::summarizeStudy(s, records);
  writeFileAtomic(out / "summary.json", f.json);
  writeFileAtomic(out / "summary.csv", f.csv);
  writeFileAtomic(out / "anees.csv", f.anees_csv);
  writeFileAtomic(out / "summary.md", f.md);
  writeFileAtomic(out / "runs.csv", eval::runsCsv(records, s));
}

const char* kStudyHelp =
    "usage: rolab study STUDY.yaml --out DIR [--jobs N] [--shard K/N] [--no-plots] [--quiet]\n"
    "\n"
    "Runs a Monte-Carlo study: every variation of the study file's scenario, `runs` times, each run a\n"
    "`rolab run` child process with the seed derived from the study seed and the run index (the same\n"
    "seeds for every variation). Finished runs land in DIR/runs/ atomically; started again with the\n"
    "same arguments, a study skips what is done. A run that crashes, fails or exceeds time_limit_s is\n"
    "recorded as failed with its reason and the study goes on. Writes DIR/summary.json, summary.csv,\n"
    "summary.md, anees.csv, runs.csv, plots/ (with /usr/bin/python3 and matplotlib) and report.html (the\n"
    "summary, failed runs, plots and study in one self-contained page). Exits 1 when\n"
    "no run finished (the summary is still written), 130 when interrupted.\n"
    "\n"
    "  --out DIR      the study folder (created, or resumed when it holds this study)\n"
    "  --jobs N       runs at the same time (default: one per core)\n"
    "  --shard K/N    only the K-th of N slices of the runs; combine the folders with rolab merge\n"
    "  --no-plots     do not call tools/plot_study.py\n"
    "  --quiet        no progress on stderr\n"
    "\n"
    "Study file keys: see scenarios/study.h (version, name, scenario, runs, seed, divergence_threshold_m,\n"
    "time_limit_s, set, variations, grid).\n";

const char* kMergeHelp =
    "usage: rolab merge DIR... --out DIR [--no-plots]\n"
    "\n"
    "Combines the folders of the shards of one study (rolab study --shard K/N) into the summary an\n"
    "unsharded study gives (byte-identical summary.json, summary.csv, summary.md, anees.csv). Every run\n"
    "of the study must be in exactly one of the folders, and all must come from the same study file\n"
    "and scenario. The merged folder also gets plots/ and report.html, as a study folder does.\n"
    "\n"
    "  --out DIR      the merged study folder to create (must not exist)\n"
    "  --no-plots     do not call tools/plot_study.py\n";

// Takes the folder lock: two studies writing one folder would race on its runs.
int lockFolder(const fs::path& dir) {
  const int fd = open((dir / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + (dir / ".lock").string() + ": " + std::strerror(errno));
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    close(fd);
    throw std::runtime_error("another rolab study is using " + dir.string());
  }
  return fd;
}

void removeStaging(const fs::path& root) {
  if (!fs::is_directory(root / "runs")) return;
  for (const auto& v : fs::directory_iterator(root / "runs")) {
    if (!v.is_directory()) continue;
    std::vector<fs::path> stale;
    for (const auto& r : fs::directory_iterator(v.path()))
      if (r.path().filename().string().find(".partial") != std::string::npos) stale.push_back(r.path());
    for (const auto& p : stale) fs::remove_all(p);
  }
}

}  // namespace

int studyCommand(const std::vector<std::string>& argv) {
  StudyInfo info;
  fs::path root;
  int jobs = 1;
  bool quiet = false, plots = true;
  try {
    const Args a("study", argv, {{"--help", "--quiet", "--no-plots"}, {"--out", "--jobs", "--shard"}, {}});
    if (a.flag("--help")) {
      std::fputs(kStudyHelp, stdout);
      return 0;
    }
    if (a.positional().size() != 1) throw UsageError("expected one study file\n\n" + std::string(kStudyHelp));
    if (!a.value("--out")) throw UsageError("--out DIR is required");
    root = outputFolder("--out", *a.value("--out"));
    const unsigned cores = std::thread::hardware_concurrency();
    jobs = static_cast<int>(a.whole("--jobs", static_cast<long>(std::max(1u, cores)), 1, 4096));
    Shard shard;
    if (const auto k = a.value("--shard")) {
      try {
        shard = eval::parseShard(*k);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }
    quiet = a.flag("--quiet");
    plots = !a.flag("--no-plots");
    info = resolveStudy(scenarios::loadStudyFile(a.positional()[0]), shard);
  } catch (const std::exception& e) {
    return reportFailure("study", e, 2);
  }

  try {
    fs::create_directories(root);
    const int lock = lockFolder(root);
    const std::string spec = studyJson(info);
    if (fs::exists(root / "study.json")) {
      const StudyInfo before = parseStudyJson(root / "study.json");
      if (fingerprintJson(before).dump() != fingerprintJson(info).dump() || before.shard.index != info.shard.index ||
          before.shard.count != info.shard.count) {
        std::fprintf(stderr,
                     "rolab study: %s holds a different study (or shard); choose another --out or remove it\n",
                     root.string().c_str());
        close(lock);
        return 2;
      }
    } else {
      for (const auto& entry : fs::directory_iterator(root)) {
        if (entry.path().filename() != ".lock") {
          std::fprintf(stderr, "rolab study: %s is not empty and holds no study.json; choose another --out\n",
                       root.string().c_str());
          close(lock);
          return 2;
        }
      }
    }
    writeFileAtomic(root / "study.json", spec);
    // The summary is computed from study.json as read back, exactly as rolab merge does.
    info = parseStudyJson(root / "study.json");
    removeStaging(root);

    long in_shard = 0;
    std::vector<StudyJob> pending = pendingJobs(info, root, &in_shard);
    if (!quiet) {
      std::fprintf(stderr, "rolab study: %s: %ld runs%s, %ld to do, %d worker%s\n", info.name.c_str(), in_shard,
                   info.shard.count > 1 ? (" in shard " + std::to_string(info.shard.index) + "/" +
                                           std::to_string(info.shard.count)).c_str()
                                        : "",
                   static_cast<long>(pending.size()), jobs, jobs == 1 ? "" : "s");
    }
    trapInterrupts();
    const double t0 = monotonicSeconds();
    const StudyPoolResult pool = runStudyJobs(info, std::move(pending), jobs, quiet, lock);
    const double elapsed = monotonicSeconds() - t0;
    if (pool.interrupted) {
      std::fprintf(stderr, "rolab study: interrupted after %ld runs; run the same command again to resume\n",
                   pool.executed);
      close(lock);
      return 130;
    }
    if (!quiet && pool.executed > 0) {
      std::fprintf(stderr, "rolab study: %ld runs in %.1f s (%.1f runs/min with %d worker%s), %ld failed\n",
                   pool.executed, elapsed, 60.0 * static_cast<double>(pool.executed) / elapsed, jobs,
                   jobs == 1 ? "" : "s", pool.failed);
    }
    const std::vector<RunRecord> records = scanRecords(root);
    writeSummary(info, records, root);
    if (plots) runPlotScript(kPlotStudy, root, "study");
    // The study folder is resumed in place, not staged: the report is renamed into place whole.
    writeStudyReport(root, root.filename().string());
    close(lock);
    // A study with no finished run has no result: say so and fail, whatever the reasons were.
    const long ok = std::count_if(records.begin(), records.end(), [](const RunRecord& r) { return r.ok; });
    if (!records.empty() && ok == 0) {
      std::fprintf(stderr, "rolab study: none of the %ld runs finished (first reason: %s); see %s/summary.json\n",
                   static_cast<long>(records.size()), records.front().reason.c_str(), root.string().c_str());
      return 1;
    }
  } catch (const std::exception& e) {
    return reportFailure("study", e, 1);
  }
  std::printf("%s\n", root.string().c_str());
  return 0;
}

int mergeCommand(const std::vector<std::string>& argv) {
  fs::path out;
  std::vector<fs::path> dirs;
  bool plots = true;
  try {
    const Args a("merge", argv, {{"--help", "--no-plots"}, {"--out"}, {}});
    if (a.flag("--help")) {
      std::fputs(kMergeHelp, stdout);
      return 0;
    }
    if (a.positional().empty()) throw UsageError("expected at least one study folder\n\n" + std::string(kMergeHelp));
    if (!a.value("--out")) throw UsageError("--out DIR is required");
    out = outputFolder("--out", *a.value("--out"));
    if (pathTaken(out)) throw UsageError("output folder '" + out.string() + "' already exists; choose another --out");
    for (const auto& p : a.positional()) dirs.emplace_back(p);
    plots = !a.flag("--no-plots");
  } catch (const std::exception& e) {
    return reportFailure("merge", e, 2);
  }
  try {
    std::optional<StudyInfo> info;
    std::string fingerprint;
    std::map<std::pair<int, int>, RunRecord> units;
    std::map<std::pair<int, int>, fs::path> origin;
    for (const fs::path& d : dirs) {
      if (!fs::is_regular_file(d / "study.json")) throw UsageError(d.string() + " is not a study folder (no study.json)");
      const StudyInfo s = parseStudyJson(d / "study.json");
      const std::string f = fingerprintJson(s).dump();
      if (!info) {
        info = s;
        fingerprint = f;
      } else if (f != fingerprint) {
        throw UsageError(d.string() + " holds a different study than " + dirs.front().string() +
                         " (study file, scenario, seeds or variations differ)");
      }
      for (RunRecord& r : scanRecords(d)) {
        const std::pair<int, int> key{r.variation, r.run};
        if (units.count(key) != 0) {
          throw UsageError("run " + std::to_string(r.run) + " of variation '" +
                           s.variations[static_cast<std::size_t>(r.variation)].name + "' is in both " +
                           origin[key].string() + " and " + d.string());
        }
        origin[key] = d;
        units.emplace(key, std::move(r));
      }
    }
    long missing = 0;
    std::string example;
    for (int v = 0; v < static_cast<int>(info->variations.size()); ++v) {
      for (int i = 0; i < info->runs; ++i) {
        if (units.count({v, i}) != 0) continue;
        if (missing++ == 0) example = "run " + std::to_string(i) + " of variation '" + info->variations[static_cast<std::size_t>(v)].name + "'";
      }
    }
    if (missing > 0) {
      throw UsageError(std::to_string(missing) + " of " + std::to_string(info->units()) +
                       " runs are in none of the folders (first: " + example +
                       "); run the missing shards (or finish interrupted ones) first");
    }
    std::vector<RunRecord> records;
    for (auto& [key, r] : units) records.push_back(std::move(r));
    info->shard = Shard{};
    // Built beside the target and renamed, like a run folder: a folder that exists is whole.
    StagedDir staging(out);
    writeFileAtomic(staging.staging / "study.json", studyJson(*info));
    {
      std::string list;
      for (const auto& d : dirs) list += fs::absolute(d).lexically_normal().string() + "\n";
      writeFileAtomic(staging.staging / "merged_from.txt", list);
    }
    const StudyInfo merged = parseStudyJson(staging.staging / "study.json");
    writeSummary(merged, records, staging.staging);
    // Plots and report before the rename, like a run folder's: the merged folder lands whole.
    if (plots) runPlotScript(kPlotStudy, staging.staging, "merge");
    writeStudyReport(staging.staging, out.filename().string());
    staging.commit();
  } catch (const UsageError& e) {
    return reportFailure("merge", e, 2);
  } catch (const std::exception& e) {
    return reportFailure("merge", e, 1);
  }
  std::printf("%s\n", out.string().c_str());
  return 0;
}

}  // namespace rolab::tools
