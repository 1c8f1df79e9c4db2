// rolab table: the results table of Djugash et al. 2006. Every seed is one simulation whose frames feed
// all five methods side by side (one pipeline run), so the columns differ only by method.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimator/registry.h"
#include "scenarios/loader.h"
#include "tools/cli.h"
#include "tools/commands.h"
#include "tools/pipeline.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

const char* kTableHelp =
    "usage: rolab table SCENARIO.yaml [--seeds N] [--first-seed S] [--out DIR] [--set key=value]... [--quiet]\n"
    "\n"
    "Runs the five methods of Djugash et al. 2006 on the same simulated frames, for N seeds (default 20,\n"
    "from S, default the scenario's seed), and prints the paper's table with means over the seeds:\n"
    "  LOC.     ekf-loc with the surveyed beacons\n"
    "  SLAM1    ekf-slam (beacons unknown)\n"
    "  SLAM2    ekf-slam-b2b (and beacon-to-beacon ranges)\n"
    "  IMP.MAP  ekf-improved-map (offline map optimization, then localization on it)\n"
    "  VIR.N.   ekf-mds (MDS with the robot's corners as virtual nodes)\n"
    "Every method takes the range, motion and gate settings (and slam.*) of the scenario's first\n"
    "estimator. Writes one run folder per seed under DIR (default runs/table-<scenario>, numbered -2, -3, ... when taken), and\n"
    "table.md and table.csv there; prints the table on stdout.\n";

struct Column {
  const char* title;
  const char* estimator;
  bool beacons_known;
};

const Column kColumns[] = {{"LOC.", "ekf-loc", true},
                           {"SLAM1", "ekf-slam", false},
                           {"SLAM2", "ekf-slam-b2b", false},
                           {"IMP.MAP", "ekf-improved-map", false},
                           {"VIR.N.", "ekf-mds", false}};

struct Row {
  const char* title;
  const char* metric;
  bool beacon;  // a map error: not defined for LOC. (its beacons are given)
};

const Row kRows[] = {{"XTE mean", "xte_mean_m", false},
                     {"XTE std", "xte_std_m", false},
                     {"RMS (affine)", "beacon_rmse_affine_m", true},
                     {"RMS (rigid)", "beacon_rmse_aligned_m", true},
                     {"RMS (unaligned)", "beacon_rmse_m", true},
                     {"ATE", "ate_rmse_m", false},
                     {"ATE (rigid)", "ate_rmse_aligned_m", false}};

struct Mean {
  double sum = 0.0;
  int n = 0;
  int missing = 0;
  void add(double v) {
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    } else {
      ++missing;
    }
  }
  std::string show(int width) const {
    char buf[32];
    if (n == 0) {
      std::snprintf(buf, sizeof buf, "%*s", width, "-");
    } else {
      std::snprintf(buf, sizeof buf, "%*.3f%s", width - (missing > 0 ? 1 : 0), sum / n, missing > 0 ? "*" : "");
    }
    return buf;
  }
};

[[noreturn]] void usage(const std::string& message) { throw UsageError(message); }

}  // namespace

int tableCommand(const std::vector<std::string>& argv) {
  std::optional<std::string> scenario_path, out;
  std::vector<std::string> sets;
  long seeds = 20;
  std::optional<std::uint64_t> first_seed;
  bool quiet = false;
  Scenario base;
  std::map<std::string, EstimatorSpec> method_settings;  // by estimator name
  fs::path out_dir;
  std::unique_ptr<StagedDir> staged;
  try {
    const Args a("table", argv, {{"--quiet", "--help"}, {"--seeds", "--first-seed", "--out"}, {"--set"}});
    if (a.flag("--help")) {
      std::fputs(kTableHelp, stdout);
      return 0;
    }
    quiet = a.flag("--quiet");
    seeds = a.whole("--seeds", seeds, 1);
    if (const auto s = a.value("--first-seed")) first_seed = parseSeed("--first-seed", *s);
    out = a.value("--out");
    sets = a.values("--set");
    const auto& positional = a.positional();
    if (positional.size() > 1) usage("expected one scenario file, got '" + positional[0] + "' and '" + positional[1] + "'");
    if (!positional.empty()) scenario_path = positional[0];
    if (!scenario_path) usage("expected a scenario file\n\n" + std::string(kTableHelp));
    base = scenarios::loadScenarioFile(*scenario_path, sets);
    if (base.estimators.empty()) usage(*scenario_path + ": the scenario lists no estimator to take settings from");
    // Each method's settings: the first estimator's, loaded again under the method's name, so that
    // what the loader derives from the name (the "auto" odometry-noise adaptation: ekf-loc only)
    // is the method's own and not copied from the first estimator.
    for (const Column& c : kColumns) {
      const auto& names = estimatorNames();
      if (std::find(names.begin(), names.end(), c.estimator) == names.end()) continue;
      scenarios::Overrides as_method = sets;
      as_method.push_back("estimators.0.name=" + std::string(c.estimator));
      method_settings[c.estimator] = scenarios::loadScenarioFile(*scenario_path, as_method).estimators.front();
    }
    // Seeds run from S to S + N - 1; past the largest seed they would wrap to 0 and repeat.
    const std::uint64_t last_first = std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(seeds - 1);
    if (first_seed.value_or(base.seed) > last_first) {
      const std::string from = first_seed ? "--first-seed " + std::to_string(*first_seed)
                                          : "the scenario's seed " + std::to_string(base.seed);
      usage("--seeds " + std::to_string(seeds) + " from " + from + " would go past the largest seed " +
            std::to_string(std::numeric_limits<std::uint64_t>::max()) + "; with --seeds " + std::to_string(seeds) +
            " the first seed can be at most " + std::to_string(last_first));
    }
    // Claimed before the first seed runs: an --out that exists is refused now, a default name that
    // is taken becomes runs/table-<scenario>-2, ... (claimOutputDir, the rule of every command).
    // Built as DIR.partial and renamed when the table is written: a table folder that exists is whole.
    staged = claimOutputDir(out, fs::path("runs") / ("table-" + base.name));
    out_dir = staged->final_dir;
  } catch (const std::exception& e) {
    return reportFailure("table", e, 2);
  }

  const std::uint64_t s0 = first_seed.value_or(base.seed);
  std::map<std::string, std::map<std::string, Mean>> cells;  // column -> metric -> mean
  std::vector<const Column*> columns;
  for (const Column& c : kColumns) columns.push_back(&c);
  try {
    for (long k = 0; k < seeds; ++k) {
      Scenario scn = base;
      scn.seed = s0 + static_cast<std::uint64_t>(k);
      scn.output.video = false;
      scn.output.plots = false;  // many runs, read by the table; plots would only cost time
      scn.estimators.clear();
      for (const Column* c : columns) {
        const auto it = method_settings.find(c->estimator);
        if (it == method_settings.end()) continue;
        EstimatorSpec e = it->second;
        e.name = c->estimator;
        e.label = c->estimator;
        e.beacons_known = c->beacons_known;
        scn.estimators.push_back(e);
      }
      const eval::Json metrics =
          simulateToRunDir(scn, staged->staging / ("seed-" + std::to_string(scn.seed)), /*quiet=*/true);
      const eval::Json* est = metrics.find("estimators");
      for (const Column* c : columns) {
        const eval::Json* m = est != nullptr ? est->find(c->estimator) : nullptr;
        for (const Row& r : kRows) {
          const eval::Json* v = m != nullptr ? m->find(r.metric) : nullptr;
          if (r.beacon && c->beacons_known) continue;
          if (m != nullptr) cells[c->title][r.metric].add(v != nullptr ? v->number() : NAN);
        }
      }
      if (!quiet) std::fprintf(stderr, "table: seed %llu done (%ld/%ld)\n", static_cast<unsigned long long>(scn.seed), k + 1, seeds);
    }
  } catch (const std::exception& e) {
    return reportFailure("table", e, 1);
  }

  // The layout of Djugash et al. 2006: methods across, metrics down; means over seeds in metres.
  std::string text;
  char line[512];
  std::snprintf(line, sizeof line, "%s, %ld seed%s (%llu..%llu), mean over seeds [m]\n\n", base.name.c_str(), seeds,
                seeds == 1 ? "" : "s", static_cast<unsigned long long>(s0),
                static_cast<unsigned long long>(s0 + static_cast<std::uint64_t>(seeds) - 1));
  text += line;
  std::string md = "| " + base.name + " (" + std::to_string(seeds) + " seeds) |";
  std::string csv = "metric";
  std::snprintf(line, sizeof line, "%-16s", "");
  text += line;
  for (const Column* c : columns) {
    std::snprintf(line, sizeof line, "%9s", c->title);
    text += line;
    md += std::string(" ") + c->title + " |";
    csv += std::string(",") + c->estimator;
  }
  text += "\n";
  md += "\n|---|";
  for (std::size_t i = 0; i < columns.size(); ++i) md += "---:|";
  md += "\n";
  csv += "\n";
  bool any_missing = false;
  for (const Row& r : kRows) {
    std::snprintf(line, sizeof line, "%-16s", r.title);
    text += line;
    md += std::string("| ") + r.title + " |";
    csv += r.metric;
    for (const Column* c : columns) {
      const auto col = cells.find(c->title);
      const Mean* mean = nullptr;
      if (col != cells.end()) {
        const auto it = col->second.find(r.metric);
        if (it != col->second.end()) mean = &it->second;
      }
      const std::string cell = mean != nullptr ? mean->show(9) : std::string(8, ' ') + "-";
      if (mean != nullptr && mean->missing > 0) any_missing = true;
      text += cell;
      std::string trimmed = cell.substr(cell.find_first_not_of(' '));
      md += " " + trimmed + " |";
      char num[32];
      std::snprintf(num, sizeof num, "%.6f", mean != nullptr && mean->n > 0 ? mean->sum / mean->n : NAN);
      csv += std::string(",") + (mean != nullptr && mean->n > 0 ? num : "");
    }
    text += "\n";
    md += "\n";
    csv += "\n";
  }
  if (any_missing) text += "\n* some seeds had no value (e.g. fewer than 3 mapped beacons); the mean is over the others\n";
  text += "\nDjugash et al. 2006 (ICRA, real data): XTE 0.143/0.110, 0.189/0.160, 0.184/0.148, "
          "0.160/0.139, 0.189/0.161; RMS -, 0.177, 0.171, 0.124, 0.224\n";
  try {
    writeFileAtomic(staged->staging / "table.md", md);
    writeFileAtomic(staged->staging / "table.csv", csv);
    staged->commit();
  } catch (const std::exception& e) {
    return reportFailure("table", e, 1);
  }
  std::fputs(text.c_str(), stdout);
  return 0;
}

}  // namespace rolab::tools
