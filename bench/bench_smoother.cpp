// Batch smoother (estimator/smoother.h): the time of finish() against the number of poses, and on
// the whole Plaza1 dataset; the fixed-lag smoother's step time against its window, when that
// estimator is registered.
//
// Synthetic drive (SyntheticDrive below): a circle of radius 6 m about the origin at 0.6 m/s
// (0.1 rad/s), counter-clockwise from (6, 0) heading north, odometry at 5 Hz (one frame every
// 0.2 s); the reported increments are the true arcs with N(0, (2 % of d)²) distance and
// N(0, (0.005 rad)²) turn noise. Every third frame carries one robot range (σ = 0.1 m) to one of
// kBeacons beacons on the 15 m sunflower spiral of bench/bench_frames.h, taken in turn; the beacons
// are unknown to the estimator. Noise from RngStreams(1) (streams "bench.smoother.*"), so every
// run sees the same frames. One frame is one pose unknown (keyframes off, the default).
//
// BM_SmootherBatchPoses/poses:N: a Smoother with the default options (init filter ekf-slam, mixture
// loss with the noise fitted, marginals on) and range.sigma_m = 0.1 is fed N − 1 frames (N poses
// with the start) with the timer paused; the timed part is finish() alone (feeding also runs the
// online first-guess filter, which is not the batch solve). finish() includes the first-guess
// filter's finish, the problem layout, every Ceres solve of the noise rounds and restarts, and the
// marginals. Counters (SmootherReport of the last run): poses, lm_iterations (Levenberg–Marquardt
// iterations, all solves), solves, restarted, solve_ms and covariance_ms (the Smoother's own split
// of the wall time), cpu_s (as for Plaza1), beacons (placed) and beacon_rms_m (their RMS error
// against the true positions: a check that the timed solve found the map). The sparse solver over a
// banded problem should make the time linear in N (scaling.py fits k).
//
// BM_SmootherPlaza1: tests/data/plaza1 read and replayed as `rolab replay tests/data/plaza1
// --estimator smoother` does (hw::readDataset, hw::startOnDataset, hw::DatasetSource, the options
// of scenarios::replayOptions, beacons unknown); the timed part is finish(). Counter cpu_s: the
// process CPU time (getrusage, user + system) of finish(), the figure issue 16 asks to be <= 2 s;
// beacons and beacon_rms_m against the surveyed positions (TL.txt).
//
// BM_SmootherFixedLagStep/window_s:T: process() of one frame of the synthetic drive through
// "smoother-fixed-lag" with smoother.window_s = T, after 2·T seconds of frames (the window full),
// the frames continuing the drive;
// skipped with a message while that estimator is not registered (estimator/registry.h).
// Besides Google Benchmark's flags, --set KEY=VALUE (repeatable) sets an estimator key for every
// series, as `rolab replay --set` does (e.g. smoother.noise_rounds=1 to see what a round costs).
//   build/bin/bench_smoother
//   build/bin/bench_smoother --benchmark_filter=Plaza1 --set smoother.covariance=false
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench_frames.h"
#include "core/estimator.h"
#include "core/measurement.h"
#include "core/pose2.h"
#include "core/rng.h"
#include "estimator/options.h"
#include "estimator/range_model.h"
#include "estimator/registry.h"
#include "estimator/smoother.h"
#include "hw/dataset.h"
#include "hw/estimator_start.h"
#include "scenarios/loader.h"

namespace {

using namespace rolab;
using namespace rolab::bench;

constexpr double kDriveDt_s = 0.2;
constexpr double kDriveRadius_m = 6.0;
constexpr double kDriveSpeed_mps = 0.6;
constexpr double kDriveRangeSigma_m = 0.1;
constexpr std::size_t kRangeEvery = 3;
constexpr std::size_t kBeacons = 6;

/// The synthetic drive of the file comment, one frame at a time (frame k = 1, 2, ... at k·0.2 s),
/// so a benchmark can run it as long as it needs without storing it.
class SyntheticDrive {
 public:
  SyntheticDrive()
      : beacons_(spiralBeacons(kBeacons)),
        odometry_rng_(RngStreams(1).stream("bench.smoother.odometry")),
        range_rng_(RngStreams(1).stream("bench.smoother.ranges")) {}

  /// True pose after `k` frames.
  static Pose2 truth(std::size_t k) {
    const double phi = kDriveSpeed_mps / kDriveRadius_m * kDriveDt_s * static_cast<double>(k);
    return Pose2(kDriveRadius_m * std::cos(phi), kDriveRadius_m * std::sin(phi), wrapAngle(phi + 0.5 * M_PI));
  }

  static EstimatorInit init() {
    EstimatorInit init;
    init.initial_pose = truth(0);
    init.initial_cov = Mat3::Identity() * 1e-6;
    init.robot_radio = RadioId(kRobotRadio);
    init.seed = 1;
    return init;
  }

  Frame next() {
    ++k_;
    Frame f;
    f.time_s = static_cast<double>(k_) * kDriveDt_s;
    f.has_odometry = true;
    const double d = kDriveSpeed_mps * kDriveDt_s, dth = kDriveSpeed_mps / kDriveRadius_m * kDriveDt_s;
    f.odometry = {d * (1.0 + 0.02 * gaussian(odometry_rng_)), dth + 0.005 * gaussian(odometry_rng_)};
    if (k_ % kRangeEvery == 0) {
      const KnownBeacon& b = beacons_[(k_ / kRangeEvery) % beacons_.size()];
      const double r = RangeModel::range(truth(k_), b.position) + kDriveRangeSigma_m * gaussian(range_rng_);
      f.ranges.push_back({f.time_s, RadioId(kRobotRadio), b.id, r, SensorKind::kUwb, LinkKind::kRobotToBeacon});
    }
    return f;
  }

 private:
  std::vector<KnownBeacon> beacons_;
  Rng odometry_rng_, range_rng_;
  std::size_t k_ = 0;
};

/// The command line's --set overrides (main()), applied after every series' own.
scenarios::Overrides& extraOverrides() {
  static scenarios::Overrides overrides;
  return overrides;
}

/// The options of `rolab replay --estimator NAME --set ...` with `overrides` and the command line's
/// --set (beacons unknown).
EstimatorSpec replaySpec(const std::string& name, const scenarios::Overrides& overrides) {
  scenarios::Overrides all = overrides;
  all.insert(all.end(), extraOverrides().begin(), extraOverrides().end());
  EstimatorSpec spec = scenarios::replayOptions(name, {}, all).estimator;
  spec.beacons_known = false;
  return spec;
}

/// replaySpec with the drive's range σ.
EstimatorSpec driveSpec(const std::string& name, const scenarios::Overrides& overrides = {}) {
  scenarios::Overrides all{"range.sigma_m=" + std::to_string(kDriveRangeSigma_m)};
  all.insert(all.end(), overrides.begin(), overrides.end());
  return replaySpec(name, all);
}

/// Process CPU time [s], user + system, of every thread.
double processCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/// Times finish() of a Smoother made by `make` and fed `frames` (feeding untimed), once per
/// iteration; sets the SmootherReport counters and cpu_s (process CPU time of one finish()).
/// Returns the last run's estimate after finish().
template <class Make>
Estimate timeFinish(benchmark::State& state, Make&& make, const std::vector<Frame>& frames) {
  SmootherReport last;
  Estimate estimate;
  double cpu_s = 0.0;
  std::int64_t runs = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::unique_ptr<Smoother> sm = make();
    for (const Frame& f : frames) sm->process(f);
    state.ResumeTiming();
    const double c0 = processCpuSeconds();
    auto revised = sm->finish();
    cpu_s += processCpuSeconds() - c0;
    benchmark::DoNotOptimize(revised);
    state.PauseTiming();
    last = sm->solveReport();
    estimate = sm->estimate();
    ++runs;
    sm.reset();  // the smoother and its problem freed untimed
    state.ResumeTiming();
  }
  state.counters["poses"] = last.poses;
  state.counters["lm_iterations"] = last.iterations;  // not "iterations": the JSON has Google Benchmark's own
  state.counters["solves"] = last.solves;
  state.counters["solve_ms"] = last.solve_ms;
  state.counters["covariance_ms"] = last.covariance_ms;
  state.counters["restarted"] = last.restarted ? 1.0 : 0.0;
  state.counters["cpu_s"] = runs > 0 ? cpu_s / static_cast<double>(runs) : 0.0;
  if (!last.converged) state.SetLabel("last solve not converged: " + last.message);
  return estimate;
}

/// Counters beacons (placed) and beacon_rms_m (RMS error of those `truth` has; no alignment, the
/// start pose fixes the map frame): that the timed solve found the map.
void beaconCounters(benchmark::State& state, const Estimate& e, const std::vector<KnownBeacon>& truth) {
  double sq = 0.0;
  std::size_t n = 0;
  for (const BeaconEstimate& b : e.beacons) {
    for (const KnownBeacon& t : truth) {
      if (t.id != b.id) continue;
      sq += (b.mean - t.position).squaredNorm();
      ++n;
    }
  }
  state.counters["beacons"] = static_cast<double>(e.beacons.size());
  state.counters["beacon_rms_m"] = n > 0 ? std::sqrt(sq / static_cast<double>(n)) : std::nan("");
}

void BM_SmootherBatchPoses(benchmark::State& state) {
  const std::size_t poses = static_cast<std::size_t>(state.range(0));
  SyntheticDrive drive;
  std::vector<Frame> frames;
  frames.reserve(poses - 1);
  for (std::size_t k = 1; k < poses; ++k) frames.push_back(drive.next());
  const EstimatorSpec spec = driveSpec("smoother");
  const Estimate e = timeFinish(
      state,
      [&] {
        auto sm = std::make_unique<Smoother>(spec);
        sm->reset(SyntheticDrive::init());
        return sm;
      },
      frames);
  state.SetComplexityN(static_cast<int64_t>(poses));
  beaconCounters(state, e, spiralBeacons(kBeacons));
}
BENCHMARK(BM_SmootherBatchPoses)
    ->ArgName("poses")
    ->ArgsProduct({{1000, 3000, 10000, 30000, 100000}})
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

void BM_SmootherPlaza1(benchmark::State& state) {
  const hw::Dataset ds = hw::readDataset(ROLAB_SOURCE_DIR "/tests/data/plaza1");
  std::vector<KnownBeacon> tl;
  for (const auto& b : ds.tl) tl.push_back({RadioId(b.id), Vec2(b.x, b.y)});
  EstimatorInit init;
  init.robot_radio = RadioId(ds.robot_radio);
  init.seed = 1;
  hw::startOnDataset(init, ds, tl);
  std::vector<Frame> frames;
  hw::DatasetSource source(ds);
  while (auto f = source.next()) frames.push_back(std::move(*f));
  const EstimatorSpec spec = replaySpec("smoother", {});
  const Estimate e = timeFinish(
      state,
      [&] {
        auto sm = std::make_unique<Smoother>(spec);
        sm->reset(init);
        return sm;
      },
      frames);
  state.counters["frames"] = static_cast<double>(frames.size());
  beaconCounters(state, e, tl);  // against the surveyed positions (TL.txt)
}
BENCHMARK(BM_SmootherPlaza1)->Unit(benchmark::kMillisecond);

void BM_SmootherFixedLagStep(benchmark::State& state) {
  const std::string name = "smoother-fixed-lag";
  const auto& names = estimatorNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    state.SkipWithError("estimator smoother-fixed-lag is not registered in this build");
    for (auto _ : state) {
    }
    return;
  }
  const double window_s = static_cast<double>(state.range(0));
  std::unique_ptr<Estimator> lag = makeEstimator(driveSpec(name, {"smoother.window_s=" + std::to_string(window_s)}));
  lag->reset(SyntheticDrive::init());
  SyntheticDrive drive;
  for (double t = 0.0; t < 2.0 * window_s; t += kDriveDt_s) lag->process(drive.next());
  // Making a frame (tens of ns) is timed with the step: pausing the timer would cost more.
  for (auto _ : state) benchmark::DoNotOptimize(lag->process(drive.next()));
  state.SetComplexityN(static_cast<int64_t>(window_s));
}
BENCHMARK(BM_SmootherFixedLagStep)->ArgName("window_s")->ArgsProduct({{5, 10, 30, 60}})->Unit(benchmark::kMicrosecond);

}  // namespace

// Google Benchmark's flags, plus --set KEY=VALUE (repeatable): an estimator key, as `rolab replay
// --set` takes it, applied to the smoother of every series (for profiling: e.g. --set
// smoother.noise_rounds=1, --set smoother.covariance=false).
int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--set" && i + 1 < argc) {
      extraOverrides().push_back(argv[++i]);
    } else if (arg.rfind("--set=", 0) == 0) {
      extraOverrides().push_back(arg.substr(6));
    } else {
      std::fprintf(stderr, "bench_smoother: unknown argument '%s' (Google Benchmark's flags, or --set KEY=VALUE)\n",
                   arg.c_str());
      return 2;
    }
  }
  try {
    (void)replaySpec("smoother", {});  // a bad --set fails here, before any benchmark (positions: its order)
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_smoother: %s\n", e.what());
    return 2;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
