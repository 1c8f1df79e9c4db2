// The Rao-Blackwellized particle filter: resampling, copy-on-write maps, thread independence,
// the proposals, and a small SLAM run.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <stdexcept>

#include "core/rng.h"
#include "estimator/beacon_map.h"
#include "estimator/ekf_slam.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"
#include "estimator/rbpf_slam.h"
#include "estimator/registry.h"
#include "estimator/resampling.h"

namespace rolab {
namespace {

RangeMeasurement rangeTo(std::uint32_t beacon, double r, double t) {
  return {t, RadioId(100), RadioId(beacon), r, SensorKind::kUwb, LinkKind::kRobotToBeacon};
}

EstimatorInit initAt(const Pose2& p, std::vector<KnownBeacon> known = {}, std::uint64_t seed = 1) {
  EstimatorInit init;
  init.initial_pose = p;
  init.initial_cov = Mat3::Identity() * 1e-10;
  init.robot_radio = RadioId(100);
  init.known_beacons = std::move(known);
  init.seed = seed;
  return init;
}

// ---------------------------------------------------------------------------------- resampling ----

TEST(Resampling, EffectiveSampleSize) {
  // Expected: N for uniform weights, 1 for one particle, 2 for two equal halves.
  EXPECT_DOUBLE_EQ(effectiveSampleSize(std::vector<double>(8, 0.125)), 8.0);
  EXPECT_DOUBLE_EQ(effectiveSampleSize({0.0, 1.0, 0.0}), 1.0);
  EXPECT_DOUBLE_EQ(effectiveSampleSize({0.5, 0.0, 0.5, 0.0}), 2.0);
}

TEST(Resampling, SystematicCopiesFollowTheWeights) {
  // N = 10. Systematic resampling picks particle i floor(N w_i) or ceil(N w_i) times for every
  // offset u0, and N w_i times on average: copies = floor + Bernoulli(frac(N w_i)), so over T
  // offsets the mean is within 4·sqrt(p(1 − p)/T) of N w_i (p = frac(N w_i)).
  const std::vector<double> w{0.01, 0.04, 0.25, 0.005, 0.095, 0.3, 0.0, 0.15, 0.1, 0.05};
  const std::size_t n = w.size();
  const int T = 20000;
  std::vector<long> total(n, 0);
  Rng rng = RngStreams(9).stream("test.resample");
  for (int t = 0; t < T; ++t) {
    const std::vector<std::size_t> parents = systematicResample(w, uniform01(rng));
    ASSERT_EQ(parents.size(), n);
    std::vector<int> copies(n, 0);
    for (std::size_t p : parents) ++copies[p];
    for (std::size_t i = 0; i < n; ++i) {
      const double expected = static_cast<double>(n) * w[i];
      ASSERT_GE(copies[i], std::floor(expected - 1e-9)) << i;
      ASSERT_LE(copies[i], std::ceil(expected + 1e-9)) << i;
      total[i] += copies[i];
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double expected = static_cast<double>(n) * w[i];
    const double p = expected - std::floor(expected + 1e-9);
    EXPECT_NEAR(static_cast<double>(total[i]) / T, expected, 4.0 * std::sqrt(p * (1.0 - p) / T) + 1e-9) << i;
  }
}

// ------------------------------------------------------------------------------ copy-on-write ----

TEST(BeaconMapCow, UpdatingOneCopyLeavesTheOtherAlone) {
  // Two maps share one belief after a copy; an update through one map re-points only that map.
  BeaconMap a;
  a.set(BeaconId(1), BeaconPdf::gaussian(Vec2(3, 4), Mat2::Identity()));
  const BeaconMap b = a;
  ASSERT_EQ(a.share(BeaconId(1)).get(), b.share(BeaconId(1)).get());
  BeaconPdfOptions o;
  o.sigma_m = 0.1;
  a.set(BeaconId(1), a.find(BeaconId(1))->update(Vec2::Zero(), 4.0, o).pdf);
  EXPECT_NE(a.share(BeaconId(1)).get(), b.share(BeaconId(1)).get());
  EXPECT_EQ(b.find(BeaconId(1))->mean(), Vec2(3, 4));
  EXPECT_EQ(b.find(BeaconId(1))->cov(), Mat2::Identity());
  EXPECT_NE(a.find(BeaconId(1))->mean(), Vec2(3, 4));
}

/// A deep copy of what a belief says, to compare before and after.
struct BeliefContent {
  Vec2 mean;
  Mat2 cov;
  std::vector<WeightedPoint> samples;
  bool operator==(const BeliefContent& o) const {
    if (mean != o.mean || cov != o.cov || samples.size() != o.samples.size()) return false;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (samples[i].p != o.samples[i].p || samples[i].weight != o.samples[i].weight) return false;
    return true;
  }
};

TEST(BeaconMapCow, OnlyAnUnsharedBeliefIsWritableAndInPlaceEqualsCopy) {
  // writable() gives a belief only to the one map that holds it alone; an update written in place
  // is the same, number for number, as the update into a new belief (samples with pruning, then a
  // Gaussian), and the other map's shared belief is never touched.
  BeaconPdfOptions o;
  o.sigma_m = 0.1;
  o.ring_samples_per_m = 20.0;
  o.negligible_weight = 1e-5;
  o.gaussian_std_m = 0.15;
  o.likelihood = RobustRangeLikelihood(0.05, 20.0);
  Rng rng = RngStreams(2).stream("test.ring");
  const Vec2 beacon(3.0, 4.0);
  BeaconMap a;
  a.set(BeaconId(1), BeaconPdf::ringOfSamples(Vec2::Zero(), 5.0, o, rng));
  BeaconMap b = a;
  EXPECT_EQ(a.writable(BeaconId(1)), nullptr);  // shared with b
  EXPECT_EQ(a.writable(BeaconId(2)), nullptr);  // absent
  const BeliefContent shared{b.find(BeaconId(1))->mean(), b.find(BeaconId(1))->cov(), b.find(BeaconId(1))->sampleSet()};
  BeaconPdf::Ptr copy = a.share(BeaconId(1));
  a.set(BeaconId(1), copy->update(Vec2(2.0, 0.0), (beacon - Vec2(2.0, 0.0)).norm(), o).pdf);  // a now owns its own
  copy.reset();
  EXPECT_TRUE(BeliefContent({b.find(BeaconId(1))->mean(), b.find(BeaconId(1))->cov(), b.find(BeaconId(1))->sampleSet()}) ==
              shared);
  bool saw_gaussian = false;
  for (const Vec2& robot : {Vec2(-1.0, 1.0), Vec2(0.0, 6.0), Vec2(5.0, 1.0), Vec2(6.0, 5.0), Vec2(1.0, 8.0)}) {
    const double z = (beacon - robot).norm();
    const BeaconPdf::Update expected = a.find(BeaconId(1))->update(robot, z, o);
    BeaconPdf* own = a.writable(BeaconId(1));
    ASSERT_NE(own, nullptr);
    const BeaconPdf::Update u = own->updateInPlace(robot, z, o);
    EXPECT_EQ(u.pdf.get(), own);
    EXPECT_EQ(u.likelihood, expected.likelihood);
    EXPECT_EQ(u.inlier_probability, expected.inlier_probability);
    EXPECT_EQ(u.pdf->kind(), expected.pdf->kind());
    EXPECT_TRUE(BeliefContent({u.pdf->mean(), u.pdf->cov(), u.pdf->sampleSet()}) ==
                BeliefContent({expected.pdf->mean(), expected.pdf->cov(), expected.pdf->sampleSet()}));
    EXPECT_EQ(u.pdf->rangeHistory().size(), expected.pdf->rangeHistory().size());
    saw_gaussian = saw_gaussian || u.pdf->kind() == BeaconPdf::Kind::kGaussian;
  }
  EXPECT_TRUE(saw_gaussian);
  EXPECT_TRUE(BeliefContent({b.find(BeaconId(1))->mean(), b.find(BeaconId(1))->cov(), b.find(BeaconId(1))->sampleSet()}) ==
              shared);
}

TEST(RbpfCow, ResampledParticlesShareBeliefsAndNeverSeeEachOthersWrites) {
  // Two beacons, unknown; noisy odometry (σ_d = 0.25 m per frame against σ = 0.05 m ranges) so that
  // the weights spread; resampling whenever ESS < N (ess_threshold 1). After two frames the
  // children of one parent share its beliefs; a third frame writes to them. Expected: every belief
  // that existed before the third frame reads exactly as before (no write leaked into a belief
  // another particle holds), and every particle holds new beliefs.
  EkfConfig shared;
  shared.range_sigma_m = 0.05;
  shared.motion = {0.5, 0.0, 0.0, 0.1};
  RbpfConfig cfg;
  cfg.particles = 40;
  cfg.ess_threshold = 1.0;
  cfg.threads = 2;
  RbpfSlam pf(shared, cfg);
  pf.reset(initAt(Pose2(0, 0, 0)));
  const Vec2 beacons[] = {Vec2(3, 4), Vec2(-2, 5)};
  auto frameAt = [&](int k) {
    Frame f;
    f.time_s = 0.5 * k;
    f.has_odometry = true;
    f.odometry = {0.5, 0.0};
    const Pose2 truth(0.5 * k, 0, 0);
    for (std::uint32_t j = 0; j < 2; ++j)
      f.ranges.push_back(rangeTo(j + 1, RangeModel::range(truth, beacons[j]), f.time_s));
    return f;
  };
  pf.process(frameAt(1));
  pf.process(frameAt(2));
  ASSERT_GE(pf.resampleCount(), 1);
  std::map<const BeaconPdf*, std::pair<BeaconPdf::Ptr, BeliefContent>> before;
  std::vector<std::vector<const BeaconPdf*>> held;
  for (const RbpfParticle& p : pf.particles()) {
    held.emplace_back();
    for (const auto& [id, pdf] : p.map.entries()) {
      before[pdf.get()] = {pdf, {pdf->mean(), pdf->cov(), pdf->sampleSet()}};
      held.back().push_back(pdf.get());
    }
  }
  ASSERT_LT(before.size(), 2 * pf.particles().size());  // some beliefs are shared

  pf.process(frameAt(3));
  for (const auto& [raw, kept] : before) EXPECT_TRUE(BeliefContent({kept.first->mean(), kept.first->cov(), kept.first->sampleSet()}) == kept.second);
  // Every particle wrote both beliefs in frame 3, and a write never touches a belief in place:
  // every belief held now is a new object.
  for (const RbpfParticle& p : pf.particles())
    for (const auto& [id, pdf] : p.map.entries()) EXPECT_EQ(before.count(pdf.get()), 0u);
}

// ---------------------------------------------------------------------------- determinism ----

std::vector<Frame> circleFrames(const std::vector<Vec2>& beacons, int frames, double sigma, std::uint64_t seed,
                                std::vector<Pose2>* truth) {
  // A robot on a circle of radius 3 (0.3 m and 0.1 rad per frame, exact arcs), ranges to every
  // beacon every second frame with Gaussian noise σ, odometry noise from the α-model below.
  Rng rng = RngStreams(seed).stream("test.data");
  OdometryNoiseConfig alpha{0.02, 0.0, 0.02, 0.01};
  std::vector<Frame> out;
  Pose2 x(3.0, 0.0, M_PI / 2);
  if (truth) truth->assign(1, x);
  for (int k = 1; k <= frames; ++k) {
    const Odometry u{0.3, 0.1};
    x = ArcMotion::apply(x, u);
    if (truth) truth->push_back(x);
    Frame f;
    f.time_s = 0.1 * k;
    f.has_odometry = true;
    const Vec2 s = ArcMotion::incrementSigma(alpha, u, 0.0, 0.0);
    const double a = gaussian(rng), b = gaussian(rng);
    f.odometry = {u.distance_m + s(0) * a, u.dtheta_rad + s(1) * b};
    if (k % 2 == 0) {
      for (std::size_t j = 0; j < beacons.size(); ++j) {
        const double r = RangeModel::range(x, beacons[j]) + sigma * gaussian(rng);
        f.ranges.push_back(rangeTo(static_cast<std::uint32_t>(j + 1), r, f.time_s));
      }
    }
    out.push_back(std::move(f));
  }
  return out;
}

/// An RBPF with `shared` noise, `particles` particles and the `bias` states (other options the
/// defaults) run over `frames` from `start`.
std::unique_ptr<RbpfSlam> runOver(const EkfConfig& shared, const Pose2& start, const std::vector<Frame>& frames,
                                  int particles = 50, const SensorBiasOptions& bias = {}) {
  RbpfConfig cfg;
  cfg.particles = particles;
  auto pf = std::make_unique<RbpfSlam>(shared, cfg, bias);
  pf->reset(initAt(start));
  for (const Frame& f : frames) pf->process(f);
  return pf;
}

TEST(RbpfDeterminism, ResultsDoNotDependOnTheThreadCount) {
  // The same frames with 1 and 3 threads: every particle pose and weight and the estimate are
  // bit-identical (each particle draws from its own stream; reductions run in index order).
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5)};
  const std::vector<Frame> frames = circleFrames(beacons, 40, 0.05, 4, nullptr);
  EkfConfig shared;
  shared.range_sigma_m = 0.05;
  RbpfConfig cfg;
  cfg.particles = 64;
  std::vector<RbpfParticle> result[2];
  Estimate estimates[2];
  for (int t = 0; t < 2; ++t) {
    cfg.threads = t == 0 ? 1 : 3;
    RbpfSlam pf(shared, cfg);
    ASSERT_EQ(pf.threads(), cfg.threads);
    pf.reset(initAt(Pose2(3.0, 0.0, M_PI / 2)));
    for (const Frame& f : frames) pf.process(f);
    result[t] = pf.particles();
    estimates[t] = pf.estimate();
  }
  for (std::size_t i = 0; i < result[0].size(); ++i) {
    EXPECT_EQ(result[0][i].pose.x, result[1][i].pose.x);
    EXPECT_EQ(result[0][i].pose.theta, result[1][i].pose.theta);
    EXPECT_EQ(result[0][i].log_weight, result[1][i].log_weight);
  }
  ASSERT_EQ(estimates[0].beacons.size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(estimates[0].beacons[j].mean, estimates[1].beacons[j].mean);
}

TEST(RbpfDeepCopyMaps, SameResultsNoSharing) {
  // rbpf.deep_copy_maps copies every belief at resampling instead of sharing it. Expected: the
  // same particles, weights and estimate bit for bit (a copy reads like the original), and after
  // the run no belief object is held by two map entries, while the copy-on-write run, after
  // resampling, has fewer distinct beliefs than entries. Ranges only every second frame, so the
  // frames between a resampling and the next ranges leave the children sharing.
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5)};
  const std::vector<Frame> frames = circleFrames(beacons, 41, 0.05, 4, nullptr);
  EkfConfig shared;
  shared.range_sigma_m = 0.05;
  shared.motion = {0.1, 0.0, 0.05, 0.05};
  RbpfConfig cfg;
  cfg.particles = 64;
  cfg.ess_threshold = 1.0;  // resample after every frame with ranges
  cfg.threads = 1;
  std::vector<RbpfParticle> result[2];
  Estimate estimates[2];
  std::size_t distinct[2] = {0, 0}, entries[2] = {0, 0};
  long resamplings[2] = {0, 0};
  for (int d = 0; d < 2; ++d) {
    cfg.deep_copy_maps = d == 1;
    RbpfSlam pf(shared, cfg);
    pf.reset(initAt(Pose2(3.0, 0.0, M_PI / 2)));
    for (const Frame& f : frames) pf.process(f);
    result[d] = pf.particles();
    estimates[d] = pf.estimate();
    resamplings[d] = pf.resampleCount();
    std::set<const BeaconPdf*> seen;
    for (const RbpfParticle& p : pf.particles())
      for (const auto& [id, pdf] : p.map.entries()) {
        seen.insert(pdf.get());
        ++entries[d];
      }
    distinct[d] = seen.size();
  }
  ASSERT_GT(resamplings[0], 0);
  EXPECT_EQ(resamplings[0], resamplings[1]);
  ASSERT_EQ(result[0].size(), result[1].size());
  for (std::size_t i = 0; i < result[0].size(); ++i) {
    EXPECT_EQ(result[0][i].pose.x, result[1][i].pose.x);
    EXPECT_EQ(result[0][i].pose.y, result[1][i].pose.y);
    EXPECT_EQ(result[0][i].pose.theta, result[1][i].pose.theta);
    EXPECT_EQ(result[0][i].log_weight, result[1][i].log_weight);
  }
  ASSERT_EQ(estimates[0].beacons.size(), 3u);
  ASSERT_EQ(estimates[1].beacons.size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(estimates[0].beacons[j].mean, estimates[1].beacons[j].mean);
    EXPECT_EQ(estimates[0].beacons[j].cov, estimates[1].beacons[j].cov);
  }
  EXPECT_EQ(entries[0], 64u * 3u);
  EXPECT_EQ(entries[1], 64u * 3u);
  EXPECT_LT(distinct[0], entries[0]);   // copy-on-write: children still share
  EXPECT_EQ(distinct[1], entries[1]);   // deep copies: nothing shared
}

TEST(BeaconMapCow, DeepCopyOwnsEveryBelief) {
  // After deepCopy() a map holds new objects that read exactly like the ones it shared.
  BeaconMap a;
  a.set(BeaconId(1), BeaconPdf::gaussian(Vec2(3, 4), Mat2::Identity()));
  a.set(BeaconId(2), BeaconPdf::samples({{Vec2(1, 1), 0.25}, {Vec2(2, 1), 0.75}}));
  BeaconMap b = a;
  b.deepCopy();
  ASSERT_EQ(b.size(), 2u);
  for (const auto& [id, pdf] : a.entries()) {
    const BeaconPdf::Ptr copy = b.share(id);
    EXPECT_NE(copy.get(), pdf.get());
    EXPECT_EQ(copy->kind(), pdf->kind());
    EXPECT_TRUE(BeliefContent({copy->mean(), copy->cov(), copy->sampleSet()}) ==
                BeliefContent({pdf->mean(), pdf->cov(), pdf->sampleSet()}));
  }
}

// ---------------------------------------------------------------------------------- proposals ----

/// One frame of localization with known beacons: the posterior mean and covariance of the pose,
/// and the effective sample size, from `particles` particles under `proposal`.
struct OneFrame {
  Estimate estimate;
  double ess = 0.0;
};
OneFrame oneFrame(RbpfProposal proposal, int particles) {
  // Start (0, 0, 0) exactly; odometry (1, 0) with σ_d = 0.1, σ_θ = 0.05 (α_dd = 0.1, α_td = 0.05);
  // exact ranges from the true pose (1, 0) to three surveyed beacons, σ = 0.05.
  EkfConfig shared;
  shared.range_sigma_m = 0.05;
  shared.motion = {0.1, 0.0, 0.0, 0.05};
  RbpfConfig cfg;
  cfg.particles = particles;
  cfg.proposal = proposal;
  cfg.ess_threshold = 1e-6;  // keep the weights: no resampling
  cfg.outlier_weight = 0.0;
  const std::vector<KnownBeacon> known{{BeaconId(1), Vec2(10, 0)}, {BeaconId(2), Vec2(0, 10)}, {BeaconId(3), Vec2(-10, 1)}};
  RbpfSlam pf(shared, cfg);
  pf.reset(initAt(Pose2(0, 0, 0), known, 7));
  Frame f;
  f.time_s = 1.0;
  f.has_odometry = true;
  f.odometry = {1.0, 0.0};
  for (const KnownBeacon& b : known) f.ranges.push_back(rangeTo(b.id.value, RangeModel::range(Pose2(1, 0, 0), b.position), 1.0));
  pf.process(f);
  return {pf.estimate(), pf.lastEffectiveSampleSize()};
}

TEST(RbpfProposal, ImprovedAndStandardAgreeOnThePosterior) {
  // Both are importance samplers of the same posterior: their weighted means differ by no more than
  // 4 combined standard errors sqrt(var/ESS) per axis; the improved one wastes far fewer particles.
  const int n = 20000;
  const OneFrame s = oneFrame(RbpfProposal::kStandard, n), i = oneFrame(RbpfProposal::kImproved, n);
  for (int a = 0; a < 3; ++a) {
    const double se = std::sqrt(s.estimate.pose_cov(a, a) / s.ess + i.estimate.pose_cov(a, a) / i.ess);
    const double ms[3] = {s.estimate.pose.x, s.estimate.pose.y, s.estimate.pose.theta};
    const double mi[3] = {i.estimate.pose.x, i.estimate.pose.y, i.estimate.pose.theta};
    EXPECT_NEAR(ms[a], mi[a], 4.0 * se) << "axis " << a;
  }
  // Standard: the ranges (σ 0.05) cut the odometry spread (σ_d 0.1) about in half, so ESS is well
  // below N; the improved proposal samples the posterior of d directly (ESS near N; the heading,
  // unseen by ranges, is sampled from its prior in both).
  EXPECT_LT(s.ess, 0.7 * n);
  EXPECT_GT(i.ess, 0.9 * n);
}

// ----------------------------------------------------------------------------------- SLAM run ----

TEST(RbpfSlamRun, MapsUnknownBeaconsOnACircle) {
  // 120 frames (two laps of a radius-3 circle), ranges σ = 0.05 to four unknown beacons, every
  // representation. Expected: every beacon mapped, each within 4σ = 0.2 m of the truth (after
  // dozens of ranges from all around, the posterior std of a beacon is well below σ).
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const std::vector<Frame> frames = circleFrames(beacons, 120, 0.05, 2, &truth);
  for (const BeaconRepresentation representation : {BeaconRepresentation::kSamples, BeaconRepresentation::kMixture}) {
    EkfConfig shared;
    shared.range_sigma_m = 0.05;
    RbpfConfig cfg;
    cfg.particles = 100;
    cfg.representation = representation;
    RbpfSlam pf(shared, cfg);
    pf.reset(initAt(truth.front()));
    for (const Frame& f : frames) EXPECT_EQ(pf.process(f).status, StepStatus::kOk);
    const Estimate e = pf.estimate();
    ASSERT_EQ(e.beacons.size(), 4u) << static_cast<int>(representation);
    for (const BeaconEstimate& b : e.beacons) {
      EXPECT_LT((b.mean - beacons[b.id.value - 1]).norm(), 0.2) << static_cast<int>(representation) << " beacon " << b.id.value;
    }
    EXPECT_LT((e.pose.translation() - truth.back().translation()).norm(), 0.2) << static_cast<int>(representation);
    const BeliefSnapshot snap = pf.snapshot();
    EXPECT_EQ(snap.particles.size(), 100u);
    EXPECT_EQ(snap.beacons.size(), 4u);
  }
}

TEST(RbpfSlamRun, AGaussianStartedByAFalseShortRangeReentersAsARing) {
  // The first range to the beacon is a false 0.05 m (MRPT's simulator draws such outliers from
  // U[0, 2) m): its ring is so small that it is a Gaussian at once, at the robot, 5 m from the
  // beacon. Every later range then looks like an outlier to it and leaves it where it is, unless
  // it re-enters as a ring after rbpf.reinit_gaussian_after_outliers such ranges. Expected: with
  // the default (6) the beacon ends within 4σ = 0.2 m of the truth; with 0 it stays metres off.
  const std::vector<Vec2> beacons{Vec2(4, 4)};
  std::vector<Pose2> truth;
  std::vector<Frame> frames = circleFrames(beacons, 120, 0.05, 3, &truth);
  ASSERT_EQ(frames[1].ranges.size(), 1u);
  frames[1].ranges[0].range_m = 0.05;
  for (const BeaconRepresentation representation : {BeaconRepresentation::kSamples, BeaconRepresentation::kMixture}) {
    for (const int reinit : {6, 0}) {
      EkfConfig shared;
      shared.range_sigma_m = 0.05;
      RbpfConfig cfg;
      cfg.particles = 50;
      cfg.representation = representation;
      cfg.reinit_gaussian_after_outliers = reinit;
      RbpfSlam pf(shared, cfg);
      pf.reset(initAt(truth.front()));
      for (const Frame& f : frames) pf.process(f);
      const Estimate e = pf.estimate();
      ASSERT_EQ(e.beacons.size(), 1u);
      const double error = (e.beacons[0].mean - beacons[0]).norm();
      if (reinit > 0) {
        EXPECT_LT(error, 0.2) << static_cast<int>(representation);
      } else {
        EXPECT_GT(error, 1.0) << static_cast<int>(representation);
      }
    }
  }
}

// Ranges scatter with σ 0.3 m while the filter is configured with 0.1 m. With range.adapt_sigma
// the σ it reports (fitted by the median rule over a 60-range window, noise_adaptation.h) must be
// the data's within 4 of the fit's own standard deviations: the median rule's σ² has a relative
// spread of 2.333/√60 = 0.30 (RangeNoiseAdapter's tests), so σ's is about 0.15, and 4 of them
// allow 0.3 · (1 ± 0.60). Measured: 0.41, high (the beacons that became Gaussian while σ was
// still the configured 0.1 m are surer of themselves than their errors, which the fit reads as
// range noise). Configured as fixed, it reports no fitted σ (NaN, null in metrics.json).
TEST(RbpfSlamRun, FitsTheRangeSigmaOfTheData) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const std::vector<Frame> frames = circleFrames(beacons, 400, 0.3, 6, &truth);
  for (const bool adapt : {true, false}) {
    EkfConfig shared;
    shared.range_sigma_m = 0.1;
    shared.range_adaptation.enabled = adapt;
    const auto pf = runOver(shared, truth.front(), frames);
    double sigma = -1.0;
    for (const auto& [name, value] : pf->report().details)
      if (name == "range_sigma_m") sigma = value;
    if (adapt) {
      EXPECT_NEAR(sigma, 0.3, 0.3 * 4.0 * 0.5 * 2.333 / std::sqrt(60.0));
    } else {
      EXPECT_TRUE(std::isnan(sigma));
    }
  }
}

// A figure eight whose odometry turns `drift` [rad/s] too far to the left: circleFrames, but
// every 63 frames (a whole lap at 1 rad/s) the turn changes side (a turn-rate bias on a circle
// only changes its radius, which the map absorbs); the truth is re-integrated, the ranges and
// odometry noise kept, one range per beacon a second.
std::vector<Frame> driftingFigureEight(const std::vector<Vec2>& beacons, double drift, std::vector<Pose2>* truth_out) {
  std::vector<Pose2> truth;
  std::vector<Frame> frames = circleFrames(beacons, 800, 0.1, 7, &truth);
  const std::vector<Pose2> circle = truth;
  Pose2 x = truth.front();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const double side = (k / 63) % 2 == 0 ? 1.0 : -1.0;
    Frame& f = frames[k];
    const double noise = f.odometry.dtheta_rad - 0.1;
    x = ArcMotion::apply(x, {0.3, side * 0.1});
    truth[k + 1] = x;
    f.odometry.dtheta_rad = side * 0.1 + noise + drift * 0.1;
    if (k % 10 != 9) f.ranges.clear();
    for (RangeMeasurement& z : f.ranges) {
      const Vec2& b = beacons[z.to.value - 1];
      z.range_m += RangeModel::range(x, b) - RangeModel::range(circle[k + 1], b);
    }
  }
  *truth_out = truth;
  return frames;
}

// The odometry reports every turn 0.05 rad/s too far to the left (a gyro bias; 4 rad over the
// 80 s), the beacons are unknown, one range per beacon a second. The particles' own heading
// spread grows by about 16 mrad/√s while the bias adds 50 mrad each second, so without a drift
// state the path leaves the particle cloud. With slam.estimate_heading_drift (prior σ = the true
// drift) each particle carries its own drift and the weights choose it with the path (the
// frames: driftingFigureEight). Expected:
// the reported drift within a quarter of the truth of it (an estimate that learned nothing stays
// near the prior's 0; the particles' reported spread is no error bar: resampling narrows it to
// 4e-4 rad/s, far below its 7e-3 error), and a final pose error below half of the run without the
// state. Off, no drift is reported.
TEST(RbpfSlamRun, EstimatesTheOdometryHeadingDrift) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const double drift = 0.05;
  const std::vector<Frame> frames = driftingFigureEight(beacons, drift, &truth);
  double error[2] = {0.0, 0.0};
  for (const bool on : {true, false}) {
    EkfConfig shared;
    shared.range_sigma_m = 0.1;
    SensorBiasOptions bias;
    bias.estimate_heading_drift = on ? AutoSwitch::kOn : AutoSwitch::kAuto;  // auto: off in the RBPF
    bias.heading_drift_sigma_radps = drift;  // the truth is 1σ of the prior
    const auto pf = runOver(shared, truth.front(), frames, 100, bias);
    error[on ? 0 : 1] = (pf->estimate().pose.translation() - truth.back().translation()).norm();
    double b = std::nan(""), spread = std::nan("");
    for (const auto& [name, value] : pf->report().details) {
      if (name == "heading_drift_radps") b = value;
      if (name == "heading_drift_sigma_radps") spread = value;
    }
    if (on) {
      EXPECT_NEAR(b, drift, 0.25 * drift) << "spread " << spread;
      EXPECT_GT(spread, 0.0);
    } else {
      EXPECT_TRUE(std::isnan(b));
    }
  }
  EXPECT_LT(error[0], 0.5 * error[1]) << "with the drift " << error[0] << " m, without " << error[1] << " m";
}

// The odometry EKF beside the particles (rbpf_slam.h, "Odometry noise and residual drift") on
// the drifting figure eight (0.05 rad/s), with a residual drift state of prior σ 0.05 rad/s (as
// the self-calibration sets it) and motion.adapt on: it is an ekf-slam over the same frames (the
// same turn factor and drift, bit for bit, as one built here with those options), its drift is
// the truth within 4 of that EKF's own σ, and every particle turns by it: the final pose error
// below half of the run without it (motion.adapt off: no EKF, the α's, no correction).
TEST(RbpfSlamRun, ItsOdometryEkfFitsTheTurnNoiseAndTheDriftEveryParticleTakesOff) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const std::vector<Frame> frames = driftingFigureEight(beacons, 0.05, &truth);
  double error[2] = {0.0, 0.0};
  for (const bool on : {true, false}) {
    EkfConfig shared;
    shared.range_sigma_m = 0.1;
    shared.adapt_motion = on ? AutoSwitch::kOn : AutoSwitch::kOff;
    RbpfConfig cfg;
    cfg.particles = 100;
    cfg.residual_drift_sigma_radps = 0.05;
    RbpfSlam pf(shared, cfg);
    pf.reset(initAt(truth.front()));
    for (const Frame& f : frames) pf.process(f);
    error[on ? 0 : 1] = (pf.estimate().pose.translation() - truth.back().translation()).norm();
    std::map<std::string, double> d;
    for (const auto& [name, value] : pf.report().details) d[name] = value;
    if (!on) {
      EXPECT_TRUE(std::isnan(d.at("odometry_variance_factor_turn")));
      EXPECT_TRUE(std::isnan(d.at("residual_heading_drift_radps")));
      continue;
    }
    EkfConfig c = shared;
    c.adapt_distance = AutoSwitch::kOff;
    SensorBiasOptions bias;
    bias.estimate_range_scale = bias.estimate_range_offset = AutoSwitch::kOff;
    bias.estimate_heading_drift = AutoSwitch::kOn;
    bias.heading_drift_sigma_radps = 0.05;
    EkfSlam ekf(c, SlamOptions{}, bias, "reference");
    ekf.reset(initAt(truth.front()));
    for (const Frame& f : frames) ekf.process(f);
    EXPECT_EQ(d.at("odometry_variance_factor_turn"), ekf.motionNoiseFactor(1));
    EXPECT_NE(ekf.motionNoiseFactor(1), 1.0);  // fitted
    EXPECT_EQ(d.at("residual_heading_drift_radps"), ekf.headingDrift());
    const int k = ekf.headingDriftIndex();
    ASSERT_GE(k, 0);
    EXPECT_NEAR(ekf.headingDrift(), 0.05, 4.0 * std::sqrt(ekf.covariance()(k, k)));
  }
  EXPECT_LT(error[0], 0.5 * error[1]) << "with the odometry EKF " << error[0] << " m, without " << error[1] << " m";
}

// The particles draw with the odometry EKF's factor, so where it reaches its bound (an uncorrected
// 0.05 rad/s drift, which only a turn noise far above the α's explains, bound 4) the RBPF says so
// as the EKFs do; on the same drive without the drift, nothing.
TEST(RbpfSlamRun, SaysWhenItsOdometryEkfsNoiseFactorReachesItsBound) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  for (const double drift : {0.05, 0.0}) {
    std::vector<Pose2> truth;
    const std::vector<Frame> frames = driftingFigureEight(beacons, drift, &truth);
    EkfConfig shared;
    shared.range_sigma_m = 0.1;
    shared.adapt_motion = AutoSwitch::kOn;
    shared.motion_adaptation.max_factor = 4.0;
    RbpfConfig cfg;
    cfg.particles = 30;
    RbpfSlam pf(shared, cfg);
    pf.reset(initAt(truth.front()));
    for (const Frame& f : frames) pf.process(f);
    const EstimatorReport r = pf.report();
    bool said = false;
    for (const std::string& d : r.diagnostics) said = said || d.find("adapt_max_factor") != std::string::npos;
    double q = 0.0;
    for (const auto& [name, value] : r.details)
      if (name == "odometry_variance_factor_turn") q = value;
    EXPECT_EQ(said, drift > 0.0) << "turn factor " << q;
  }
}

// lookAhead: the odometry EKF sees the first 300 frames before the particles do, and the
// particles draw those frames with its factor at their end. Afterwards the EKF has seen the same
// frames in the same order as without the look-ahead (the same factor, bit for bit), while the
// particles, whose early turn draws were scaled differently, are elsewhere.
TEST(RbpfSlamRun, LookAheadDrawsTheFramesInHandWithTheFactorAtTheirEnd) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const std::vector<Frame> frames = driftingFigureEight(beacons, 0.0, &truth);
  EkfConfig shared;
  shared.range_sigma_m = 0.1;
  shared.adapt_motion = AutoSwitch::kOn;
  RbpfConfig cfg;
  cfg.particles = 30;
  double factor[2];
  Pose2 pose[2];
  for (int ahead = 0; ahead < 2; ++ahead) {
    RbpfSlam pf(shared, cfg);
    pf.reset(initAt(truth.front()));
    if (ahead) pf.lookAhead(FrameLog(frames.begin(), frames.begin() + 300));
    for (const Frame& f : frames) pf.process(f);
    for (const auto& [name, value] : pf.report().details)
      if (name == "odometry_variance_factor_turn") factor[ahead] = value;
    pose[ahead] = pf.estimate().pose;
  }
  EXPECT_EQ(factor[0], factor[1]);
  EXPECT_NE(pose[0].x, pose[1].x);
}

// An RBPF with its odometry EKF and nothing to calibrate (self-calibration off, as with a stated
// calibration) is still wrapped by makeEstimator and restarts once at the end of its window: its
// finish() is, pose for pose and bit for bit, an RBPF whose EKF looked ahead over the window's
// frames and then took every frame; a plain RBPF (motion.adapt off) is not wrapped (no revision).
TEST(RbpfSlamRun, WithItsOdometryEkfItRestartsOnceAfterTheWindowEvenWithNothingToCalibrate) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const std::vector<Frame> frames = driftingFigureEight(beacons, 0.0, &truth);
  EstimatorSpec spec;
  spec.name = "rbpf";
  spec.ekf.range_sigma_m = 0.1;
  spec.ekf.adapt_motion = AutoSwitch::kOn;
  spec.rbpf.particles = 30;
  spec.slam.bias.self_calibrate = AutoSwitch::kOff;
  spec.slam.bias.self_calibration_window_s = 20.0;
  auto wrapped = makeEstimator(spec);
  wrapped->reset(initAt(truth.front()));
  for (const Frame& f : frames) wrapped->process(f);
  const auto revised = wrapped->finish();
  ASSERT_TRUE(revised.has_value());
  ASSERT_EQ(revised->size(), frames.size() + 1);

  std::size_t window = 0;  // the frames up to the first one 20 s after the start, as the wrapper keeps them
  while (frames[window].time_s < 20.0) ++window;  // initAt starts at t = 0
  EstimatorSpec inner = spec;
  inner.rbpf.look_ahead = false;
  RbpfSlam pf(inner.ekf, inner.rbpf, inner.slam.bias, "rbpf", inner.slam.slam);
  pf.reset(initAt(truth.front()));
  pf.lookAhead(FrameLog(frames.begin(), frames.begin() + static_cast<long>(window) + 1));
  for (std::size_t k = 0; k < frames.size(); ++k) {
    pf.process(frames[k]);
    EXPECT_EQ((*revised)[k + 1].pose.x, pf.estimate().pose.x) << k;
    EXPECT_EQ((*revised)[k + 1].pose.theta, pf.estimate().pose.theta) << k;
  }
  spec.ekf.adapt_motion = AutoSwitch::kOff;
  auto plain = makeEstimator(spec);
  plain->reset(initAt(truth.front()));
  for (const Frame& f : frames) plain->process(f);
  EXPECT_FALSE(plain->finish().has_value());
}

// Ranges read 5 % long (z = 1.05·h), four unknown beacons, σ 0.05 m, 60 s on the circle. With
// slam.estimate_range_scale each particle carries its own scale (prior N(1, 0.1²), walk 3e-4/√s):
// the reported scale must be the truth 1/1.05 within 4 of what the walk alone lets it wander over
// the run (3e-4·√60 s = 0.0023; the ranges pin it far tighter, σ/(r·√N) ≈ 3e-4), and the final
// pose error below half of the run that reads the ranges at face value. Off, no scale is reported.
TEST(RbpfSlamRun, EstimatesTheRangeScale) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  std::vector<Frame> frames = circleFrames(beacons, 600, 0.05, 12, &truth);
  for (Frame& f : frames)
    for (RangeMeasurement& z : f.ranges) z.range_m *= 1.05;
  double error[2] = {0.0, 0.0};
  for (const bool on : {true, false}) {
    SCOPED_TRACE(on ? "scale state" : "no scale state");
    EkfConfig shared;
    shared.range_sigma_m = 0.05;
    SensorBiasOptions bias;
    bias.estimate_range_scale = on ? AutoSwitch::kOn : AutoSwitch::kAuto;  // auto: off in the RBPF
    const auto pf = runOver(shared, truth.front(), frames, 100, bias);
    error[on ? 0 : 1] = (pf->estimate().pose.translation() - truth.back().translation()).norm();
    double scale = std::nan("");
    for (const auto& [name, value] : pf->report().details)
      if (name == "range_scale") scale = value;
    if (on) {
      EXPECT_NEAR(scale, 1.0 / 1.05, 4.0 * RbpfConfig{}.range_scale_walk * std::sqrt(60.0));
    } else {
      EXPECT_TRUE(std::isnan(scale));
    }
  }
  EXPECT_LT(error[0], 0.5 * error[1]) << "with the scale " << error[0] << " m, without " << error[1] << " m";
  // The offset is not a state of the RBPF: asking for it is refused, not ignored.
  SensorBiasOptions offset;
  offset.estimate_range_offset = AutoSwitch::kOn;
  EXPECT_THROW(RbpfSlam(EkfConfig{}, RbpfConfig{}, offset), std::invalid_argument);
}

// The self-check (nis_check.h) on the RBPF's predictive innovations. Two laps of the circle with
// four unknown beacons, then at frame 300 (30 s) the odometry reports a 1.5 rad turn that did not
// happen: every particle's path turns away from its map, the ranges contradict it, and the windowed
// median NIS (100 ranges, 5 s here) must exceed its bound from then on, never before. Reported
// only by default (no recovery, a diagnostic); with self_check.inflate the particles' pose spread
// is widened at least once. Without the slip the check stays silent, and it changes no estimate.
TEST(RbpfSlamRun, SelfCheckFindsAnOdometrySlip) {
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const std::vector<Frame> clean = circleFrames(beacons, 600, 0.05, 8, &truth);
  std::vector<Frame> slipped = clean;
  slipped[299].odometry.dtheta_rad += 1.5;
  const auto detail = [](const EstimatorReport& r, const std::string& key) {
    for (const auto& [name, value] : r.details)
      if (name == key) return value;
    return -1.0;  // absent: fails every expectation below
  };
  for (const bool inflate : {false, true}) {
    SCOPED_TRACE(inflate ? "inflate" : "report only");
    EkfConfig shared;
    shared.range_sigma_m = 0.05;
    shared.self_check.inflate = inflate;
    const EstimatorReport r = runOver(shared, truth.front(), slipped)->report();
    EXPECT_GE(detail(r, "inconsistent_s"), 1.0);
    EXPECT_GE(detail(r, "inconsistent_first_s"), 30.0);
    ASSERT_FALSE(r.diagnostics.empty());
    EXPECT_NE(r.diagnostics.back().find("innovations exceeded their covariance"), std::string::npos) << r.diagnostics.back();
    if (inflate) {
      EXPECT_GE(detail(r, "recoveries"), 1.0);
      EXPECT_GE(detail(r, "recovery_first_s"), 30.0);
    } else {
      EXPECT_EQ(detail(r, "recoveries"), 0.0);
    }
  }
  Estimate e[2];
  for (const bool on : {true, false}) {
    EkfConfig shared;
    shared.range_sigma_m = 0.05;
    shared.self_check.enabled = on;
    const auto pf = runOver(shared, truth.front(), clean);
    e[on ? 0 : 1] = pf->estimate();
    const EstimatorReport r = pf->report();
    if (on) {
      EXPECT_EQ(detail(r, "inconsistent_s"), 0.0);
      EXPECT_TRUE(r.diagnostics.empty()) << r.diagnostics.front();
    } else {
      EXPECT_TRUE(std::isnan(detail(r, "inconsistent_s")));
    }
  }
  EXPECT_EQ(e[0].pose.x, e[1].pose.x);
  EXPECT_EQ(e[0].pose.y, e[1].pose.y);
  EXPECT_EQ(e[0].pose.theta, e[1].pose.theta);
  ASSERT_EQ(e[0].beacons.size(), e[1].beacons.size());
  for (std::size_t j = 0; j < e[0].beacons.size(); ++j) EXPECT_EQ(e[0].beacons[j].mean, e[1].beacons[j].mean);
}

TEST(RbpfSlamRun, FrameUncertaintyWidensCovariancesAndMovesNoMean) {
  // rbpf.frame_uncertainty adds the map's frame error to the reported covariances only. Expected,
  // on the same frames with it on and off: the same means to the bit, every beacon and the pose
  // covariance larger or equal (on − off positive semi-definite), and strictly larger somewhere.
  const std::vector<Vec2> beacons{Vec2(4, 4), Vec2(-4, 3), Vec2(0, -5), Vec2(5, -2)};
  std::vector<Pose2> truth;
  const std::vector<Frame> frames = circleFrames(beacons, 120, 0.05, 5, &truth);
  Estimate e[2];
  for (const bool on : {false, true}) {
    EkfConfig shared;
    shared.range_sigma_m = 0.05;
    RbpfConfig cfg;
    cfg.particles = 50;
    cfg.frame_uncertainty = on;
    RbpfSlam pf(shared, cfg);
    pf.reset(initAt(truth.front()));
    for (const Frame& f : frames) pf.process(f);
    e[on ? 1 : 0] = pf.estimate();
  }
  ASSERT_EQ(e[0].beacons.size(), 4u);
  ASSERT_EQ(e[1].beacons.size(), 4u);
  EXPECT_EQ(e[0].pose.x, e[1].pose.x);
  EXPECT_EQ(e[0].pose.y, e[1].pose.y);
  EXPECT_EQ(e[0].pose.theta, e[1].pose.theta);
  const Eigen::SelfAdjointEigenSolver<Mat3> pose_gain(e[1].pose_cov - e[0].pose_cov);
  EXPECT_GE(pose_gain.eigenvalues().minCoeff(), -1e-15);
  EXPECT_GT(pose_gain.eigenvalues().maxCoeff(), 0.0);
  double widened = 0.0;
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_EQ(e[0].beacons[j].id, e[1].beacons[j].id);
    EXPECT_EQ(e[0].beacons[j].mean, e[1].beacons[j].mean);
    const Eigen::SelfAdjointEigenSolver<Mat2> gain(e[1].beacons[j].cov - e[0].beacons[j].cov);
    EXPECT_GE(gain.eigenvalues().minCoeff(), -1e-15) << "beacon " << j;
    widened = std::max(widened, gain.eigenvalues().maxCoeff());
  }
  EXPECT_GT(widened, 0.0);
}

TEST(RbpfSlamRun, IgnoresBeaconToBeaconAndForeignRanges) {
  // Expected: a beacon-to-beacon range and a range sent by another radio are ignored, not mapped.
  EkfConfig shared;
  RbpfConfig cfg;
  cfg.particles = 8;
  RbpfSlam pf(shared, cfg);
  pf.reset(initAt(Pose2()));
  Frame f;
  f.time_s = 0.1;
  RangeMeasurement b2b = rangeTo(1, 3.0, 0.1);
  b2b.from = RadioId(2);
  b2b.link = LinkKind::kBeaconToBeacon;
  RangeMeasurement foreign = rangeTo(1, 3.0, 0.1);
  foreign.from = RadioId(7);
  f.ranges = {b2b, foreign};
  const StepResult r = pf.process(f);
  EXPECT_EQ(r.ranges_ignored, 2);
  EXPECT_TRUE(pf.estimate().beacons.empty());
}

TEST(RbpfSnapshot, CapsParticlesAndSamples) {
  // 300 particles, caps 50 particles and 20 samples: the snapshot holds 50 particles and at most
  // 20 samples for the one beacon (a fresh ring of ~300 samples).
  EkfConfig shared;
  RbpfConfig cfg;
  cfg.particles = 300;
  cfg.snapshot_particles = 50;
  cfg.snapshot_samples = 20;
  RbpfSlam pf(shared, cfg);
  pf.reset(initAt(Pose2()));
  Frame f;
  f.time_s = 0.1;
  f.ranges = {rangeTo(1, 5.0, 0.1)};
  pf.process(f);
  const BeliefSnapshot s = pf.snapshot();
  EXPECT_EQ(s.particles.size(), 50u);
  ASSERT_EQ(s.beacons.size(), 1u);
  EXPECT_EQ(s.beacons[0].samples.size(), 20u);
}

}  // namespace
}  // namespace rolab
