// The one range model (estimator/range_model.h): the range robot-to-beacon with and without its
// analytic Jacobians, the beacon-to-beacon range with Jacobians, and the same range through Ceres'
// AutoDiffCostFunction (RangeModel::CostResidual, the form the map optimizer and MDS use), value
// only and with Jacobians.
//
// Each iteration evaluates one call on the next entry of a table of 1024 seeded random geometries
// (robot within 10 m of the origin, beacon within 10 m of it), so the compiler cannot fold the
// arithmetic and the branch on degeneracy sees realistic data. Release builds only:
//   build/bin/bench_range_model
#include <benchmark/benchmark.h>
#include <ceres/autodiff_cost_function.h>

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "estimator/range_model.h"

namespace {

using namespace rolab;

constexpr std::size_t kTable = 1024;  // power of two: the index wraps with a mask

struct Geometry {
  Pose2 robot;
  Vec2 beacon;
  double measured_m = 0.0;
};

const std::vector<Geometry>& table() {
  static const std::vector<Geometry> t = [] {
    Rng rng = RngStreams(1).stream("bench.range_model");
    std::vector<Geometry> g(kTable);
    for (Geometry& e : g) {
      e.robot = Pose2(10.0 * (2.0 * uniform01(rng) - 1.0), 10.0 * (2.0 * uniform01(rng) - 1.0),
                      M_PI * (2.0 * uniform01(rng) - 1.0));
      e.beacon = Vec2(10.0 * (2.0 * uniform01(rng) - 1.0), 10.0 * (2.0 * uniform01(rng) - 1.0));
      e.measured_m = RangeModel::range(e.robot, e.beacon) + 0.1 * gaussian(rng);
    }
    return g;
  }();
  return t;
}

void BM_Range(benchmark::State& state) {
  const auto& t = table();
  std::size_t i = 0;
  for (auto _ : state) {
    const Geometry& g = t[i++ & (kTable - 1)];
    benchmark::DoNotOptimize(RangeModel::range(g.robot, g.beacon));
  }
}
BENCHMARK(BM_Range);

void BM_RangeWithJacobians(benchmark::State& state) {
  const auto& t = table();
  std::size_t i = 0;
  Jac13 H_pose;
  Jac12 H_beacon;
  for (auto _ : state) {
    const Geometry& g = t[i++ & (kTable - 1)];
    benchmark::DoNotOptimize(RangeModel::range(g.robot, g.beacon, &H_pose, &H_beacon));
    benchmark::DoNotOptimize(H_pose.data());
    benchmark::DoNotOptimize(H_beacon.data());
  }
}
BENCHMARK(BM_RangeWithJacobians);

void BM_BeaconToBeaconRangeWithJacobians(benchmark::State& state) {
  const auto& t = table();
  std::size_t i = 0;
  Jac12 H_a, H_b;
  for (auto _ : state) {
    const Geometry& g = t[i++ & (kTable - 1)];
    benchmark::DoNotOptimize(RangeModel::range(g.robot.translation(), g.beacon, &H_a, &H_b));
    benchmark::DoNotOptimize(H_a.data());
    benchmark::DoNotOptimize(H_b.data());
  }
}
BENCHMARK(BM_BeaconToBeaconRangeWithJacobians);

void ceresRange(benchmark::State& state, bool jacobians) {
  const auto& t = table();
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  costs.reserve(kTable);
  std::vector<std::array<double, 4>> params(kTable);
  for (std::size_t k = 0; k < kTable; ++k) {
    // The cost function owns its functor.
    costs.push_back(std::make_unique<ceres::AutoDiffCostFunction<RangeModel::CostResidual, 1, 2, 2>>(
        new RangeModel::CostResidual{t[k].measured_m, 1.0}));
    params[k] = {t[k].robot.x, t[k].robot.y, t[k].beacon.x(), t[k].beacon.y()};
  }
  double residual = 0.0;
  double J_p[2], J_b[2];
  double* J[2] = {J_p, J_b};
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & (kTable - 1);
    const double* blocks[2] = {params[k].data(), params[k].data() + 2};
    benchmark::DoNotOptimize(costs[k]->Evaluate(blocks, &residual, jacobians ? J : nullptr));
    benchmark::DoNotOptimize(residual);
    benchmark::DoNotOptimize(J_p[0]);
  }
}

void BM_CeresAutodiffRange(benchmark::State& state) { ceresRange(state, false); }
BENCHMARK(BM_CeresAutodiffRange);

void BM_CeresAutodiffRangeWithJacobians(benchmark::State& state) { ceresRange(state, true); }
BENCHMARK(BM_CeresAutodiffRangeWithJacobians);

}  // namespace

BENCHMARK_MAIN();
