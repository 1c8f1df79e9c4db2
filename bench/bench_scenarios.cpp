// Loading time against the size of a scenario file (Release builds only give meaningful numbers):
// the loader's checks over a list's entries and a map's keys must grow linearly. Run
//   build/bin/bench_scenarios --benchmark_min_time=0.5
// and read the fitted complexity (BigO) line: O(N) is linear; before the hashed duplicate checks
// the map case was quadratic (10 000 -> 80 000 keys took 184 times as long).
#include <benchmark/benchmark.h>

#include <stdexcept>
#include <string>

#include "scenarios/loader.h"

namespace {

const std::string kHead =
    "version: 1\nseed: 3\nduration_s: 10\ndt_s: 0.1\nrobot:\n  path:\n    waypoints: [[1, 0]]\n"
    "estimators:\n  - name: ekf-loc\n";

// N beacons on a grid inside a world large enough for them (ids from 1000: the robot radio is 100):
// the duplicate-id check's list.
std::string withBeacons(long n) {
  std::string s = kHead + "world:\n  bounds: {min: [-1000, -1000], max: [1000, 1000]}\nbeacons:\n";
  for (long i = 0; i < n; ++i)
    s += "  - {id: " + std::to_string(i + 1000) + ", position: [" + std::to_string(i % 1000) + ", " +
         std::to_string(i / 1000) + "]}\n";
  return s;
}

// N unknown keys in one map (rejected after the whole map is read): the repeated-key search.
std::string withKeys(long n) {
  std::string s = kHead + "beacons:\n  - {id: 1, position: [0, 5]}\nodometry:\n";
  for (long i = 0; i < n; ++i) s += "  key_" + std::to_string(i) + ": 1\n";
  return s;
}

void BM_LoadBeacons(benchmark::State& state) {
  const std::string yaml = withBeacons(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(rolab::scenarios::loadScenarioString(yaml, "bench.yaml"));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_LoadBeacons)->RangeMultiplier(4)->Range(1000, 64000)->Unit(benchmark::kMillisecond)->Complexity();

void BM_RejectManyKeys(benchmark::State& state) {
  const std::string yaml = withKeys(state.range(0));
  for (auto _ : state) {
    try {
      rolab::scenarios::loadScenarioString(yaml, "bench.yaml");
      state.SkipWithError("the unknown keys were accepted");
    } catch (const std::exception&) {
    }
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_RejectManyKeys)->RangeMultiplier(4)->Range(1000, 64000)->Unit(benchmark::kMillisecond)->Complexity();

}  // namespace

BENCHMARK_MAIN();
