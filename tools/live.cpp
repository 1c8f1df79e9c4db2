#include "tools/live.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "estimator/registry.h"
#include "eval/json.h"
#include "hw/dataset.h"
#include "hw/device_source.h"
#include "hw/estimator_start.h"
#include "scenarios/loader.h"
#include "tools/cli.h"
#include "tools/pipeline.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop.store(true); }

const char* kLiveHelp =
    "usage: rolab live --device SPEC [--estimator NAME] [--record DIR] [--duration S] [--seed N]\n"
    "                  [--set key=value]... [--quiet]\n"
    "\n"
    "Runs an estimator on a ranging device and prints its estimate per frame on stdout.\n"
    "\n"
    "  --device SPEC     DECODER:PATH[,key=value]... (decoders: dwm1001, linktrack, pulson, maxbotix)\n"
    "                    DECODER:raw:FILE (a byte dump), or capture:FILE (a recording; options override)\n"
    "                    e.g. dwm1001:/dev/ttyACM0   linktrack:/dev/ttyUSB0,anchors=anchors.txt\n"
    "                    maxbotix:/dev/ttyUSB1,units=cm,beacon=3   pulson:/dev/ttyACM1,crc=0\n"
    "                    options: baud= robot= id.DEV=BEACON unmapped=keep|drop anchors=FILE max_range=\n"
    "                    dwm1001: mode=shell|tlv|passive poll_hz=   pulson: crc=0|1   maxbotix: units= beacon=\n"
    "  --estimator NAME  default ekf-loc (needs anchor positions: reported by the device or anchors=FILE)\n"
    "  --record DIR      keep capture.rlc (raw bytes), dataset/ (for rolab replay), estimates/, metrics.json\n"
    "  --duration S      stop after S seconds of stream time (default: until Ctrl-C or the end of a capture)\n"
    "  --seed N          seed of a stochastic estimator (rbpf), default 1\n"
    "  --set key=value   estimator option, as for rolab replay (e.g. --set range.sigma_m=0.1)\n"
    "  --quiet           no estimate lines\n"
    "\n"
    "Frames carry no odometry: the estimators use their no-odometry motion model\n"
    "(--set no_odometry_sigma_mps=... sets its random-walk speed). The estimate starts at the anchors'\n"
    "centroid with a spread covering them. Replay a recording with\n"
    "  rolab replay DIR/dataset --estimator NAME --beacons-known   (same estimates)\n";

/// Forwards to an estimator and prints each estimate (the pipeline owns the loop).
class PrintingEstimator final : public Estimator {
 public:
  PrintingEstimator(std::unique_ptr<Estimator> inner, bool quiet) : inner_(std::move(inner)), quiet_(quiet) {}
  std::string name() const override { return inner_->name(); }
  void reset(const EstimatorInit& init) override { inner_->reset(init); }
  StepResult process(const Frame& frame) override {
    StepResult r = inner_->process(frame);
    if (!quiet_) {
      const Estimate e = inner_->estimate();
      // Larger eigenvalue of the 2x2 position covariance, in closed form.
      const double a = e.pose_cov(0, 0), b = e.pose_cov(0, 1), c = e.pose_cov(1, 1);
      const double sigma = std::sqrt(std::max(0.0, 0.5 * (a + c) + std::hypot(0.5 * (a - c), b)));
      std::printf("t=%.6f x=%.3f y=%.3f sigma=%.3f ranges=%d/%zu\n", frame.time_s, e.pose.x, e.pose.y, sigma,
                  r.ranges_used, frame.ranges.size());
      std::fflush(stdout);
    }
    return r;
  }
  Estimate estimate() const override { return inner_->estimate(); }
  BeliefSnapshot snapshot() const override { return inner_->snapshot(); }
  // The end of the run and the estimator's own account of it go through too: the revised
  // trajectory (ekf-loc's smoothing, EKF-SLAM's second pass) and the details and diagnostics
  // metrics.json carries, as `rolab replay` of the recording writes them.
  std::optional<std::vector<RevisedPose>> finish() override { return inner_->finish(); }
  EstimatorReport report() const override { return inner_->report(); }

 private:
  std::unique_ptr<Estimator> inner_;
  bool quiet_;
};


}  // namespace

int liveCommand(const std::vector<std::string>& argv) {
  std::string device, estimator = "ekf-loc";
  std::optional<std::string> record;
  std::vector<std::string> sets;
  double duration = 0.0;
  std::uint64_t seed = 1;
  bool quiet = false;
  hw::DeviceSpec spec;
  EstimatorSpec est;
  try {
    const Args a("live", argv,
                 {{"--quiet", "--help"}, {"--device", "--estimator", "--record", "--duration", "--seed"}, {"--set"}});
    if (a.flag("--help")) {
      std::fputs(kLiveHelp, stdout);
      return 0;
    }
    if (!a.positional().empty())
      throw UsageError("unexpected argument '" + a.positional()[0] + "' (see rolab live --help)");
    device = a.value("--device").value_or("");
    estimator = a.value("--estimator").value_or(estimator);
    if (const auto r = a.value("--record")) record = outputFolder("--record", *r).string();
    if (const auto d = a.value("--duration")) duration = parsePositive("--duration", *d, "seconds");
    sets = a.values("--set");
    seed = a.seed("--seed", seed);
    quiet = a.flag("--quiet");
    if (device.empty()) throw UsageError("--device SPEC is required, e.g. --device dwm1001:/dev/ttyACM0\n\n" + std::string(kLiveHelp));
    spec = hw::parseDeviceSpec(device);
    est = scenarios::estimatorFromOverrides(estimator, sets);
    if (record && pathTaken(*record))
      throw UsageError("record folder '" + *record + "' already exists; remove it or choose another --record");
  } catch (const std::exception& e) {
    return reportFailure("live", e, 2);
  }

  try {
    // Outputs go to DIR.partial (renamed when complete) or, without --record, to a scratch folder
    // that is never committed (the destructor removes it).
    StagedDir dir(record ? fs::path(*record)
                         : fs::temp_directory_path() / ("rolab_live_" + std::to_string(::getpid())));
    const fs::path& staging = dir.staging;
    g_stop.store(false);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    hw::DeviceSourceOptions opt;
    opt.duration_s = duration;
    opt.stop = [] { return g_stop.load(); };
    if (record) opt.capture = staging / "capture.rlc";
    std::unique_ptr<hw::DeviceSource> source;
    try {
      source = hw::openDevice(spec, opt);
    } catch (const hw::TransportError& e) {
      return reportFailure("live", e, 2);
    } catch (const hw::DeviceSpecError& e) {
      return reportFailure("live", e, 2);
    }
    const SourceInfo& info = source->info();
    if (!quiet) {
      std::fprintf(stderr, "rolab live: %s; %zu known beacon(s)\n", info.description.c_str(), info.surveyed.size());
    }
    EstimatorInit init;
    init.time_s = 0.0;  // frame stamps count from the opening of the device
    init.robot_radio = info.robot_radio;
    init.seed = seed;
    init.known_beacons = info.surveyed;
    hw::startBareTag(init, info.surveyed);
    EstimatorRun run;
    run.label = est.label.empty() ? est.name : est.label;
    run.estimator = std::make_unique<PrintingEstimator>(makeEstimator(est), quiet);
    try {
      run.estimator->reset(init);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string(e.what()) +
                               "; the device reported no anchor positions: add anchors=FILE to the device spec");
    }
    std::vector<EstimatorRun> runs;
    runs.push_back(std::move(run));

    hw::RecordingSource tap(*source);
    PipelineOptions popt;
    popt.run_dir = staging;
    popt.output.video = false;
    popt.progress = false;
    eval::Json meta = eval::Json::object();
    meta["kind"] = "device";
    meta["device"] = spec.canonical();
    meta["transport"] = source->info().description;
    runPipeline(tap, std::move(runs), TruthChannel{}, popt, meta);
    for (const auto& d : source->diagnostics()) std::fprintf(stderr, "rolab live: %s\n", d.c_str());
    if (record) {
      tap.recorder().setBeacons(info.surveyed);
      hw::writePlazaFolder(tap.recorder().dataset(), staging / "dataset");
      eval::Json j = eval::Json::object();
      j["device"] = spec.canonical();
      j["estimator"] = est.name;
      j["seed"] = std::to_string(seed);
      j["set"] = eval::Json::array();
      for (const auto& kv : sets) j["set"].push(kv);
      writeFileAtomic(staging / "live.json", j.dump());
      dir.commit();
      std::printf("%s\n", record->c_str());
    }
  } catch (const std::exception& e) {
    return reportFailure("live", e, 1);
  }
  return 0;
}

}  // namespace rolab::tools
