/// Frame rate of Renderer::draw() at 1280 x 720 with 10000 particle points and a realistic scene
/// (walls, 1000-point true and estimated paths, 15 beacons with 400 samples, a 2-sigma ellipse and
/// two mode ellipses each, range rings), then of draw + PNG write, draw + H.264 encode and
/// draw + GIF encode, and of the side-by-side layout with two estimators.
///   build/bin/bench_render --benchmark_min_time=2
/// "Time" is wall-clock per frame, "CPU" the CPU time of the whole process per frame (all threads:
/// llvmpipe rasterizes and x264 encodes on worker threads), which does not depend on what else the
/// machine runs: 1000 / CPU[ms] is the frame rate the work allows on one free core.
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
  for (int b = 0; b < 15; ++b) {
    const Vec2 p(-14.0 + 2.0 * b, 6.0 * std::cos(b));
    s.true_beacons.push_back({BeaconId(b + 1), p});
    layer.snapshot.estimate.beacons.push_back({BeaconId(b + 1), p + Vec2(0.3, -0.2), Mat2::Identity() * 0.1});
    BeaconBelief belief;
    belief.id = BeaconId(b + 1);
    for (int k = 0; k < 400; ++k) belief.samples.push_back({p + Vec2(n(rng), n(rng)), std::abs(n(rng))});
    belief.modes.push_back({p, Mat2::Identity() * 0.5, 0.7});
    belief.modes.push_back({p + Vec2(1.0, 0.5), Mat2::Identity() * 0.3, 0.3});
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
BENCHMARK(drawFrames)->Args({10000, 1})->Args({10000, 2})->Args({0, 1})->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

/// Renders into a scratch folder and removes it.
struct Scratch {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("rolab_bench_render_" + std::to_string(::getpid()));
  Scratch() { std::filesystem::create_directories(dir); }
  ~Scratch() { std::filesystem::remove_all(dir); }
};

void drawAndWritePng(benchmark::State& state) {
  ::unsetenv("DISPLAY");
  Renderer renderer(1280, 720);
  RenderScene scene = benchScene(10000);
  Scratch tmp;
  long k = 0;
  for (auto _ : state) {
    scene.step += 1;
    writePng(renderer.draw(scene), tmp.dir / ("frame_" + std::to_string(k++ % 8) + ".png"));
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(drawAndWritePng)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void drawAndEncode(benchmark::State& state) {
  ::unsetenv("DISPLAY");
  Renderer renderer(1280, 720);
  RenderScene scene = benchScene(10000);
  Scratch tmp;
  {
    VideoWriter video(tmp.dir / "video.mp4", 1280, 720, 10.0);
    for (auto _ : state) {
      scene.step += 1;  // a changing frame, so the encoder cannot coast on identical input
      scene.time_s += 0.1;
      video.add(renderer.draw(scene));
    }
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(drawAndEncode)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void drawAndGif(benchmark::State& state) {
  ::unsetenv("DISPLAY");
  Renderer renderer(1280, 720);
  RenderScene scene = benchScene(10000);
  Scratch tmp;
  {
    GifWriter gif(tmp.dir / "video.gif", 1280, 720, 10.0);  // downscaled to 640 x 360
    for (auto _ : state) {
      scene.step += 1;
      gif.add(renderer.draw(scene));
    }
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(drawAndGif)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// The output stages alone, on two alternating pre-drawn frames: where the time of the combined
// benchmarks above goes.
void outputOnly(benchmark::State& state) {
  ::unsetenv("DISPLAY");
  Renderer renderer(1280, 720);
  RenderScene scene = benchScene(10000);
  const Image a = renderer.draw(scene);
  scene.step += 1;
  scene.layers.front().snapshot.estimate.pose.x += 0.5;
  const Image b = renderer.draw(scene);
  Scratch tmp;
  const int stage = static_cast<int>(state.range(0));
  {
    VideoWriter video(tmp.dir / "video.mp4", 1280, 720, 10.0);
    GifWriter gif(tmp.dir / "video.gif", 1280, 720, 10.0);
    long k = 0;
    for (auto _ : state) {
      const Image& img = (k++ % 2 == 0) ? a : b;
      if (stage == 0) writePng(img, tmp.dir / "frame.png");
      if (stage == 1) video.add(img);
      if (stage == 2) gif.add(img);
    }
  }
  state.SetLabel(stage == 0 ? "png" : stage == 1 ? "h264" : "gif");
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(outputOnly)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void drawSideBySide(benchmark::State& state) {
  ::unsetenv("DISPLAY");
  Renderer renderer(1280, 720);
  RenderScene scene = benchScene(10000);
  scene.layers.push_back(scene.layers.front());
  scene.layers.back().snapshot.estimator = "bench-2";
  scene.layout = FrameLayout::kSideBySide;
  for (auto _ : state) {
    Image img = renderer.draw(scene);
    benchmark::DoNotOptimize(img.rgb.data());
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(drawSideBySide)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
