// The Rao-Blackwellized particle filter (estimator/rbpf_slam.h) and its parts: step time against
// particles and against beacons, first-sight ring insertion (Monte-Carlo samples and sum of
// Gaussians), the SOG update of an existing mixture, the reweighting of a sample ring, and
// systematic resampling (estimator/resampling.h).
//
// Geometry and frames: bench/bench_frames.h (a 5 m circle, beacons on a 15 m spiral, exact
// odometry, 4 ranges per frame round-robin over the beacons, σ = 0.1 m). In the step benchmarks
// the beacons are Gaussian in every particle's map from the start: they are given as known
// beacons (EstimatorInit::known_beacons), which the filter holds as Gaussian beliefs with zero
// covariance; their range update is the same robust EKF (BeaconPdf::updateGaussian) as that of a
// mapped beacon, a new belief per particle and range. Each iteration is process() of one frame:
// motion draw, 4 range updates per particle, normalization, resampling when the ESS falls below
// N/2 (as often as the data make it, counted in `resampled`), and the estimate (an O(N·M) pass
// over the maps). One thread (rbpf.threads = 1) unless the benchmark says otherwise, so the
// scaling is the algorithm's and not the machine's.
//   build/bin/bench_rbpf
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "bench/bench_frames.h"
#include "core/rng.h"
#include "estimator/beacon_pdf.h"
#include "estimator/options.h"
#include "estimator/rbpf_slam.h"
#include "estimator/resampling.h"

namespace {

using namespace rolab;
using namespace rolab::bench;


RbpfConfig rbpfConfig(int particles, int threads = 1,
                      BeaconRepresentation representation = BeaconRepresentation::kSamples) {
  RbpfConfig c;
  c.particles = particles;
  c.threads = threads;
  c.representation = representation;
  return c;
}

/// Steps a filter with `particles` particles and `beacons` Gaussian beacons, one frame per iteration.
void rbpfStep(benchmark::State& state, int particles, std::size_t beacons, int threads) {
  const std::vector<KnownBeacon> known = spiralBeacons(beacons);
  std::vector<Frame> lap = lapFrames(known, kRangesPerFrame, kRangeSigma_m);
  RbpfSlam pf(benchEkfConfig(), rbpfConfig(particles, threads));
  pf.reset(startInit(known));
  const std::size_t steps = stepFrames(state, pf, lap);
  state.counters["resampled"] = steps > 0 ? static_cast<double>(pf.resampleCount()) / static_cast<double>(steps) : 0.0;
}

void BM_RbpfStepParticles(benchmark::State& state) {
  rbpfStep(state, static_cast<int>(state.range(0)), 20, 1);
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_RbpfStepParticles)
    ->ArgName("particles")
    ->ArgsProduct({{10, 20, 50, 100, 200, 500, 1000}})
    ->Unit(benchmark::kMicrosecond)
    ->Complexity();

void BM_RbpfStepBeacons(benchmark::State& state) {
  rbpfStep(state, 100, static_cast<std::size_t>(state.range(0)), 1);
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_RbpfStepBeacons)
    ->ArgName("beacons")
    ->ArgsProduct({{5, 10, 20, 50, 100, 200}})
    ->Unit(benchmark::kMicrosecond)
    ->Complexity();

// 1000 particles, 20 beacons, on 1 and 2 threads (the machine's cores bound the gain).
void BM_RbpfStepThreads(benchmark::State& state) { rbpfStep(state, 1000, 20, static_cast<int>(state.range(0))); }
BENCHMARK(BM_RbpfStepThreads)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

// First sight of a beacon through the filter: a frame whose one range (5 m) goes to a beacon no
// particle has seen, so every particle places the frame's ring around its own position. The
// filter is reset (maps emptied) before each iteration, outside the timing.
void BM_RbpfRingInsertion(benchmark::State& state) {
  const auto representation = state.range(0) == 0 ? BeaconRepresentation::kSamples : BeaconRepresentation::kMixture;
  const int particles = static_cast<int>(state.range(1));
  RbpfSlam pf(benchEkfConfig(), rbpfConfig(particles, 1, representation));
  std::vector<KnownBeacon> far = {{BeaconId(1), Vec2(0.0, 0.0)}};
  std::vector<Frame> lap = lapFrames(far, 1, kRangeSigma_m);
  const EstimatorInit init = startInit();
  for (auto _ : state) {
    state.PauseTiming();
    pf.reset(init);
    state.ResumeTiming();
    benchmark::DoNotOptimize(pf.process(lap.front()).ranges_used);
  }
  state.SetLabel(state.range(0) == 0 ? "mc" : "sog");
}
BENCHMARK(BM_RbpfRingInsertion)
    ->ArgNames({"sog", "particles"})
    ->ArgsProduct({{0, 1}, {100, 1000}})
    ->Unit(benchmark::kMicrosecond);

BeaconPdfOptions pdfOptions() { return BeaconPdfOptions::from(benchEkfConfig(), RbpfConfig{}); }

// One ring shape per range (drawn once, shared by the particles): Monte-Carlo samples (radius
// argument in m; 10 samples per metre of circumference by default).
void BM_RingShapeOfSamples(benchmark::State& state) {
  const BeaconPdfOptions o = pdfOptions();
  const double r = static_cast<double>(state.range(0));
  Rng rng = RngStreams(1).stream("bench.ring");
  for (auto _ : state) {
    RingShape shape = RingShape::ofSamples(r, o, rng);
    benchmark::DoNotOptimize(&shape);
  }
}
BENCHMARK(BM_RingShapeOfSamples)->ArgName("radius_m")->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

// Placing a ring shape around one particle's position, turned: the per-particle insertion cost.
void ringPlace(benchmark::State& state, bool samples) {
  const BeaconPdfOptions o = pdfOptions();
  const double r = static_cast<double>(state.range(0));
  Rng rng = RngStreams(1).stream("bench.ring");
  const RingShape shape = samples ? RingShape::ofSamples(r, o, rng) : RingShape::ofGaussians(r, o);
  std::size_t size = 0;
  for (auto _ : state) {
    const BeaconPdf::Ptr pdf = shape.placeAt(Vec2(1.0, 2.0), 2.0 * M_PI * uniform01(rng));
    size = samples ? pdf->sampleCount() : pdf->modes().size();
    benchmark::DoNotOptimize(pdf.get());
  }
  state.counters[samples ? "samples" : "modes"] = static_cast<double>(size);
}
void BM_RingPlaceSamples(benchmark::State& state) { ringPlace(state, true); }
void BM_RingPlaceGaussians(benchmark::State& state) { ringPlace(state, false); }
BENCHMARK(BM_RingPlaceSamples)->ArgName("radius_m")->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RingPlaceGaussians)->ArgName("radius_m")->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

// The second range to a beacon, 1 m further along the robot's path: a fresh ring (of radius
// `radius_m` around the origin, beacon on it at (radius_m, 0)) updated by the true range from
// (0, 1). For samples this reweights (and prunes) every sample; for a mixture it is one robust
// EKF per mode plus the mixture's pruning and merging. The prior is immutable, so every iteration
// does the same work.
void ringUpdate(benchmark::State& state, bool samples) {
  const BeaconPdfOptions o = pdfOptions();
  const double r = static_cast<double>(state.range(0));
  Rng rng = RngStreams(1).stream("bench.ring");
  const BeaconPdf::Ptr prior = samples ? RingShape::ofSamples(r, o, rng).placeAt(Vec2::Zero())
                                       : RingShape::ofGaussians(r, o).placeAt(Vec2::Zero());
  const Vec2 robot(0.0, 1.0);
  const double z = (Vec2(r, 0.0) - robot).norm();
  std::size_t after = 0;
  for (auto _ : state) {
    const BeaconPdf::Update u = prior->update(robot, z, o);
    after = samples ? u.pdf->sampleCount() : u.pdf->modes().size();
    benchmark::DoNotOptimize(u.likelihood);
  }
  state.counters["before"] = static_cast<double>(samples ? prior->sampleCount() : prior->modes().size());
  state.counters["after"] = static_cast<double>(after);
}
void BM_McReweight(benchmark::State& state) { ringUpdate(state, true); }
void BM_SogUpdate(benchmark::State& state) { ringUpdate(state, false); }
BENCHMARK(BM_McReweight)->ArgName("radius_m")->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

// A later range to a sample belief at the density of MRPT's RO-SLAM demo as tools/bench/vs_mrpt
// sets it (1000 samples per metre of radius: rbpf.ring_samples_per_m = 1000/2π; σ = 0.05 m; pruning
// at e^-30): a ring of radius `radius_m` around the origin (beacon at (radius_m, 0)), reweighed by
// the true ranges from (0, 1) and (1, 0), so that the belief has its own weights and a survivor
// index; then the range from (-1, 0.5), whose update every iteration repeats (gather, densities,
// weights and moments, pruning). The work of most of a demo step.
void BM_McReweightDemoDensity(benchmark::State& state) {
  BeaconPdfOptions o = pdfOptions();
  o.sigma_m = 0.05;
  o.ring_samples_per_m = 1000.0 / (2.0 * M_PI);
  o.ring_max_samples = 10'000'000;
  o.negligible_weight = std::exp(-30.0);
  o.gaussian_std_m = 0.07;
  const double r = static_cast<double>(state.range(0));
  const Vec2 beacon(r, 0.0);
  Rng rng = RngStreams(1).stream("bench.ring");
  BeaconPdf::Ptr prior = RingShape::ofSamples(r, o, rng).placeAt(Vec2::Zero());
  const std::size_t before = prior->sampleCount();
  for (const Vec2& robot : {Vec2(0.0, 1.0), Vec2(1.0, 0.0)}) prior = prior->update(robot, (beacon - robot).norm(), o).pdf;
  const Vec2 robot(-1.0, 0.5);
  const double z = (beacon - robot).norm();
  std::size_t after = 0;
  for (auto _ : state) {
    const BeaconPdf::Update u = prior->update(robot, z, o);
    after = u.pdf->sampleCount();
    benchmark::DoNotOptimize(u.likelihood);
  }
  state.counters["ring"] = static_cast<double>(before);
  state.counters["before"] = static_cast<double>(prior->sampleCount());
  state.counters["after"] = static_cast<double>(after);
  // Samples weighed per second (the inverse is the time per sample).
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(prior->sampleCount()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_McReweightDemoDensity)->ArgName("radius_m")->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SogUpdate)->ArgName("radius_m")->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

// An update of a Gaussian belief (the per-particle, per-range cost once a beacon is mapped).
void BM_GaussianUpdate(benchmark::State& state) {
  const BeaconPdfOptions o = pdfOptions();
  const BeaconPdf::Ptr prior = BeaconPdf::gaussian(Vec2(5.0, 0.0), Mat2::Identity() * 0.01);
  const Vec2 robot(0.0, 1.0);
  const double z = (Vec2(5.0, 0.0) - robot).norm() + 0.05;
  for (auto _ : state) benchmark::DoNotOptimize(prior->update(robot, z, o).pdf.get());
}
BENCHMARK(BM_GaussianUpdate);

// Systematic resampling of N seeded random weights (normalized), and the ESS that decides it.
// The resampling benchmark cycles through kWeightSets different weight vectors: with one vector
// repeated every iteration the branch predictor learns its interval pattern and, up to a few
// thousand particles, the time per particle drops about threefold (measured: 7 against 21 ns per
// particle at N = 1000), which a filter whose weights change every frame never sees.
constexpr std::size_t kWeightSets = 64;

std::vector<double> randomWeights(std::size_t n, Rng& rng) {
  std::vector<double> w(n);
  double sum = 0.0;
  for (double& v : w) sum += (v = uniform01(rng));
  for (double& v : w) v /= sum;
  return w;
}

void BM_SystematicResample(benchmark::State& state) {
  Rng rng = RngStreams(1).stream("bench.weights");
  std::vector<std::vector<double>> sets;
  for (std::size_t k = 0; k < kWeightSets; ++k) sets.push_back(randomWeights(static_cast<std::size_t>(state.range(0)), rng));
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(systematicResample(sets[k++ % kWeightSets], uniform01(rng)).data());
  state.SetComplexityN(state.range(0));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_SystematicResample)
    ->ArgName("particles")
    ->ArgsProduct({{100, 1000, 10000}})
    ->Unit(benchmark::kMicrosecond)
    ->Complexity();

void BM_EffectiveSampleSize(benchmark::State& state) {
  Rng rng = RngStreams(1).stream("bench.weights");
  const std::vector<double> w = randomWeights(static_cast<std::size_t>(state.range(0)), rng);
  for (auto _ : state) benchmark::DoNotOptimize(effectiveSampleSize(w));
}
BENCHMARK(BM_EffectiveSampleSize)->ArgName("particles")->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
