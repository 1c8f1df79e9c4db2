/// Frame rate of Renderer::draw() at 1280 x 720 with 10000 particles (plus a typical walking
/// skeleton scene: walls, a 1000-point path, beacons with samples), and of draw + H.264 encode.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "render/renderer.h"

namespace {

using namespace rolab;
using namespace rolab::render;

RenderScene benchScene(int particles) {
  std::mt19937_64 rng(42);  // fixed: the same scene every run
  std::normal_distribution<double> n(0.0, 1.0);
  RenderScene s;
  s.view_min = {-16.0, -9.0};
  s.view_max = {16.0, 9.0};
  s.walls = {{{-15.0, -8.0}, {15.0, -8.0}, 0.2}, {{15.0, -8.0}, {15.0, 8.0}, 0.2}, {{-5.0, 0.0}, {3.0, 0.0}, 0.3}};
  EstimatorLayer layer;
  layer.snapshot.estimator = "bench";
  for (int i = 0; i < 1000; ++i) {
    const double t = 0.01 * i;
    s.true_path.push_back({10.0 * std::cos(t), 6.0 * std::sin(t)});
    layer.estimated_path.push_back({10.0 * std::cos(t) + 0.2 * std::sin(7 * t), 6.0 * std::sin(t) + 0.1});
  }
  s.has_true_pose = true;
  s.true_pose = Pose2(s.true_path.back().x(), s.true_path.back().y(), 1.0);
  layer.snapshot.estimate.pose = Pose2(layer.estimated_path.back().x(), layer.estimated_path.back().y(), 1.1);
  layer.snapshot.estimate.pose_cov = Mat3::Identity() * 0.2;
  for (int b = 0; b < 6; ++b) {
    const Vec2 p(-12.0 + 5.0 * b, 5.0 * std::cos(b));
    s.true_beacons.push_back({BeaconId(b + 1), p});
    layer.snapshot.estimate.beacons.push_back({BeaconId(b + 1), p + Vec2(0.3, -0.2), Mat2::Identity() * 0.1});
    BeaconBelief belief;
    belief.id = BeaconId(b + 1);
    for (int k = 0; k < 300; ++k) belief.samples.push_back({p + Vec2(n(rng), n(rng)), std::abs(n(rng))});
    belief.modes.push_back({p, Mat2::Identity() * 0.5, 0.7});
    layer.snapshot.beacons.push_back(belief);
    RangeMeasurement r;
    r.range_m = (p - layer.snapshot.estimate.pose.translation()).norm();
    layer.snapshot.latest_ranges.push_back(r);
  }
  for (int i = 0; i < particles; ++i) {
    layer.snapshot.particles.push_back({Pose2(layer.snapshot.estimate.pose.x + 0.6 * n(rng),
                                              layer.snapshot.estimate.pose.y + 0.6 * n(rng), n(rng)),
                                        1.0 / particles});
  }
  s.layers.push_back(layer);
  s.time_s = 12.3;
  s.step = 123;
  return s;
}

void drawFrames(benchmark::State& state) {
  ::unsetenv("DISPLAY");
  RenderStyle style;
  style.supersample = static_cast<int>(state.range(1));
  Renderer renderer(1280, 720, style);
  const RenderScene scene = benchScene(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    Image img = renderer.draw(scene);
    benchmark::DoNotOptimize(img.rgb.data());
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
// Args: particle count, supersample factor.
BENCHMARK(drawFrames)->Args({10000, 1})->Args({10000, 2})->Args({0, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void drawAndEncode(benchmark::State& state) {
  ::unsetenv("DISPLAY");
  Renderer renderer(1280, 720);
  RenderScene scene = benchScene(10000);
  const auto path = std::filesystem::temp_directory_path() / ("rolab_bench_" + std::to_string(::getpid()) + ".mp4");
  {
    VideoWriter video(path, 1280, 720, 10.0);
    for (auto _ : state) {
      scene.step += 1;  // a changing frame, so the encoder cannot coast on identical input
      scene.time_s += 0.1;
      video.add(renderer.draw(scene));
    }
  }
  std::filesystem::remove(path);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(drawAndEncode)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
