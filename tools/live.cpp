#include "tools/live.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include "estimator/registry.h"
#include "eval/json.h"
#include "hw/dataset.h"
#include "hw/device_source.h"
#include "scenarios/loader.h"
#include "tools/pipeline.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop.store(true); }

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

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

 private:
  std::unique_ptr<Estimator> inner_;
  bool quiet_;
};


double parseSeconds(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !(v > 0) || !std::isfinite(v))
    throw UsageError("--duration needs a positive number of seconds, got '" + s + "'");
  return v;
}

}  // namespace

void startBareTag(EstimatorInit& init, const std::vector<KnownBeacon>& surveyed) {
  if (surveyed.empty()) return;
  Vec2 c = Vec2::Zero();
  for (const auto& b : surveyed) c += b.position;
  c /= static_cast<double>(surveyed.size());
  double r = 1.0;
  for (const auto& b : surveyed) r = std::max(r, (b.position - c).norm());
  init.initial_pose = Pose2(c.x(), c.y(), 0.0);
  init.initial_cov = Mat3::Zero();
  init.initial_cov.diagonal() << r * r, r * r, std::numbers::pi * std::numbers::pi;
}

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
    for (std::size_t i = 0; i < argv.size(); ++i) {
      std::string a = argv[i], value;
      const auto eq = a.find('=');
      const bool inline_value = a.rfind("--", 0) == 0 && eq != std::string::npos;
      if (inline_value) {
        value = a.substr(eq + 1);
        a = a.substr(0, eq);
      }
      const auto take = [&]() -> std::string {
        if (inline_value) return value;
        if (i + 1 >= argv.size()) throw UsageError(a + " needs a value");
        return argv[++i];
      };
      if (a == "--help" || a == "-h") {
        std::fputs(kLiveHelp, stdout);
        return 0;
      } else if (a == "--device") {
        device = take();
      } else if (a == "--estimator") {
        estimator = take();
      } else if (a == "--record") {
        record = take();
      } else if (a == "--duration") {
        duration = parseSeconds(take());
      } else if (a == "--set") {
        sets.push_back(take());
      } else if (a == "--seed") {
        const std::string s = take();
        char* end = nullptr;
        seed = std::strtoull(s.c_str(), &end, 10);
        if (s.empty() || *end != '\0' || s[0] == '-') throw UsageError("--seed needs a non-negative integer, got '" + s + "'");
      } else if (a == "--quiet") {
        quiet = true;
      } else {
        throw UsageError("unknown option '" + a + "' (see rolab live --help)");
      }
    }
    if (device.empty()) throw UsageError("--device SPEC is required, e.g. --device dwm1001:/dev/ttyACM0\n\n" + std::string(kLiveHelp));
    spec = hw::parseDeviceSpec(device);
    est = scenarios::estimatorFromOverrides(estimator, sets);
    if (record && fs::exists(*record))
      throw UsageError("record folder '" + *record + "' already exists; remove it or choose another --record");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab live: %s\n", e.what());
    return 2;
  }

  // Outputs go to DIR.partial (renamed when complete) or, without --record, to a scratch folder.
  const fs::path staging = record ? fs::path(*record + ".partial")
                                  : fs::temp_directory_path() / ("rolab_live_" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging, ec);
  struct Cleanup {
    fs::path dir;
    bool keep = false;
    ~Cleanup() {
      std::error_code e;
      if (!keep) fs::remove_all(dir, e);
    }
  } cleanup{staging};
  try {
    fs::create_directories(staging);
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
      std::fprintf(stderr, "rolab live: %s\n", e.what());
      return 2;
    } catch (const hw::DeviceSpecError& e) {
      std::fprintf(stderr, "rolab live: %s\n", e.what());
      return 2;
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
    startBareTag(init, info.surveyed);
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
      fs::rename(staging, *record);
      cleanup.keep = true;
      std::printf("%s\n", record->c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab live: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace rolab::tools
