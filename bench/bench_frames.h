#pragma once
/// @file bench_frames.h
/// @brief A fixed, simple geometry for the estimator benchmarks, built directly as Frames.
///
/// The robot drives a circle of radius 5 m around the origin counter-clockwise, one lap in
/// kLapFrames frames of kDt_s (0.098 m and 2π/320 rad per frame, so a lap closes exactly and the
/// frames can be replayed lap after lap). Odometry is the exact increment (the estimators add
/// their own process noise). Beacons sit on a sunflower spiral of radius 15 m around the origin
/// (deterministic, evenly spread for any count). Each frame carries `ranges_per_frame` robot
/// ranges at the frame's time to beacons taken round-robin over all beacons, each the true range
/// plus N(0, σ²) noise drawn from RngStreams(seed).stream("bench.ranges").
///
/// Frames hold their own times; replay() rewrites them so that time increases strictly however
/// many laps a benchmark runs (estimators require increasing frame times).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/estimator.h"
#include "core/measurement.h"
#include "core/measurement_source.h"
#include "core/pose2.h"
#include "core/rng.h"
#include "estimator/options.h"
#include "estimator/range_model.h"

namespace rolab::bench {

/// The estimator benchmarks' frames: this many ranges per frame, with this noise σ [m].
inline constexpr std::size_t kRangesPerFrame = 4;
inline constexpr double kRangeSigma_m = 0.1;

/// The shared estimator options of every estimator benchmark: defaults, with the frames' σ.
inline EkfConfig benchEkfConfig() {
  EkfConfig c;
  c.range_sigma_m = kRangeSigma_m;
  return c;
}

constexpr std::size_t kLapFrames = 320;
constexpr double kDt_s = 0.1;
constexpr double kCircleRadius_m = 5.0;
constexpr std::uint32_t kRobotRadio = 100;

/// True robot pose after `k` frames (k = 0: the start, on the circle at (5, 0) heading north).
inline Pose2 circlePose(std::size_t k) {
  const double phi = 2.0 * M_PI * static_cast<double>(k % kLapFrames) / static_cast<double>(kLapFrames);
  return Pose2(kCircleRadius_m * std::cos(phi), kCircleRadius_m * std::sin(phi), wrapAngle(phi + 0.5 * M_PI));
}

/// `n` beacons, ids 1..n, on a sunflower spiral of radius 15 m.
inline std::vector<KnownBeacon> spiralBeacons(std::size_t n) {
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  std::vector<KnownBeacon> b;
  b.reserve(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double r = 15.0 * std::sqrt((static_cast<double>(j) + 0.5) / static_cast<double>(n));
    const double a = golden * static_cast<double>(j);
    b.push_back({BeaconId(static_cast<std::uint32_t>(j + 1)), Vec2(r * std::cos(a), r * std::sin(a))});
  }
  return b;
}

/// One lap of frames (see the file comment).
inline std::vector<Frame> lapFrames(const std::vector<KnownBeacon>& beacons, std::size_t ranges_per_frame,
                                    double sigma_m, std::uint64_t seed = 1) {
  Rng rng = RngStreams(seed).stream("bench.ranges");
  const double dtheta = 2.0 * M_PI / static_cast<double>(kLapFrames);
  std::vector<Frame> frames(kLapFrames);
  std::size_t next_beacon = 0;
  for (std::size_t k = 0; k < kLapFrames; ++k) {
    Frame& f = frames[k];
    f.time_s = static_cast<double>(k + 1) * kDt_s;
    f.has_odometry = true;
    f.odometry = {kCircleRadius_m * dtheta, dtheta};
    const Pose2 truth = circlePose(k + 1);
    for (std::size_t m = 0; m < ranges_per_frame && !beacons.empty(); ++m) {
      const KnownBeacon& b = beacons[next_beacon++ % beacons.size()];
      const double r = RangeModel::range(truth, b.position) + sigma_m * gaussian(rng);
      f.ranges.push_back({f.time_s, RadioId(kRobotRadio), b.id, r, SensorKind::kUwb, LinkKind::kRobotToBeacon});
    }
  }
  return frames;
}

/// Frame number `step` (0, 1, ...) of an endless replay of `lap`, its times set to (step + 1)·kDt_s.
/// Rewrites the stored frame in place (no allocation) and returns it.
inline const Frame& replay(std::vector<Frame>& lap, std::size_t step) {
  Frame& f = lap[step % lap.size()];
  f.time_s = static_cast<double>(step + 1) * kDt_s;
  for (RangeMeasurement& z : f.ranges) z.time_s = f.time_s;
  return f;
}

/// What an estimator knows before the first frame: the start pose, exactly.
inline EstimatorInit startInit(std::vector<KnownBeacon> known = {}, std::uint64_t seed = 1) {
  EstimatorInit init;
  init.initial_pose = circlePose(0);
  init.initial_cov = Mat3::Identity() * 1e-6;
  init.robot_radio = RadioId(kRobotRadio);
  init.known_beacons = std::move(known);
  init.seed = seed;
  return init;
}

/// Times one frame of `lap` per iteration through `filter`, sets the per_range (time per range)
/// and used (share of ranges the filter used) counters, and returns the number of frames stepped.
template <class Filter>
std::size_t stepFrames(benchmark::State& state, Filter& filter, std::vector<Frame>& lap) {
  std::size_t step = 0, ranges = 0, used = 0;
  for (auto _ : state) {
    const StepResult r = filter.process(replay(lap, step++));
    ranges += kRangesPerFrame;
    used += static_cast<std::size_t>(r.ranges_used);
  }
  state.counters["per_range"] =
      benchmark::Counter(static_cast<double>(ranges), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["used"] = ranges > 0 ? static_cast<double>(used) / static_cast<double>(ranges) : 0.0;
  return step;
}

}  // namespace rolab::bench
