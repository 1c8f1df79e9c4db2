#include "tools/commands.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

#include "estimator/registry.h"
#include "eval/json.h"
#include "hw/dataset.h"
#include "hw/estimator_start.h"
#include "scenarios/loader.h"
#include "sim/simulated_source.h"
#include "sim/truth_writer.h"
#include "tools/cli.h"
#include "tools/pipeline.h"
#include "tools/inspect.h"
#include "tools/process.h"
#include "tools/report.h"
#include "tools/results_table.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

/// tools/plot_run.py draws plots/*.png of a run folder.
const PlotScript kPlotRun{"plot_run.py", "ROLAB_PLOT_RUN_SCRIPT", "the run folder is complete"};

}  // namespace

std::unique_ptr<StagedDir> claimOutputDir(const std::optional<std::string>& out, const fs::path& base) {
  if (out) {
    try {
      return std::make_unique<StagedDir>(outputFolder("--out", *out));
    } catch (const OutputTaken& e) {
      throw UsageError(std::string(e.what()) + " (--out)");
    }
  }
  for (int k = 1;; ++k) {
    const fs::path p = k == 1 ? base : fs::path(base.string() + "-" + std::to_string(k));
    try {
      return std::make_unique<StagedDir>(p);
    } catch (const OutputTaken&) {
      if (k >= 100000) throw;
    }
  }
}

std::unique_ptr<StagedDir> claimRunDir(const std::optional<std::string>& out, const std::string& stem) {
  return claimOutputDir(out, fs::path("runs") / stem);
}

namespace {

/// What run and replay print on stdout at the end: the results table and the folder's path last
/// (the path alone with --quiet, for scripts), or with --json metrics.json alone.
void printOutcome(const eval::Json& metrics, const fs::path& folder, bool quiet, bool json) {
  if (json) {
    std::fputs((metrics.dump() + "\n").c_str(), stdout);
    return;
  }
  if (!quiet) std::fputs(resultsTable(metrics).c_str(), stdout);
  std::printf("%s\n", folder.string().c_str());
}

/// Copies each overlay file into `folder`/config/ ("config/1-NAME", numbered in the order they were
/// applied) and returns the list for the run's JSON: [{"file", "from", "copy"}].
eval::Json writeConfigCopies(const std::vector<ConfigCopy>& configs, const fs::path& folder) {
  eval::Json list = eval::Json::array();
  if (configs.empty()) return list;
  fs::create_directories(folder / "config");
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const ConfigCopy& c = configs[i];
    const std::string copy = "config/" + std::to_string(i + 1) + "-" + fs::path(c.file.path).filename().string();
    writeFileAtomic(folder / copy, c.file.text);
    eval::Json entry = eval::Json::object();
    entry["file"] = c.file.path;
    entry["from"] = c.from;
    entry["copy"] = copy;
    list.push(entry);
  }
  return list;
}

EstimatorRun makeRun(const EstimatorSpec& spec, const EstimatorInit& base, const std::vector<KnownBeacon>& surveyed) {
  EstimatorRun run;
  run.label = spec.label.empty() ? spec.name : spec.label;
  run.beacons_known = spec.beacons_known;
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

const char* kRunHelp =
    "usage: rolab run SCENARIO.yaml [--out DIR] [--seed N] [--no-video] [--no-plots] [--config FILE]...\n"
    "                 [--set key=value]... [--quiet] [--json]\n"
    "\n"
    "Simulates SCENARIO and runs every estimator it lists on the same frames.\n"
    "Writes a run folder (default runs/<scenario>-seed<N>, numbered if it exists), prints a results\n"
    "table (ATE unaligned and aligned, beacon RMS, share of steps with the pose NEES inside its 95 %\n"
    "bounds, ms per step, ranges used/rejected; \"-\" where a number cannot be computed) and the\n"
    "folder's path as the last line. Exit status: 0 done, 1 failed, 2 bad input, 130 interrupted.\n"
    "\n"
    "  --out DIR        run folder to create (must not exist)\n"
    "  --seed N         master seed (overrides the scenario's seed)\n"
    "  --no-video       no frames/ and no video.mp4\n"
    "  --no-plots       do not call tools/plot_run.py (output.plots=false)\n"
    "  --config FILE    a YAML map of the keys --set takes (range.scale: 0.95, or sensors: {uwb: {rate_hz: 2}}),\n"
    "                   validated like the scenario (FILE:LINE:COL); may be given more than once\n"
    "  --set key=value  override a scenario value, validated like the file, e.g.\n"
    "                   --set sensors.uwb.sigma_m=0.2   --set range.scale=0.95 (every estimator)\n"
    "                   --set 'sensors.uwb={rate_hz: 1, sigma_m: 0.2}' (a map merges into the section)\n"
    "  --quiet          no progress on stderr, and no table: stdout is the folder's path alone\n"
    "  --json           print metrics.json on stdout instead of the table and the path\n"
    "\n"
    "Precedence, lowest first: the scenario file, each --config FILE in order, each --set in order (--seed\n"
    "last). Every key, its type, default, unit and range: rolab keys.\n"
    "\n"
    "Run folder: scenario.yaml (resolved, seed included), config/ (a copy of each --config FILE, listed in\n"
    "metrics.json source.config), dataset/ (GT DR TD TL, range_truth, beacon_truth), truth.tum,\n"
    "estimates/<estimator>.tum, metrics.json, frames/, video.mp4 (video.gif with output.gif), beliefs.bin (the\n"
    "belief log `rolab render` draws from; output.log_beliefs auto|true|false, auto = with video), plots/*.png\n"
    "(tools/plot_run.py with /usr/bin/python3 and matplotlib; output.plots), report.html (all of it in one\n"
    "self-contained page: metrics, diagnostics, plots, video, options; also with --no-plots). Output keys: output.layout\n"
    "overlay|side-by-side, output.legend auto|corner|off, output.gif, output.width/height/fps/every_n_steps,\n"
    "output.frames.\n";

// The estimator list comes from the registry (estimatorNames), the one place that names them.
const char* kReplayHelpTemplate =
    "usage: rolab replay DATASET_DIR --estimator NAME [--beacons-known] [--seed N] [--out DIR] [--video] [--no-plots]\n"
    "                    [--no-profile] [--config FILE]... [--set key=value]... [--quiet] [--json]\n"
    "\n"
    "Runs one estimator on a recorded dataset folder (Plaza layout GT/DR/TD/TL.txt, or the Labyrinth\n"
    "layout Indoor_UWB_Input.txt/Indoor_UWB_GT.txt). Ranges are replayed in time order (how many had to be\n"
    "reordered is printed and kept in metrics.json).\n"
    "\n"
    "The estimator starts at the first pose of GT.txt when the folder has ground truth (for position-only\n"
    "truth, the heading is that of the first 0.3 m of true motion), else at the origin; this fixes the map\n"
    "frame, so unaligned errors are meaningful. Aligned errors (best rigid 2-D fit) are reported beside them.\n"
    "When GT.txt's heading differs from its own direction of travel by a near-constant angle (mean beyond\n"
    "0.1 rad, circular std under 0.5 rad: a convention off by pi, say), the replay says so, starts from the\n"
    "first heading less that angle (less exactly a multiple of pi/2 when within 0.05 rad of one) and scores\n"
    "headings against the direction of travel.\n"
    "With no range calibration stated (range.scale, range.offset, slam.estimate_*), the SLAM filters (ekf-slam,\n"
    "ekf-slam-b2b, ekf-improved-map, ekf-mds, rbpf) and smoother-fixed-lag calibrate themselves: a batch solve of\n"
    "the first 120 s (rbpf: 240 s) tests a range scale/offset and a heading drift, and where it keeps one the estimator restarts\n"
    "from the first frame on corrected data (slam.self_calibrate, slam.self_calibration_window_s; details\n"
    "self_calibration_* in metrics.json).\n"
    "The reported trajectory is revised at the end where the estimator can: ekf-loc's is smoothed (RTS;\n"
    "smooth_trajectory=false for the filter's), ekf-slam runs a second pass (slam.passes=1 for one), so\n"
    "does rbpf where the calibration is stated, as by a profile (rbpf.second_pass=false for one), the\n"
    "smoothers' are theirs; the estimate as it ran is scored as metrics.json's `online` (the online ATE).\n"
    "\n"
    "  --estimator NAME  one of: @NAMES@\n"
    "  --beacons-known   give the surveyed beacon positions (TL.txt) to the estimator\n"
    "  --seed N          seed of a stochastic estimator (rbpf), default 1\n"
    "  --out DIR         run folder to create (must not exist); default runs/replay-<dataset>-<estimator>\n"
    "  --video           also write frames/, video.mp4 and beliefs.bin (1280x720, one frame per 10 odometry steps)\n"
    "  --no-plots        do not call tools/plot_run.py (plots/*.png)\n"
    "  --no-profile      do not read DATASET_DIR/rolab.yaml\n"
    "  --config FILE     a YAML map of the keys --set takes (range: {scale: 0.934, offset: 0.02}), validated\n"
    "                    like a scenario (FILE:LINE:COL); may be given more than once\n"
    "  --set key=value   estimator option, e.g. --set range.scale=0.934 --set range.offset=0.02\n"
    "                    --set range.sigma_m=0.5 --set gate.probability=0.999, or a map, which merges:\n"
    "                    --set 'range={scale: 0.934, offset: 0.02}'; and the ceiling\n"
    "                    limits.max_particle_beacons (default 5e5: rbpf particles x the dataset's beacons)\n"
    "  --quiet           no progress on stderr, and no table: stdout is the folder's path alone\n"
    "  --json            print metrics.json on stdout instead of the table and the path\n"
    "\n"
    "A dataset's profile DATASET_DIR/rolab.yaml, when the folder has one, holds its settings (a calibration,\n"
    "the range sigma) in the --config format. Precedence, lowest first: the defaults, DATASET_DIR/rolab.yaml,\n"
    "each --config FILE in order, each --set in order. replay.json lists the files applied (copies in config/).\n"
    "The keys: rolab keys estimators (without the estimators.N. prefix; name and beacons_known are\n"
    "--estimator and --beacons-known).\n"
    "\n"
    "Prints a results table (as rolab run does) and the run folder's path as the last line. The folder holds\n"
    "what rolab run writes (no dataset/) and replay.json; its report.html adds the dataset's inspection\n"
    "(rolab inspect).\n";

std::string estimatorList() {
  std::string out;
  for (const std::string& n : estimatorNames()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string replayHelp() {
  std::string text = kReplayHelpTemplate;
  const std::string mark = "@NAMES@";
  text.replace(text.find(mark), mark.size(), estimatorList());
  return text;
}

}  // namespace

eval::Json simulateToRunDir(const Scenario& scn, const fs::path& run_dir, bool quiet) {
  StagedDir dir(run_dir);
  return simulateToRunDir(scn, dir, quiet);
}

eval::Json simulateToRunDir(const Scenario& scn, StagedDir& dir, bool quiet, const std::vector<ConfigCopy>& configs) {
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
  if (!configs.empty()) meta["config"] = writeConfigCopies(configs, dir.staging);
  // The simulation is over once the estimates are written: the dataset folder and the plots are
  // written while the drawing thread finishes the video.
  opt.while_drawing = [&] {
    for (const auto& t : sim.truthHistory()) source.recorder().addTruth(t.time_s, t.pose);
    source.recorder().setBeacons(sim.trueBeacons());
    hw::writePlazaFolder(source.recorder().dataset(), dir.staging / "dataset");
    writeFileAtomic(dir.staging / "dataset" / "range_truth.txt", sim::rangeTruthText(sim.rangeTruth()));
    writeFileAtomic(dir.staging / "dataset" / "beacon_truth.txt", sim::beaconTruthText(sim.beaconTruth()));
    if (scn.output.plots) runPlotScript(kPlotRun, dir.staging, "run");  // before the rename: a folder that exists is whole
  };
  const PipelineResult result = runPipeline(source, std::move(runs), truth, opt, meta);
  writeRunReport(dir.staging, dir.final_dir.filename().string());  // last: it embeds the plots
  if (interrupted()) throw std::runtime_error("interrupted by a signal; nothing was written");
  dir.commit();
  return result.metrics;
}

int runCommand(const std::vector<std::string>& argv) {
  Scenario scn;
  std::vector<ConfigCopy> configs;
  std::unique_ptr<StagedDir> run_dir;
  eval::Json metrics;
  bool quiet = false, json = false;
  try {
    const Args a("run", argv,
                 {{"--no-video", "--no-plots", "--quiet", "--json", "--help"}, {"--out", "--seed"}, {"--set", "--config"}});
    if (a.flag("--help")) {
      std::fputs(kRunHelp, stdout);
      return 0;
    }
    if (a.positional().size() != 1) throw UsageError("expected one scenario file\n\n" + std::string(kRunHelp));
    std::vector<std::string> sets = a.values("--set");
    if (auto s = a.value("--seed")) {
      parseSeed("--seed", *s);  // the message names the option; the scenario gets the text as typed
      sets.push_back("seed=" + *s);
    }
    std::vector<scenarios::ConfigFile> files;
    for (const std::string& path : a.values("--config")) {
      files.push_back(scenarios::readConfigFile(path));
      configs.push_back({files.back(), "--config"});
    }
    scn = scenarios::loadScenarioFile(a.positional()[0], files, sets);
    if (a.flag("--no-video")) scn.output.video = false;
    if (a.flag("--no-plots")) scn.output.plots = false;
    quiet = a.flag("--quiet");
    json = a.flag("--json");
    run_dir = claimRunDir(a.value("--out"), scn.name + "-seed" + std::to_string(scn.seed));
  } catch (const std::exception& e) {  // usage and scenario errors (file:line:col: message)
    return reportFailure("run", e, 2);
  }

  try {
    trapInterrupts();  // SIGINT/SIGTERM end the run between frames; the staging folder is removed
    metrics = simulateToRunDir(scn, *run_dir, quiet, configs);
  } catch (const std::exception& e) {
    return reportFailure("run", e, interrupted() ? 130 : 1);
  }
  printOutcome(metrics, run_dir->final_dir, quiet, json);
  return 0;
}

int replayCommand(const std::vector<std::string>& argv) {
  std::string dataset_dir;
  EstimatorSpec spec;
  hw::Dataset ds;
  std::unique_ptr<StagedDir> dir;
  std::vector<std::string> sets;
  std::vector<ConfigCopy> configs;
  std::string profile;  // DATASET_DIR/rolab.yaml when applied
  bool video = false, quiet = false, plots = true, json = false;
  eval::Json metrics;
  std::uint64_t seed = 1;
  try {
    const Args a("replay", argv,
                 {{"--beacons-known", "--video", "--no-plots", "--no-profile", "--quiet", "--json", "--help"},
                  {"--estimator", "--out", "--seed"},
                  {"--set", "--config"}});
    if (a.flag("--help")) {
      std::fputs(replayHelp().c_str(), stdout);
      return 0;
    }
    if (a.positional().size() != 1) throw UsageError("expected one dataset folder\n\n" + replayHelp());
    const auto name = a.value("--estimator");
    if (!name) throw UsageError("--estimator NAME is required (one of: " + estimatorList() + ")");
    seed = a.seed("--seed", 1);
    dataset_dir = a.positional()[0];
    // The dataset's own settings first, then the command line's files, then --set.
    std::vector<scenarios::ConfigFile> files;
    const fs::path dataset_profile = fs::path(dataset_dir) / "rolab.yaml";
    std::error_code ignored;
    if (!a.flag("--no-profile") && fs::exists(dataset_profile, ignored)) {
      profile = dataset_profile.string();
      files.push_back(scenarios::readConfigFile(profile));
      configs.push_back({files.back(), "profile"});
    }
    for (const std::string& path : a.values("--config")) {
      files.push_back(scenarios::readConfigFile(path));
      configs.push_back({files.back(), "--config"});
    }
    sets = a.values("--set");
    const scenarios::ReplayOptions options = scenarios::replayOptions(*name, files, sets);
    const LimitsConfig& limits = options.limits;
    spec = options.estimator;
    spec.beacons_known = a.flag("--beacons-known");
    video = a.flag("--video");
    plots = !a.flag("--no-plots");
    quiet = a.flag("--quiet");
    json = a.flag("--json");
    ds = hw::readDataset(dataset_dir);
    if (spec.name == "rbpf") {
      // Checked before any belief exists: particles × beacons beliefs, as the scenario loader does.
      std::set<std::uint32_t> beacons;
      for (const auto& b : ds.tl) beacons.insert(b.id);
      for (const auto& r : ds.td) {
        for (const std::uint32_t id : {r.sender, r.receiver}) {
          if (id != ds.robot_radio) beacons.insert(id);
        }
      }
      const double beliefs = static_cast<double>(spec.rbpf.particles) * static_cast<double>(beacons.size());
      if (beliefs > limits.max_particle_beacons) {
        char text[320];
        std::snprintf(text, sizeof text,
                      "rbpf.particles: %d particles x %zu beacons of the dataset = %.3g beacon beliefs exceed "
                      "limits.max_particle_beacons = %.3g; use fewer particles or raise it with --set "
                      "limits.max_particle_beacons=N",
                      spec.rbpf.particles, beacons.size(), beliefs, limits.max_particle_beacons);
        throw UsageError(text);
      }
    }
    std::string stem = fs::path(dataset_dir).lexically_normal().filename().string();
    if (stem.empty()) stem = fs::path(dataset_dir).lexically_normal().parent_path().filename().string();
    dir = claimRunDir(a.value("--out"), "replay-" + stem + "-" + spec.name);
  } catch (const std::exception& e) {
    return reportFailure("replay", e, 2);
  }

  try {
    // Truth channel (evaluation and drawing only).
    std::vector<eval::TimedPose> gt;
    // Position-only truth gets the direction of travel as its heading (said in truth.tum), so that
    // heading errors and pose NEES mean something; a heading of 0 throughout did not.
    // A truth heading off its own travel by a constant is replaced by the travel direction too
    // (startOnDataset says so in its notes).
    const bool heading_off = hw::truthHeadingIsOff(ds);
    std::vector<hw::GroundTruthRow> gt_rows = ds.gt;
    if (heading_off) {
      for (auto& r : gt_rows) r.has_theta = false;
    }
    const std::vector<double> heading = hw::headingsFromTravel(gt_rows);
    bool position_only = false;
    for (std::size_t i = 0; i < gt_rows.size(); ++i) {
      const auto& r = gt_rows[i];
      position_only = position_only || !r.has_theta;
      gt.push_back({r.time_s, Pose2(r.x, r.y, heading[i])});
    }
    std::vector<KnownBeacon> tl;
    for (const auto& b : ds.tl) tl.push_back({RadioId(b.id), Vec2(b.x, b.y)});

    EstimatorInit base;
    base.robot_radio = RadioId(ds.robot_radio);
    base.seed = seed;
    const std::vector<std::string> start_notes = hw::startOnDataset(base, ds, tl);
    for (const auto& d : start_notes) std::fprintf(stderr, "rolab replay: %s\n", d.c_str());

    hw::DatasetSource source(ds, "dataset " + dataset_dir);
    for (const auto& d : source.diagnostics()) std::fprintf(stderr, "rolab replay: %s\n", d.c_str());
    if (spec.beacons_known && source.info().surveyed.empty())
      throw std::runtime_error("--beacons-known: the dataset has no surveyed beacons (TL.txt)");

    trapInterrupts();  // SIGINT/SIGTERM end the replay between frames; the staging folder is removed
    {
      eval::Json r = eval::Json::object();
      r["dataset"] = dataset_dir;
      r["estimator"] = spec.name;
      r["beacons_known"] = spec.beacons_known;
      r["seed"] = std::to_string(seed);
      r["set"] = eval::Json::array();
      for (const auto& kv : sets) r["set"].push(kv);
      r["profile"] = profile.empty() ? eval::Json() : eval::Json(profile);
      r["config"] = writeConfigCopies(configs, dir->staging);
      writeFileAtomic(dir->staging / "replay.json", r.dump());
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
    if (heading_off)
      truth.tum_note = "heading: the direction of travel (the ground truth's own heading is off it by a constant), hw::headingsFromTravel";
    else if (position_only)
      truth.tum_note = "heading: the direction of travel (the ground truth has positions only), hw::headingsFromTravel";

    PipelineOptions opt;
    opt.run_dir = dir->staging;
    opt.notes = start_notes;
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
    // The plots are drawn while the drawing thread finishes the video.
    if (plots) opt.while_drawing = [&] { runPlotScript(kPlotRun, dir->staging, "replay"); };
    const PipelineResult res = runPipeline(source, std::move(runs), truth, opt, meta);
    {
      // The dataset doctor's report of what was replayed, for report.html only (a few ms on Plaza1).
      RunReportExtras extras;
      const hw::DatasetInspection inspection = inspectWithEval(ds);
      extras.inspection_text = inspectionText(inspection, dataset_dir);
      extras.inspection_json = inspectionJson(inspection, dataset_dir);
      writeRunReport(dir->staging, dir->final_dir.filename().string(), extras);
    }
    if (interrupted()) throw std::runtime_error("interrupted by a signal; nothing was written");
    dir->commit();
    metrics = res.metrics;
  } catch (const std::exception& e) {
    return reportFailure("replay", e, interrupted() ? 130 : 1);
  }
  printOutcome(metrics, dir->final_dir, quiet, json);
  return 0;
}

}  // namespace rolab::tools
