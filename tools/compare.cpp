#include "tools/compare.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>

#include "eval/json.h"
#include "tools/cli.h"
#include "tools/commands.h"
#include "tools/pipeline.h"
#include "tools/report.h"
#include "tools/results_table.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

const char* kCompareHelp =
    "usage: rolab compare RUN_DIR RUN_DIR... [--out DIR] [--quiet]\n"
    "\n"
    "Puts the reports of two or more run folders (rolab run, rolab replay) side by side: the metrics\n"
    "tables with one column group per run, each plot with the runs' versions beside each other, the\n"
    "videos, the diagnostics and the options. Writes a folder (default runs/compare-<first>-<second>...,\n"
    "numbered if it exists) holding report.html (self-contained: open it in a browser) and compare.json\n"
    "(every run's metrics.json), prints one results table over the runs (rows RUN/ESTIMATOR) and the\n"
    "folder's path as the last line. Exit status: 0 done, 1 failed, 2 bad input (nothing written).\n"
    "\n"
    "  --out DIR   folder to create (must not exist)\n"
    "  --quiet     no table: stdout is the folder's path alone\n";

/// The runs' names in the report: the folders' names, or the paths as given when two names clash.
std::vector<std::string> runNames(const std::vector<fs::path>& dirs) {
  std::vector<std::string> names;
  std::set<std::string> seen, clash;
  for (const auto& d : dirs) {
    const std::string n = d.lexically_normal().filename().string();
    if (!seen.insert(n).second) clash.insert(n);
  }
  for (const auto& d : dirs) {
    const std::string n = d.lexically_normal().filename().string();
    names.push_back(clash.count(n) != 0 ? d.lexically_normal().string() : n);
  }
  return names;
}

}  // namespace

int compareCommand(const std::vector<std::string>& argv) {
  std::vector<fs::path> dirs;
  std::vector<std::string> names;
  std::unique_ptr<StagedDir> out;
  bool quiet = false;
  try {
    const Args a("compare", argv, {{"--quiet", "--help"}, {"--out"}, {}});
    if (a.flag("--help")) {
      std::fputs(kCompareHelp, stdout);
      return 0;
    }
    if (a.positional().size() < 2)
      throw UsageError("expected at least two run folders\n\n" + std::string(kCompareHelp));
    for (const auto& p : a.positional()) {
      // A trailing slash names the same folder ("runs/a/" is "runs/a").
      fs::path d = fs::path(p).lexically_normal();
      if (d.filename().empty()) d = d.parent_path();
      std::error_code ec;
      if (!fs::is_directory(d, ec)) throw UsageError(p + ": no such folder");
      if (!fs::is_regular_file(d / "metrics.json", ec))
        throw UsageError(p + " is not a run folder (no metrics.json; rolab run and rolab replay write one)");
      try {
        (void)eval::Json::parseFile(d / "metrics.json");
      } catch (const std::exception& e) {
        throw UsageError(p + " is not a readable run folder: " + e.what());
      }
      dirs.push_back(d);
    }
    names = runNames(dirs);
    quiet = a.flag("--quiet");
    std::string stem = "compare";
    // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "-" + string.
    for (std::size_t i = 0; i < dirs.size() && i < 4; ++i) {
      stem += '-';
      stem += dirs[i].filename().string();
    }
    if (dirs.size() > 4) {
      stem += "-and-";
      stem += std::to_string(dirs.size() - 4);
      stem += "-more";
    }
    out = claimRunDir(a.value("--out"), stem);
  } catch (const std::exception& e) {
    return reportFailure("compare", e, 2);
  }

  eval::Json merged = eval::Json::object();  // for the results table: estimators named RUN/ESTIMATOR
  try {
    eval::Json list = eval::Json::object();
    list["runs"] = eval::Json::array();
    merged["estimators"] = eval::Json::object();
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      const eval::Json m = eval::Json::parseFile(dirs[i] / "metrics.json");
      eval::Json entry = eval::Json::object();
      entry["name"] = names[i];
      entry["folder"] = fs::absolute(dirs[i]).lexically_normal().string();
      entry["metrics"] = m;
      list["runs"].push(entry);
      if (const eval::Json* est = m.find("estimators")) {
        for (const auto& [label, v] : est->members()) merged["estimators"][names[i] + "/" + label] = v;
      }
    }
    writeFileAtomic(out->staging / "compare.json", list.dump());
    writeFileAtomic(out->staging / "report.html", compareReportHtml(dirs, names, out->final_dir));
    out->commit();
  } catch (const std::exception& e) {
    return reportFailure("compare", e, 1);
  }
  if (!quiet) std::fputs(resultsTable(merged).c_str(), stdout);
  std::printf("%s\n", out->final_dir.string().c_str());
  return 0;
}

}  // namespace rolab::tools
