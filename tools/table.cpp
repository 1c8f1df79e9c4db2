// rolab table: the Djugash seed's results table. Every seed is one simulation whose frames feed
// all five methods side by side (one pipeline run), so the columns differ only by method.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimator/registry.h"
#include "scenarios/loader.h"
#include "scenarios/suggest.h"
#include "tools/commands.h"
#include "tools/pipeline.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

const char* kTableHelp =
    "usage: rolab table SCENARIO.yaml [--seeds N] [--first-seed S] [--out DIR] [--set key=value]... [--quiet]\n"
    "\n"
    "Runs the five methods of the Djugash seed on the same simulated frames, for N seeds (default 20,\n"
    "from S, default the scenario's seed), and prints the seed's table with means over the seeds:\n"
    "  LOC.     ekf-loc with the surveyed beacons\n"
    "  SLAM1    ekf-slam (beacons unknown)\n"
    "  SLAM2    ekf-slam-b2b (and beacon-to-beacon ranges)\n"
    "  IMP.MAP  ekf-improved-map (offline map optimization, then localization on it)\n"
    "  VIR.N.   ekf-mds (MDS with the robot's corners as virtual nodes)\n"
    "Every method takes the range, motion and gate settings (and slam.*) of the scenario's first\n"
    "estimator. Writes one run folder per seed under DIR (default runs/table-<scenario>), and\n"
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

[[noreturn]] void usage(const std::string& message) {
  throw std::invalid_argument(message);
}

}  // namespace

int tableCommand(const std::vector<std::string>& argv) {
  std::optional<std::string> scenario_path, out;
  std::vector<std::string> sets;
  long seeds = 20;
  std::optional<std::uint64_t> first_seed;
  bool quiet = false;
  Scenario base;
  fs::path out_dir;
  try {
    const std::vector<std::string> options = {"--seeds", "--first-seed", "--out", "--set", "--quiet", "--help"};
    for (std::size_t i = 0; i < argv.size(); ++i) {
      const std::string& a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argv.size()) usage("option " + a + " needs a value");
        return argv[++i];
      };
      if (a == "--help" || a == "-h") {
        std::fputs(kTableHelp, stdout);
        return 0;
      } else if (a == "--quiet") {
        quiet = true;
      } else if (a == "--seeds") {
        const std::string v = value();
        std::size_t used = 0;
        seeds = std::stol(v, &used);
        if (used != v.size() || seeds < 1) usage("--seeds: expected an integer >= 1, got '" + v + "'");
      } else if (a == "--first-seed") {
        const std::string v = value();
        std::size_t used = 0;
        first_seed = std::stoull(v, &used);
        if (used != v.size()) usage("--first-seed: expected an integer >= 0, got '" + v + "'");
      } else if (a == "--out") {
        out = value();
      } else if (a == "--set") {
        sets.push_back(value());
      } else if (a.rfind("--", 0) == 0) {
        const auto near = scenarios::detail::closestMatch(a, options);
        usage("unknown option '" + a + "'" + (near ? "; did you mean '" + *near + "'?" : ""));
      } else if (!scenario_path) {
        scenario_path = a;
      } else {
        usage("expected one scenario file, got '" + *scenario_path + "' and '" + a + "'");
      }
    }
    if (!scenario_path) usage("expected a scenario file\n\n" + std::string(kTableHelp));
    base = scenarios::loadScenarioFile(*scenario_path, sets);
    if (base.estimators.empty()) usage(*scenario_path + ": the scenario lists no estimator to take settings from");
    out_dir = out ? fs::path(*out) : fs::path("runs") / ("table-" + base.name);
    if (fs::exists(out_dir)) usage("output folder '" + out_dir.string() + "' already exists; remove it or choose another --out");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab table: %s\n", e.what());
    return 2;
  }

  const std::uint64_t s0 = first_seed.value_or(base.seed);
  std::map<std::string, std::map<std::string, Mean>> cells;  // column -> metric -> mean
  std::vector<const Column*> columns;
  for (const Column& c : kColumns) columns.push_back(&c);
  try {
    fs::create_directories(out_dir);
    for (long k = 0; k < seeds; ++k) {
      Scenario scn = base;
      scn.seed = s0 + static_cast<std::uint64_t>(k);
      scn.output.video = false;
      scn.output.plots = false;  // many runs, read by the table; plots would only cost time
      const EstimatorSpec settings = base.estimators.front();
      scn.estimators.clear();
      for (const Column* c : columns) {
        const auto& names = estimatorNames();
        if (std::find(names.begin(), names.end(), c->estimator) == names.end()) continue;
        EstimatorSpec e = settings;
        e.name = c->estimator;
        e.label = c->estimator;
        e.beacons_known = c->beacons_known;
        scn.estimators.push_back(e);
      }
      const eval::Json metrics =
          simulateToRunDir(scn, out_dir / ("seed-" + std::to_string(scn.seed)), /*quiet=*/true);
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
    std::fprintf(stderr, "rolab table: %s\n", e.what());
    return 1;
  }

  // The seed's layout: methods across, metrics down; means over seeds in metres.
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
  text += "\nthe seed (Djugash et al., ICRA 2006, real data): XTE 0.143/0.110, 0.189/0.160, 0.184/0.148, "
          "0.160/0.139, 0.189/0.161; RMS -, 0.177, 0.171, 0.124, 0.224\n";
  try {
    writeFileAtomic(out_dir / "table.md", md);
    writeFileAtomic(out_dir / "table.csv", csv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab table: %s\n", e.what());
    return 1;
  }
  std::fputs(text.c_str(), stdout);
  return 0;
}

}  // namespace rolab::tools
