#include "tools/commands.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>

#include "eval/json.h"
#include "estimator/registry.h"
#include "hw/dataset.h"
#include "render/renderer.h"
#include "scenarios/loader.h"
#include "sim/simulated_source.h"
#include "tools/live.h"
#include "tools/pipeline.h"
#include "tools/render_cmd.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

/// Usage errors: reported as "rolab <cmd>: message" with exit status 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A small option parser: declared flags and valued options, positionals, repeated --set.
class Args {
 public:
  Args(std::string cmd, const std::vector<std::string>& args, std::vector<std::string> flags,
       std::vector<std::string> valued)
      : cmd_(std::move(cmd)), flags_(std::move(flags)), valued_(std::move(valued)) {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a.rfind("--", 0) != 0 || a == "--") {
        positional_.push_back(a);
        continue;
      }
      std::string key = a, value;
      const auto eq = a.find('=');
      const bool inline_value = eq != std::string::npos;
      if (inline_value) {
        key = a.substr(0, eq);
        value = a.substr(eq + 1);
      }
      if (std::find(flags_.begin(), flags_.end(), key) != flags_.end()) {
        if (inline_value) throw UsageError(key + " takes no value");
        set_flags_.push_back(key);
      } else if (std::find(valued_.begin(), valued_.end(), key) != valued_.end()) {
        if (!inline_value) {
          if (i + 1 >= args.size()) throw UsageError(key + " needs a value");
          value = args[++i];
        }
        values_[key].push_back(value);
      } else {
        throw UsageError("unknown option '" + key + "'" + suggest(key));
      }
    }
  }
  bool flag(const std::string& f) const { return std::find(set_flags_.begin(), set_flags_.end(), f) != set_flags_.end(); }
  std::optional<std::string> value(const std::string& k) const {
    auto it = values_.find(k);
    if (it == values_.end()) return std::nullopt;
    if (it->second.size() > 1) throw UsageError(k + " given more than once");
    return it->second.front();
  }
  std::vector<std::string> values(const std::string& k) const {
    auto it = values_.find(k);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
  }
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::string suggest(const std::string& key) const {
    std::string best;
    std::size_t best_d = 3;
    auto consider = [&](const std::string& c) {
      // Levenshtein distance, small strings only.
      std::vector<std::size_t> prev(c.size() + 1), cur(c.size() + 1);
      for (std::size_t j = 0; j <= c.size(); ++j) prev[j] = j;
      for (std::size_t i = 1; i <= key.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= c.size(); ++j)
          cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (key[i - 1] == c[j - 1] ? 0 : 1)});
        std::swap(prev, cur);
      }
      if (prev[c.size()] < best_d) {
        best_d = prev[c.size()];
        best = c;
      }
    };
    for (const auto& f : flags_) consider(f);
    for (const auto& v : valued_) consider(v);
    return best.empty() ? "" : "; did you mean '" + best + "'?";
  }
  std::string cmd_;
  std::vector<std::string> flags_, valued_, positional_, set_flags_;
  std::map<std::string, std::vector<std::string>> values_;
};


/// The final run folder: --out if given (must not exist), else runs/<stem>, runs/<stem>-2, ...
fs::path chooseRunDir(const std::optional<std::string>& out, const std::string& stem) {
  if (out) {
    if (fs::exists(*out)) throw UsageError("output folder '" + *out + "' already exists; remove it or choose another --out");
    return *out;
  }
  fs::path base = fs::path("runs") / stem;
  fs::path p = base;
  for (int k = 2; fs::exists(p); ++k) p = base.string() + "-" + std::to_string(k);
  return p;
}

EstimatorRun makeRun(const EstimatorSpec& spec, const EstimatorInit& base, const std::vector<KnownBeacon>& surveyed) {
  EstimatorRun run;
  run.label = spec.label.empty() ? spec.name : spec.label;
  run.estimator = makeEstimator(spec);
  EstimatorInit init = base;
  if (spec.beacons_known) init.known_beacons = surveyed;
  run.estimator->reset(init);
  return run;
}

void boundsOf(const std::vector<Vec2>& pts, Vec2* lo, Vec2* hi) {
  *lo = Vec2::Constant(std::numeric_limits<double>::infinity());
  *hi = -*lo;
  for (const auto& p : pts) {
    *lo = lo->cwiseMin(p);
    *hi = hi->cwiseMax(p);
  }
  if (pts.empty()) *lo = Vec2(-10, -10), *hi = Vec2(10, 10);
  const Vec2 margin = ((*hi - *lo) * 0.08).cwiseMax(Vec2(1.0, 1.0));
  *lo -= margin;
  *hi += margin;
}

/// The simulator's truth beside the Plaza files of dataset/ (rolab extensions; never read by replay):
///   range_truth.txt   time sender receiver sensor true_range range los outlier
///                     one row per TD.txt row, in the same order; sensor 0 = UWB, 1 = sonar;
///                     los 1 = no wall on the segment; outlier 1 = multipath / late echo
///   beacon_truth.txt  time id x y on   moving or switching beacons at time 0 and every frame
/// Formatted like writePlazaFolder (times %.6f, values %.9g, "C" locale via to_chars).
void writeSimTruth(const sim::SimulatedSource& sim, const fs::path& dir) {
  std::string text;
  const auto put = [&text](double v, std::chars_format format, int precision) {
    char buf[64];
    text.append(buf, std::to_chars(buf, buf + sizeof buf, v, format, precision).ptr);
  };
  const auto time = [&](double t) { put(t, std::chars_format::fixed, 6); };
  const auto value = [&](double v) {
    text += ' ';
    put(v, std::chars_format::general, 9);
  };
  const auto integer = [&text](unsigned long v) { text += ' ' + std::to_string(v); };
  text = "# time sender receiver sensor true_range range los outlier\n";
  for (const sim::RangeTruth& r : sim.rangeTruth()) {
    time(r.time_s);
    integer(r.from.value), integer(r.to.value), integer(static_cast<unsigned long>(r.sensor));
    value(r.true_range_m), value(r.range_m), integer(r.los), integer(r.outlier);
    text += '\n';
  }
  writeFileAtomic(dir / "range_truth.txt", text);
  text = "# time id x y on\n";
  for (const sim::BeaconTruthSample& b : sim.beaconTruth()) {
    time(b.time_s);
    integer(b.id.value), value(b.position.x()), value(b.position.y()), integer(b.active);
    text += '\n';
  }
  writeFileAtomic(dir / "beacon_truth.txt", text);
}

int reportFailure(const char* cmd, const std::exception& e, int status) {
  std::fprintf(stderr, "rolab %s: %s\n", cmd, e.what());
  return status;
}

const char* kRunHelp =
    "usage: rolab run SCENARIO.yaml [--out DIR] [--seed N] [--no-video] [--no-plots] [--set key=value]...\n"
    "\n"
    "Simulates SCENARIO and runs every estimator it lists on the same frames.\n"
    "Writes a run folder (default runs/<scenario>-seed<N>, numbered if it exists) and prints its path.\n"
    "\n"
    "  --out DIR        run folder to create (must not exist)\n"
    "  --seed N         master seed (overrides the scenario's seed)\n"
    "  --no-video       no frames/ and no video.mp4\n"
    "  --no-plots       do not call tools/plot_run.py (output.plots=false)\n"
    "  --set key=value  override a scenario value, validated like the file, e.g.\n"
    "                   --set sensors.uwb.sigma_m=0.2   --set range.scale=0.95 (every estimator)\n"
    "  --quiet          no progress on stderr\n"
    "\n"
    "Run folder: scenario.yaml (resolved, seed included), dataset/ (GT DR TD TL, range_truth, beacon_truth), truth.tum,\n"
    "estimates/<estimator>.tum, metrics.json, frames/, video.mp4 (video.gif with output.gif), beliefs.bin (the\n"
    "belief log `rolab render` draws from; output.log_beliefs auto|true|false, auto = with video), plots/*.png\n"
    "(tools/plot_run.py with /usr/bin/python3 and matplotlib; output.plots). Output keys: output.layout\n"
    "overlay|side-by-side, output.gif, output.width/height/fps/every_n_steps, output.frames.\n";

const char* kReplayHelp =
    "usage: rolab replay DATASET_DIR --estimator NAME [--beacons-known] [--seed N] [--out DIR] [--video] [--set key=value]...\n"
    "\n"
    "Runs one estimator on a recorded dataset folder (Plaza layout GT/DR/TD/TL.txt, or the Labyrinth\n"
    "layout Indoor_UWB_Input.txt/Indoor_UWB_GT.txt). Ranges are replayed in time order (how many had to be\n"
    "reordered is printed and kept in metrics.json).\n"
    "\n"
    "The estimator starts at the first pose of GT.txt when the folder has ground truth (for position-only\n"
    "truth, the heading is that of the first 0.3 m of true motion), else at the origin; this fixes the map\n"
    "frame, so unaligned errors are meaningful. Aligned errors (best rigid 2-D fit) are reported beside them.\n"
    "\n"
    "  --estimator NAME  one of: ekf-loc, ekf-slam, ekf-slam-b2b, ekf-improved-map, ekf-mds, rbpf\n"
    "  --beacons-known   give the surveyed beacon positions (TL.txt) to the estimator\n"
    "  --seed N          seed of a stochastic estimator (rbpf), default 1\n"
    "  --out DIR         run folder to create (must not exist); default runs/replay-<dataset>-<estimator>\n"
    "  --video           also write frames/, video.mp4 and beliefs.bin (1280x720, one frame per 10 odometry steps)\n"
    "  --no-plots        do not call tools/plot_run.py (plots/*.png)\n"
    "  --set key=value   estimator option, e.g. --set range.scale=0.934 --set range.offset=0.02\n"
    "                    --set range.sigma_m=0.5 --set gate.probability=0.999\n"
    "  --quiet           no progress on stderr\n";

}  // namespace

eval::Json simulateToRunDir(const Scenario& scn, const fs::path& run_dir, bool quiet) {
  StagedDir dir(run_dir);
  writeFileAtomic(dir.staging / "scenario.yaml", scenarios::dumpScenario(scn));
  sim::SimulatedSource sim(scn.sim, scn.seed);
  hw::RecordingSource source(sim);

  EstimatorInit base;
  base.time_s = 0.0;
  base.initial_pose = scn.sim.robot.start;
  base.robot_radio = sim.info().robot_radio;
  base.seed = scn.seed;
  std::vector<EstimatorRun> runs;
  for (const auto& spec : scn.estimators) runs.push_back(makeRun(spec, base, sim.info().surveyed));

  TruthChannel truth;
  truth.pose_at = [&sim](double t) -> std::optional<Pose2> {
    const auto& h = sim.truthHistory();
    if (!h.empty() && std::abs(h.back().time_s - t) < 1e-9) return h.back().pose;
    return std::nullopt;
  };
  truth.beacons = sim.trueBeacons();
  truth.walls = scn.sim.world.walls;
  truth.frame_nlos = [&sim](std::size_t n) {
    // rangeTruth() holds one record per range handed out, in stream order: the frame's are last.
    const auto& all = sim.rangeTruth();
    std::vector<std::uint8_t> nlos;
    for (std::size_t i = all.size() - std::min(n, all.size()); i < all.size(); ++i) nlos.push_back(all[i].los ? 0 : 1);
    return nlos;
  };
  if (!sim.beaconTruth().empty()) {
    // Moving or switching beacons: their latest samples (all taken at the current frame's time)
    // replace the start positions.
    truth.beacons_at = [&sim](double) {
      std::vector<KnownBeacon> now = sim.trueBeacons();
      const auto& samples = sim.beaconTruth();
      const double latest = samples.back().time_s;
      for (auto it = samples.rbegin(); it != samples.rend() && it->time_s == latest; ++it) {
        for (KnownBeacon& b : now) {
          if (b.id == it->id) b.position = it->position;
        }
      }
      return now;
    };
  }

  PipelineOptions opt;
  opt.run_dir = dir.staging;
  opt.output = scn.output;
  opt.view_min = scn.sim.world.bounds_min;
  opt.view_max = scn.sim.world.bounds_max;
  opt.progress = !quiet;
  eval::Json meta = eval::Json::object();
  meta["kind"] = "simulation";
  meta["scenario"] = scn.source_path;
  meta["seed"] = std::to_string(scn.seed);
  const PipelineResult result = runPipeline(source, std::move(runs), truth, opt, meta);

  for (const auto& t : sim.truthHistory()) source.recorder().addTruth(t.time_s, t.pose);
  source.recorder().setBeacons(sim.trueBeacons());
  hw::writePlazaFolder(source.recorder().dataset(), dir.staging / "dataset");
  writeSimTruth(sim, dir.staging / "dataset");
  if (scn.output.plots) plotRun(dir.staging, "run");  // before the rename: a folder that exists is whole
  dir.commit();
  return result.metrics;
}

int runCommand(const std::vector<std::string>& argv) {
  Scenario scn;
  fs::path run_dir;
  bool quiet = false;
  try {
    Args a("run", argv, {"--no-video", "--no-plots", "--quiet", "--help"}, {"--out", "--seed", "--set"});
    if (a.flag("--help")) {
      std::fputs(kRunHelp, stdout);
      return 0;
    }
    if (a.positional().size() != 1) throw UsageError("expected one scenario file\n\n" + std::string(kRunHelp));
    std::vector<std::string> sets = a.values("--set");
    if (auto s = a.value("--seed")) sets.push_back("seed=" + *s);
    scn = scenarios::loadScenarioFile(a.positional()[0], sets);
    if (a.flag("--no-video")) scn.output.video = false;
    if (a.flag("--no-plots")) scn.output.plots = false;
    quiet = a.flag("--quiet");
    run_dir = chooseRunDir(a.value("--out"), scn.name + "-seed" + std::to_string(scn.seed));
  } catch (const UsageError& e) {
    return reportFailure("run", e, 2);
  } catch (const std::exception& e) {  // scenario errors: file:line:col: message
    return reportFailure("run", e, 2);
  }

  try {
    simulateToRunDir(scn, run_dir, quiet);
  } catch (const std::exception& e) {
    return reportFailure("run", e, 1);
  }
  std::printf("%s\n", run_dir.string().c_str());
  return 0;
}

int replayCommand(const std::vector<std::string>& argv) {
  std::string dataset_dir;
  EstimatorSpec spec;
  hw::Dataset ds;
  fs::path run_dir;
  std::vector<std::string> sets;
  bool video = false, quiet = false, plots = true;
  std::uint64_t seed = 1;
  try {
    Args a("replay", argv, {"--beacons-known", "--video", "--no-plots", "--quiet", "--help"}, {"--estimator", "--out", "--set", "--seed"});
    if (a.flag("--help")) {
      std::fputs(kReplayHelp, stdout);
      return 0;
    }
    if (a.positional().size() != 1) throw UsageError("expected one dataset folder\n\n" + std::string(kReplayHelp));
    const auto name = a.value("--estimator");
    if (!name) throw UsageError("--estimator NAME is required (one of: ekf-loc, ekf-slam, ekf-slam-b2b, ekf-improved-map, ekf-mds, rbpf)");
    if (const auto s = a.value("--seed")) {
      char* end = nullptr;
      seed = std::strtoull(s->c_str(), &end, 10);
      if (s->empty() || *end != '\0' || (*s)[0] == '-') throw UsageError("--seed needs a non-negative integer, got '" + *s + "'");
    }
    sets = a.values("--set");
    spec = scenarios::estimatorFromOverrides(*name, sets);
    spec.beacons_known = a.flag("--beacons-known");
    video = a.flag("--video");
    plots = !a.flag("--no-plots");
    quiet = a.flag("--quiet");
    dataset_dir = a.positional()[0];
    ds = hw::readDataset(dataset_dir);
    std::string stem = fs::path(dataset_dir).lexically_normal().filename().string();
    if (stem.empty()) stem = fs::path(dataset_dir).lexically_normal().parent_path().filename().string();
    run_dir = chooseRunDir(a.value("--out"), "replay-" + stem + "-" + spec.name);
  } catch (const std::exception& e) {
    return reportFailure("replay", e, 2);
  }

  try {
    // Truth channel (evaluation and drawing only).
    std::vector<eval::TimedPose> gt;
    for (const auto& r : ds.gt) gt.push_back({r.time_s, Pose2(r.x, r.y, r.theta)});
    std::vector<KnownBeacon> tl;
    for (const auto& b : ds.tl) tl.push_back({RadioId(b.id), Vec2(b.x, b.y)});

    EstimatorInit base;
    base.robot_radio = RadioId(ds.robot_radio);
    base.seed = seed;
    if (!ds.gt.empty()) {
      base.time_s = ds.gt.front().time_s;
      Pose2 p0(ds.gt.front().x, ds.gt.front().y, ds.gt.front().theta);
      if (!ds.gt.front().has_theta) {
        // Position-only truth: take the heading of the first 0.3 m of true motion.
        for (const auto& r : ds.gt) {
          const Vec2 d(r.x - p0.x, r.y - p0.y);
          if (d.norm() > 0.3) {
            p0.theta = std::atan2(d.y(), d.x());
            break;
          }
        }
      }
      base.initial_pose = p0;
    } else if (!ds.dr.empty()) {
      base.time_s = ds.dr.front().time_s;
    } else {
      // No truth and no odometry: a bare tag recording (rolab live). Start as live did.
      startBareTag(base, tl);
    }

    hw::DatasetSource source(ds, "dataset " + dataset_dir);
    for (const auto& d : source.diagnostics()) std::fprintf(stderr, "rolab replay: %s\n", d.c_str());
    if (spec.beacons_known && source.info().surveyed.empty())
      throw std::runtime_error("--beacons-known: the dataset has no surveyed beacons (TL.txt)");

    StagedDir dir(run_dir);
    {
      eval::Json r = eval::Json::object();
      r["dataset"] = dataset_dir;
      r["estimator"] = spec.name;
      r["beacons_known"] = spec.beacons_known;
      r["seed"] = std::to_string(seed);
      r["set"] = eval::Json::array();
      for (const auto& kv : sets) r["set"].push(kv);
      writeFileAtomic(dir.staging / "replay.json", r.dump());
    }
    std::vector<EstimatorRun> runs;
    runs.push_back(makeRun(spec, base, source.info().surveyed));

    TruthChannel truth;
    if (!gt.empty()) {
      truth.pose_at = [&gt](double t) -> std::optional<Pose2> {
        // Truth interpolated at t; nothing outside its time span.
        auto it = std::lower_bound(gt.begin(), gt.end(), t - 1e-9,
                                   [](const eval::TimedPose& p, double v) { return p.time_s < v; });
        if (it == gt.end()) return std::nullopt;
        if (std::abs(it->time_s - t) <= 1e-9) return it->pose;
        if (it == gt.begin()) return std::nullopt;
        const auto& a = *(it - 1);
        const double u = (t - a.time_s) / (it->time_s - a.time_s);
        return Pose2(a.pose.x + u * (it->pose.x - a.pose.x), a.pose.y + u * (it->pose.y - a.pose.y),
                     a.pose.theta + u * wrapAngle(it->pose.theta - a.pose.theta));
      };
    }
    truth.beacons = tl;

    PipelineOptions opt;
    opt.run_dir = dir.staging;
    opt.output.video = video;
    opt.output.every_n_steps = 10;
    opt.progress = !quiet;
    std::vector<Vec2> pts;
    for (const auto& p : gt) pts.push_back(p.pose.translation());
    for (const auto& b : tl) pts.push_back(b.position);
    boundsOf(pts, &opt.view_min, &opt.view_max);
    eval::Json meta = eval::Json::object();
    meta["kind"] = "dataset";
    meta["path"] = dataset_dir;
    meta["format"] = ds.format;
    meta["reordered_ranges"] = static_cast<long>(source.reorderedRanges());
    const PipelineResult res = runPipeline(source, std::move(runs), truth, opt, meta);
    if (plots) plotRun(dir.staging, "replay");
    dir.commit();
    if (!quiet && !res.truth.empty()) {
      for (const auto& r : res.runs) {
        const auto m = eval::pathMetrics(r.trajectory, res.truth);
        std::fprintf(stderr, "%s: ATE %.3f m (aligned %.3f m), XTE %.3f +- %.3f m, final %.3f m\n", r.label.c_str(),
                     m.ate_rmse_m, m.ate_rmse_aligned_m, m.xte_mean_m, m.xte_std_m, m.final_error_m);
      }
    }
  } catch (const std::exception& e) {
    return reportFailure("replay", e, 1);
  }
  std::printf("%s\n", run_dir.string().c_str());
  return 0;
}

}  // namespace rolab::tools
