// EKF step time: EKF-SLAM (estimator/ekf_slam.h) against the number of beacons in its state, and
// known-beacon EKF localization (estimator/ekf_localization.h).
//
// Geometry and frames: bench/bench_frames.h (a 5 m circle, beacons on a 15 m spiral, exact
// odometry, 4 ranges per frame round-robin over the beacons, σ = 0.1 m). EKF-SLAM: every beacon
// is put into the state before the first frame with addBeaconPrior (its true position, σ = 0.5 m),
// so each range is an EKF update of the full state; each iteration is process() of one frame
// (odometry prediction plus 4 range updates). The state has 3 + 2n entries, the Joseph update is
// O(n²) per range, so the fitted complexity over n (SetComplexityN) should come out as N².
// Counters: per_range = step time / ranges in the frame; used = fraction of ranges the gate let
// through (close to 0.99 for the χ²₁(0.99) gate; a much lower value would mean the filter diverged
// and the timing is not that of an update).
//   build/bin/bench_ekf
#include <benchmark/benchmark.h>

#include <cstddef>
#include <vector>

#include "bench/bench_frames.h"
#include "estimator/ekf_localization.h"
#include "estimator/ekf_slam.h"
#include "estimator/options.h"

namespace {

using namespace rolab;
using namespace rolab::bench;

void BM_EkfSlamStep(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const std::vector<KnownBeacon> beacons = spiralBeacons(n);
  std::vector<Frame> lap = lapFrames(beacons, kRangesPerFrame, kRangeSigma_m);
  EkfSlam slam(benchEkfConfig(), SlamOptions{}, SensorBiasOptions{}, "ekf-slam");
  slam.reset(startInit());
  for (const KnownBeacon& b : beacons) slam.addBeaconPrior(b.id, Gaussian2{b.position, Mat2::Identity() * 0.25, 1.0});
  stepFrames(state, slam, lap);
  state.SetComplexityN(static_cast<int64_t>(n));
  state.counters["state"] = static_cast<double>(slam.mean().size());
}
BENCHMARK(BM_EkfSlamStep)
    ->ArgName("beacons")
    ->ArgsProduct({{10, 20, 50, 100, 200}})
    ->Unit(benchmark::kMicrosecond)
    ->Complexity();

void BM_EkfLocStep(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const std::vector<KnownBeacon> beacons = spiralBeacons(n);
  std::vector<Frame> lap = lapFrames(beacons, kRangesPerFrame, kRangeSigma_m);
  EkfLocalization loc(benchEkfConfig());
  loc.reset(startInit(beacons));
  stepFrames(state, loc, lap);
}
BENCHMARK(BM_EkfLocStep)->ArgName("beacons")->Arg(4)->Arg(20)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
