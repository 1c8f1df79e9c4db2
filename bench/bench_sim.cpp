// Simulator throughput: simulated seconds per wall-clock second for a yard with walls (NLOS on,
// two materials), 20 beacons ranged by the robot's UWB at 10 Hz, and beacon-to-beacon ranges at
// 10 Hz, dt = 0.1 s. Each iteration builds a fresh source (world construction is counted, it is
// part of every run) and drains 60 s of frames. Release builds only give meaningful numbers:
//   build-rel/bin/bench_sim --benchmark_min_time=2
// Arguments: beacon-to-beacon polling (0: one sender per slot, 190 ranges/s; 1: every pair each
// slot, 1900 ranges/s) and whether the other effects (multipath, dropouts, jitter, sonar) are on.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "sim/simulated_source.h"

namespace {

constexpr double kSimulatedSeconds = 60.0;

rolab::SimConfig benchConfig(bool all_pairs, bool effects) {
  using namespace rolab;
  SimConfig c;
  c.dt_s = 0.1;
  c.duration_s = kSimulatedSeconds;
  // A 24 m x 18 m yard: four boundary walls and two interior ones the path brushes past.
  c.world.materials = {{"concrete", 0.6, 0.3}};
  c.world.walls = {{{-12.0, -9.0}, {12.0, -9.0}, 0.2}, {{12.0, -9.0}, {12.0, 9.0}, 0.2},
                   {{12.0, 9.0}, {-12.0, 9.0}, 0.2},   {{-12.0, 9.0}, {-12.0, -9.0}, 0.2},
                   {{-2.0, -1.5}, {2.0, -1.5}, 0.2, "concrete"}, {{7.0, -6.0}, {9.0, -4.0}, 0.2}};
  c.robot.start = Pose2(-8.0, -5.0, 0.0);
  c.robot.waypoints = {{8.0, -5.0}, {8.0, 5.0}, {-8.0, 5.0}, {-8.0, -5.0}};
  c.robot.loop = true;
  c.robot.speed_mps = 1.0;
  c.robot.max_turn_rate_radps = 1.2;
  // 20 beacons on an ellipse inside the yard.
  for (std::uint32_t i = 0; i < 20; ++i) {
    const double a = 2.0 * M_PI * i / 20.0;
    c.beacons.push_back({i + 1, {10.0 * std::cos(a), 7.0 * std::sin(a)}});
  }
  c.uwb = {true, 10.0, 0.1, 40.0};
  c.uwb.nlos.enabled = true;
  c.uwb.beacon_to_beacon = {true, 10.0, all_pairs ? Polling::kAll : Polling::kRoundRobin, 0.0};
  if (effects) {
    c.uwb.multipath.probability = 0.05;
    c.uwb.dropout = {0.02, 0.3, 2.0};
    c.uwb.jitter_s = 0.01;
    c.sonar.enabled = true;
    c.odometry_errors.slip.probability = 0.01;
  }
  return c;
}

void BM_SimulatedSource(benchmark::State& state) {
  const rolab::SimConfig config = benchConfig(state.range(0) != 0, state.range(1) != 0);
  std::size_t ranges = 0;
  for (auto _ : state) {
    rolab::sim::SimulatedSource source(config, 7);
    while (auto frame = source.next()) {
      ranges += frame->ranges.size();
      benchmark::DoNotOptimize(frame->odometry.distance_m);
    }
  }
  state.counters["sim_s_per_s"] =
      benchmark::Counter(kSimulatedSeconds, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ranges_per_s"] =
      benchmark::Counter(static_cast<double>(ranges), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatedSource)
    ->ArgNames({"all_pairs", "effects"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
