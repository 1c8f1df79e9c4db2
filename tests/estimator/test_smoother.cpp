#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <string>

#include <ceres/ceres.h>

#include "circle_drive.h"
#include "core/rng.h"
#include "estimator/motion_model.h"
#include "estimator/registry.h"
#include "estimator/robust_loss.h"
#include "estimator/smoother.h"
#include "estimator/smoother_factors.h"

namespace rolab {
namespace {

using namespace smoother_detail;

// ------------------------------------------------------------------ factor derivatives ----

/// Autodiff Jacobians of `cost` against Ceres' central differences of the same functor, at
/// `blocks`. Central differences with relative step h = 1e-6 err by O(h²) plus rounding O(ε/h):
/// below 1e-7 for these residuals of order one.
void expectJacobiansMatch(ceres::CostFunction& autodiff, ceres::CostFunction& numeric, std::vector<double*> blocks) {
  const int nr = autodiff.num_residuals();
  const auto& sizes = autodiff.parameter_block_sizes();
  std::vector<std::vector<double>> ja(sizes.size()), jn(sizes.size());
  std::vector<double*> pa, pn;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    ja[i].resize(static_cast<std::size_t>(nr * sizes[i]));
    jn[i].resize(static_cast<std::size_t>(nr * sizes[i]));
    pa.push_back(ja[i].data());
    pn.push_back(jn[i].data());
  }
  std::vector<double> ra(static_cast<std::size_t>(nr)), rn(static_cast<std::size_t>(nr));
  ASSERT_TRUE(autodiff.Evaluate(blocks.data(), ra.data(), pa.data()));
  ASSERT_TRUE(numeric.Evaluate(blocks.data(), rn.data(), pn.data()));
  for (int r = 0; r < nr; ++r) EXPECT_DOUBLE_EQ(ra[static_cast<std::size_t>(r)], rn[static_cast<std::size_t>(r)]);
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    for (std::size_t e = 0; e < ja[i].size(); ++e) {
      EXPECT_NEAR(ja[i][e], jn[i][e], 1e-7 * std::max(1.0, std::abs(jn[i][e]))) << "block " << i << " entry " << e;
    }
  }
}

const std::vector<Piece> kPieces{{0.3, 0.2, 0.1}, {0.25, -0.05, 0.1}, {0.1, 0.4, 0.05}};

TEST(SmootherFactors, EveryFactorsAutodiffGradientMatchesCentralDifferences) {
  std::array<double, 3> a{1.0, -2.0, 0.7}, b{1.4, -1.6, 1.3};
  std::array<double, 2> beacon{4.0, 3.0}, beacon2{-3.0, 1.0}, cal{0.95, 0.1};
  double drift = 0.02, k = 1.03;
  Mat3 U;
  U << 10.0, 1.0, 0.5, 0.0, 20.0, 2.0, 0.0, 0.0, 30.0;
  {
    OdometryFactor f{kPieces, U};
    ceres::AutoDiffCostFunction<OdometryFactor, 3, 3, 3, 1, 1> ad(new OdometryFactor(f));
    ceres::NumericDiffCostFunction<OdometryFactor, ceres::CENTRAL, 3, 3, 3, 1, 1> nd(new OdometryFactor(f));
    expectJacobiansMatch(ad, nd, {a.data(), b.data(), &drift, &k});
  }
  {
    RangeFactor f{kPieces, 5.2, 1.0 / 0.3, 0.97};
    ceres::AutoDiffCostFunction<RangeFactor, 1, 3, 2, 2, 1, 1> ad(new RangeFactor(f));
    ceres::NumericDiffCostFunction<RangeFactor, ceres::CENTRAL, 1, 3, 2, 2, 1, 1> nd(new RangeFactor(f));
    expectJacobiansMatch(ad, nd, {a.data(), beacon.data(), cal.data(), &drift, &k});
  }
  {
    BeaconRangeFactor f{7.1, 1.0 / 0.1, 0.97};
    ceres::AutoDiffCostFunction<BeaconRangeFactor, 1, 2, 2, 2> ad(new BeaconRangeFactor(f));
    ceres::NumericDiffCostFunction<BeaconRangeFactor, ceres::CENTRAL, 1, 2, 2, 2> nd(new BeaconRangeFactor(f));
    expectJacobiansMatch(ad, nd, {beacon.data(), beacon2.data(), cal.data()});
  }
  {
    PosePrior f{Vec3(0.9, -2.1, 0.6 + 2.0 * M_PI), U};  // a mean a whole turn away: same heading
    ceres::AutoDiffCostFunction<PosePrior, 3, 3> ad(new PosePrior(f));
    ceres::NumericDiffCostFunction<PosePrior, ceres::CENTRAL, 3, 3> nd(new PosePrior(f));
    expectJacobiansMatch(ad, nd, {a.data()});
    double r[3];
    const double* blocks[] = {a.data()};
    ad.Evaluate(blocks, r, nullptr);
    EXPECT_NEAR(r[2], 30.0 * 0.1, 1e-9);  // the heading residual is wrapped
  }
  {
    DiagonalPrior<2> f{{1.0, 0.0}, {10.0, 2.0}};
    ceres::AutoDiffCostFunction<DiagonalPrior<2>, 2, 2> ad(new DiagonalPrior<2>(f));
    ceres::NumericDiffCostFunction<DiagonalPrior<2>, ceres::CENTRAL, 2, 2> nd(new DiagonalPrior<2>(f));
    expectJacobiansMatch(ad, nd, {cal.data()});
  }
}

TEST(SmootherFactors, ComposedPiecesAreTheMotionModelsArcs) {
  // With no drift and unit distance scale the smoother moves exactly as the filters' arcPredict.
  Vec3 pose(1.0, 2.0, -0.4);
  double x = pose(0), y = pose(1), th = pose(2);
  composePieces(kPieces, 0.0, 1.0, x, y, th);
  for (const Piece& p : kPieces) arcPredict(pose, Odometry{p.d, p.dth});
  EXPECT_NEAR(x, pose(0), 1e-12);
  EXPECT_NEAR(y, pose(1), 1e-12);
  EXPECT_NEAR(th, pose(2), 1e-12);
  // Drift ω turns the robot by −ω·Δt per piece; the distance scale stretches every piece.
  double x2 = 1.0, y2 = 2.0, th2 = -0.4;
  composePieces(kPieces, 0.5, 2.0, x2, y2, th2);
  Vec3 manual(1.0, 2.0, -0.4);
  for (const Piece& p : kPieces) arcPredict(manual, Odometry{2.0 * p.d, p.dth - 0.5 * p.dt});
  EXPECT_NEAR(x2, manual(0), 1e-12);
  EXPECT_NEAR(y2, manual(1), 1e-12);
  EXPECT_NEAR(th2, manual(2), 1e-12);
}

// ------------------------------------------------------- problems with a known answer ----

/// A robot standing at `at` for `frames` frames of 0.1 s, ranging the known beacons in turn with the
/// given measured ranges. Its pose is pinned: a 1e-7 prior and odometry floors of 1e-7, so the
/// solved calibration is the closed-form regression of the corrected ranges on the true ones.
struct Standing {
  Pose2 at{0.0, 0.0, 0.0};
  std::vector<KnownBeacon> beacons{{BeaconId(1), {5.0, 0.0}}, {BeaconId(2), {0.0, 12.0}}, {BeaconId(3), {-20.0, -3.0}}};
  std::vector<double> z;  // measured range of frame i, to beacon i % 3

  double trueRange(std::size_t i) const { return (beacons[i % 3].position - at.translation()).norm(); }

  EstimatorSpec spec() const {
    EstimatorSpec s;
    s.name = "smoother";
    s.ekf.range_sigma_m = 0.2;
    s.ekf.motion_floor_m = 1e-7;
    s.ekf.motion_floor_rad = 1e-7;
    s.smoother.init = SmootherInit::kDeadReckoning;
    s.smoother.estimate_heading_drift = false;
    s.smoother.estimate_range_noise = false;
    s.smoother.covariance = false;
    return s;
  }

  /// Runs the smoother over the ranges and returns its solve report.
  SmootherReport run(const EstimatorSpec& spec) const {
    Smoother sm(spec);
    EstimatorInit init;
    init.initial_pose = at;
    init.initial_cov = Mat3::Identity() * 1e-14;
    init.robot_radio = RadioId(100);
    init.known_beacons = beacons;
    sm.reset(init);
    for (std::size_t i = 0; i < z.size(); ++i) {
      Frame f;
      f.time_s = 0.1 * static_cast<double>(i + 1);
      f.has_odometry = true;
      f.ranges.push_back(test::uwb(f.time_s, beacons[i % 3], z[i]));
      sm.process(f);
    }
    const auto revised = sm.finish();
    EXPECT_TRUE(revised);
    if (revised) {
      EXPECT_EQ(revised->size(), z.size() + 1);
    }
    EXPECT_EQ(sm.solveReport().range_terms, static_cast<int>(z.size()));
    return sm.solveReport();
  }

  /// Runs the smoother and returns its estimated (scale, offset) (the fixed one when not estimated).
  std::pair<double, double> solve(const EstimatorSpec& spec) const {
    double scale = spec.ekf.range.scale, offset = spec.ekf.range.offset_m;
    for (const auto& [key, v] : run(spec).calibration) {
      if (key == "range_scale") scale = v;
      if (key == "range_offset_m") offset = v;
    }
    return {scale, offset};
  }
};

TEST(Smoother, RangeCalibrationIsTheRegressionWithItsPriors) {
  // Ranges 7 % long with a 0.3 m offset and noise σ on the reading z: minimize
  //   Σ (s·z + o − h)² / (σ·s/s₀)² + (s − 1)² / σ_s² + o² / σ_o²   (s₀ = range.scale = 1),
  // i.e. Σ (z − (h − o)/s)² / σ² with the priors (rangeResidual, smoother_factors.h): a 2-D
  // nonlinear least-squares problem, solved here by Gauss–Newton with its analytic Jacobian.
  Standing w;
  Rng rng(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (std::size_t i = 0; i < 60; ++i) w.z.push_back((w.trueRange(i) - 0.3) / 0.934 + noise(rng));
  const EstimatorSpec spec = w.spec();
  ASSERT_EQ(spec.ekf.range.scale, 1.0);
  const double c = 1.0 / 0.2, is = 1.0 / spec.smoother.range_scale_sigma, io = 1.0 / spec.smoother.range_offset_sigma_m;
  Eigen::Vector2d expected(1.0, 0.0);
  Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
  for (int it = 0; it < 100; ++it) {
    const double sc = expected(0), of = expected(1);
    N = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < w.z.size(); ++i) {
      const double h = w.trueRange(i);
      const double r = c * (w.z[i] + (of - h) / sc);
      const Eigen::Vector2d J(c * (h - of) / (sc * sc), c / sc);
      N += J * J.transpose();
      g += J * r;
    }
    N(0, 0) += is * is;
    N(1, 1) += io * io;
    g(0) += is * is * (sc - 1.0);
    g(1) += io * io * of;
    expected -= N.ldlt().solve(g);
  }
  const auto [scale, offset] = w.solve(spec);
  // Ceres' stopping rule (a relative cost change of 1e-10) leaves errors of order 1e-6 here.
  EXPECT_NEAR(scale, expected(0), 1e-5);
  EXPECT_NEAR(offset, expected(1), 1e-5);
  // And it is near the truth: within 4σ of the regression's own uncertainty.
  const Eigen::Matrix2d cov = N.inverse();
  EXPECT_NEAR(scale, 0.934, 4.0 * std::sqrt(cov(0, 0)) + 0.1);  // the prior pulls towards 1 a little
}

// smoother.select_range_calibration on the same standing robot: ranges 7 % long with a 0.3 m offset
// save far more than k·ln(n) = 2·ln 60 = 8.2 with the two states, so they are kept; unbiased ranges
// save what the states fit of the noise alone, a χ²₂ draw (mean 2, above 8.2 with probability
// e^{-4.1} = 1.7 %), so they are dropped and the fixed range.scale / range.offset are used.
TEST(Smoother, KeepsTheRangeCalibrationOnlyWhereTheDataAskForIt) {
  for (const bool biased : {true, false}) {
    SCOPED_TRACE(biased ? "biased" : "unbiased");
    Standing w;
    Rng rng(7);
    std::normal_distribution<double> noise(0.0, 0.2);
    for (std::size_t i = 0; i < 60; ++i)
      w.z.push_back((biased ? (w.trueRange(i) - 0.3) / 0.934 : w.trueRange(i)) + noise(rng));
    const SmootherReport r = w.run(w.spec());
    EXPECT_NEAR(r.calibration_cost_threshold, 2.0 * std::log(60.0), 1e-9);
    if (biased) {
      EXPECT_EQ(r.calibration_kept, 1.0);
      // So plain that the extra solve is skipped: a state's z² alone is ten times the threshold.
      EXPECT_TRUE(std::isnan(r.calibration_cost_gain));
      EXPECT_GT(r.calibration_wald_max, 10.0 * r.calibration_cost_threshold);
      EXPECT_FALSE(r.calibration.empty());
    } else {
      EXPECT_EQ(r.calibration_kept, 0.0);
      EXPECT_LT(r.calibration_cost_gain, r.calibration_cost_threshold);
      EXPECT_LT(r.calibration_wald_max, 10.0 * r.calibration_cost_threshold);
      for (const auto& [key, v] : r.calibration) EXPECT_NE(key.rfind("range_", 0), 0u) << key;
    }
  }
}

/// The smoother for the test circle: range σ `sigma_m`, no range scale/offset states, a beacon
/// entering after 1 m of baseline.
EstimatorSpec circleSmootherSpec(double sigma_m) {
  EstimatorSpec spec;
  spec.name = "smoother";
  spec.ekf.range_sigma_m = sigma_m;
  spec.smoother.estimate_range_scale = false;
  spec.smoother.estimate_range_offset = false;
  spec.slam.slam.init_min_baseline_m = 1.0;
  return spec;
}

/// Resets `sm` at the test circle's start (circle_drive.h) with the robot's radio 100 and `known`
/// beacons given (none: unknown beacons).
void resetOnTheTestCircle(Smoother& sm, const std::vector<KnownBeacon>& known = {}) {
  EstimatorInit init;
  init.initial_pose = Pose2(4.0, 0.0, M_PI / 2);
  init.robot_radio = RadioId(100);
  init.known_beacons = known;
  sm.reset(init);
}

/// 600 frames (60 s) of the test circle as `how` says, the α-model's noise on the odometry, one
/// range (σ `sigma_m`) per frame to `beacons` in turn, through `sm`, then finish().
void driveNoisyCircle(Smoother& sm, const EstimatorSpec& spec, const test::CircleDrive& how, std::uint64_t seed, double sigma_m,
                      const std::vector<KnownBeacon>& beacons) {
  Rng rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  test::driveCircleFrames(600, how, [&](Frame& f, const Pose2& t, int k) {
    const Vec2 s = ArcMotion::incrementSigma(spec.ekf.motion, f.odometry, spec.ekf.motion_floor_m, spec.ekf.motion_floor_rad);
    f.odometry.distance_m += s(0) * unit(rng);
    f.odometry.dtheta_rad += s(1) * unit(rng);
    const KnownBeacon& b = test::beaconOfFrame(beacons, k);
    f.ranges.push_back(test::uwb(f.time_s, b, (b.position - t.translation()).norm() + sigma_m * unit(rng)));
    sm.process(f);
  });
  sm.finish();
}

TEST(Smoother, KeepsTheHeadingDriftOnlyWhereTheDataAskForIt) {
  // The test circle among three unknown beacons, 60 s; the odometry reports 10 mrad/s more turn than
  // the robot made, or none. The drift is kept when its 2·cost gain exceeds ln(n) (BIC, one state).
  const std::vector<KnownBeacon> beacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};
  for (const double drift : {0.01, 0.0}) {
    SCOPED_TRACE(drift);
    const EstimatorSpec spec = circleSmootherSpec(0.05);
    Smoother sm(spec);
    resetOnTheTestCircle(sm);
    test::CircleDrive how;
    how.drift_radps = drift;
    driveNoisyCircle(sm, spec, how, 11, 0.05, beacons);
    const SmootherReport& r = sm.solveReport();
    ASSERT_TRUE(std::isfinite(r.drift_cost_gain));
    EXPECT_NEAR(r.drift_cost_threshold, std::log(600.0 + 600.0), 1e-9);  // 600 ranges, 600 odometry terms
    const auto named = std::find_if(r.calibration.begin(), r.calibration.end(),
                                    [](const auto& c) { return c.first == "heading_drift_radps"; });
    if (drift > 0.0) {
      EXPECT_EQ(r.drift_kept, 1.0);
      EXPECT_GT(r.drift_cost_gain, 10.0 * r.drift_cost_threshold);
      ASSERT_NE(named, r.calibration.end());
      const auto sigma = std::find_if(r.calibration_sigma.begin(), r.calibration_sigma.end(),
                                      [](const auto& c) { return c.first == "heading_drift_radps"; });
      ASSERT_NE(sigma, r.calibration_sigma.end());
      ASSERT_TRUE(std::isfinite(sigma->second));
      EXPECT_NEAR(named->second, drift, 4.0 * sigma->second);  // within 4 of its own σ
    } else {
      EXPECT_EQ(r.drift_kept, 0.0);
      EXPECT_LT(r.drift_cost_gain, r.drift_cost_threshold);
      EXPECT_EQ(named, r.calibration.end()) << "a dropped drift is not reported as a calibration";
    }
  }
}

TEST(Smoother, EstimatesTheDistanceScaleWithGivenBeaconsWhereTheDataAskForIt) {
  // The test circle among three surveyed beacons, 60 s; the odometry reports 1.03 × the distance
  // driven, or the truth. "auto" estimates the distance scale with given beacons and keeps it by the
  // BIC rule (k = 1, n = 1 200 terms): kept near 1/1.03 (within 4 of its own σ), or dropped.
  const std::vector<KnownBeacon> beacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};
  for (const double scale : {1.03, 1.0}) {
    SCOPED_TRACE(scale);
    const EstimatorSpec spec = circleSmootherSpec(0.05);
    Smoother sm(spec);
    resetOnTheTestCircle(sm, beacons);
    test::CircleDrive how;
    how.odometry_scale = scale;
    driveNoisyCircle(sm, spec, how, 13, 0.05, beacons);
    const SmootherReport& r = sm.solveReport();
    auto find = [&](const std::vector<std::pair<std::string, double>>& list) {
      const auto it = std::find_if(list.begin(), list.end(), [](const auto& c) { return c.first == "distance_scale"; });
      return it == list.end() ? std::nan("") : it->second;
    };
    if (scale != 1.0) {
      EXPECT_EQ(r.distance_scale_kept, 1.0);
      EXPECT_GT(r.distance_scale_cost_gain, r.distance_scale_cost_threshold);
      const double k = find(r.calibration), sigma = find(r.calibration_sigma);
      ASSERT_TRUE(std::isfinite(sigma));
      EXPECT_NEAR(k, 1.0 / scale, 4.0 * sigma);
    } else {
      EXPECT_EQ(r.distance_scale_kept, 0.0);
      EXPECT_LT(r.distance_scale_cost_gain, r.distance_scale_cost_threshold);
      EXPECT_TRUE(std::isnan(find(r.calibration))) << "a dropped scale is not reported";
    }
  }
}

TEST(Smoother, DataSnoopingInflatesTheOdometrysGlitches) {
  // The test circle among three surveyed beacons, 60 s; at five frames the odometry reports three
  // times the distance driven (a wheel spin: 0.2 m, some 30 σ of the α-model's step). The w-test
  // (k = 3.29) flags those terms (and, iterated, some neighbours that shared their misfit), and the
  // path is not worse for it. Without glitches the false alarms are Poisson with mean ≈ 600 ·
  // 0.001: at most 3 (P(≥ 4) ≈ 0.3 %). Off, nothing is flagged. (On Plaza1 the same test takes the
  // known-beacon path from 0.224 to 0.196 m, README "Data snooping of the odometry"; on this drive
  // the ranges, every frame, correct a glitch within a second either way.)
  const std::vector<KnownBeacon> beacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};
  const std::vector<int> glitches{90, 200, 310, 420, 530};
  auto runWith = [&](bool glitchy, bool snooping, double spike_sigmas = 0.0) {
    EstimatorSpec spec = circleSmootherSpec(0.1);
    spec.smoother.odometry_snooping = snooping;
    // The snooping alone: a distance scale state (on by default with given beacons) takes up a share
    // of five same-signed glitches on a 60 m drive as a 1.7 % scale (flagged 3, path 0.062 m).
    spec.smoother.estimate_distance_scale = AutoSwitch::kOff;
    // And without the spike check unless asked, which finds these one-frame glitches before any
    // solve (core/odometry_noise.h; then the snooping flags none of them).
    spec.ekf.spike_sigmas = spike_sigmas;
    Smoother sm(spec);
    resetOnTheTestCircle(sm, beacons);
    Rng rng(17);
    std::normal_distribution<double> unit(0.0, 1.0);
    std::vector<Pose2> truth;
    test::driveCircleFrames(600, {}, [&](Frame& f, const Pose2& t, int k) {
      const Vec2 sd = ArcMotion::incrementSigma(spec.ekf.motion, f.odometry, spec.ekf.motion_floor_m, spec.ekf.motion_floor_rad);
      f.odometry.distance_m += sd(0) * unit(rng);
      f.odometry.dtheta_rad += sd(1) * unit(rng);
      if (glitchy && std::find(glitches.begin(), glitches.end(), k) != glitches.end()) f.odometry.distance_m *= 3.0;
      const KnownBeacon& b = test::beaconOfFrame(beacons, k);
      f.ranges.push_back(test::uwb(f.time_s, b, (b.position - t.translation()).norm() + 0.1 * unit(rng)));
      truth.push_back(t);
      sm.process(f);
    });
    const auto revised = sm.finish();
    EXPECT_TRUE(revised.has_value());
    double sum = 0.0;
    std::size_t n = 0;
    for (const RevisedPose& p : *revised) {
      const auto k = static_cast<std::size_t>(std::lround(p.time_s / 0.1));
      if (k < 1 || k > truth.size()) continue;
      sum += (p.pose.translation() - truth[k - 1].translation()).squaredNorm();
      ++n;
    }
    return std::pair{sm.solveReport().odometry_outlier_terms, std::sqrt(sum / static_cast<double>(std::max<std::size_t>(n, 1)))};
  };
  const auto [flagged, with] = runWith(true, true);
  const auto [none, without] = runWith(true, false);
  const auto [clean_flags, clean] = runWith(false, true);
  std::printf("glitches: %d terms flagged, path RMS %.4f m (%.4f m without snooping); clean: %d flagged, %.4f m\n", flagged,
              with, without, clean_flags, clean);
  EXPECT_GE(flagged, 5);
  EXPECT_EQ(none, 0);
  // The spike check alone (no snooping) helps more (0.027 against 0.042 m): each glitch is one
  // frame's speed spike, 0.2 m against the data's spread of a few mm.
  const auto [spike_flags, spiked] = runWith(true, false, 10.0);
  std::printf("glitches, spike check without snooping: %d flagged by snooping, path RMS %.4f m\n", spike_flags, spiked);
  EXPECT_EQ(spike_flags, 0);
  EXPECT_LT(spiked, without);
  EXPECT_LT(with, without);
  EXPECT_LE(clean_flags, 3);
}

// With unknown beacons only the ratio of the odometry distance scale to the range scale is
// observable: both estimated is refused when the estimator is made (batch and fixed-lag), naming
// the keys; either one alone, or both with the beacons given, is accepted.
TEST(Smoother, RefusesBothScalesWithUnknownBeacons) {
  for (const char* name : {"smoother", "smoother-fixed-lag"}) {
    SCOPED_TRACE(name);
    EstimatorSpec spec;
    spec.name = name;
    spec.beacons_known = false;
    spec.smoother.estimate_distance_scale = AutoSwitch::kOn;
    spec.smoother.estimate_range_scale = true;
    try {
      makeEstimator(spec);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("smoother.estimate_distance_scale"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("smoother.estimate_range_scale"), std::string::npos) << e.what();
    }
    spec.beacons_known = true;
    EXPECT_NO_THROW(makeEstimator(spec));
    spec.beacons_known = false;
    spec.smoother.estimate_range_scale = false;
    EXPECT_NO_THROW(makeEstimator(spec));
  }
}

/// The 1-D offset that minimizes Σ ρ(((o − e_i)/σ)²) + (o/σ_o)², by golden-section search on
/// [lo, hi] (a convex cost there for these data).
double minimizeOffset(RobustLoss loss, double a, const std::vector<double>& e, double sigma, double sigma_o, double lo,
                      double hi) {
  auto cost = [&](double o) {
    double J = (o / sigma_o) * (o / sigma_o);
    for (double v : e) J += robustRho(loss, a, ((o - v) / sigma) * ((o - v) / sigma));
    return J;
  };
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - phi * (hi - lo), x2 = lo + phi * (hi - lo);
  for (int it = 0; it < 200; ++it) {
    if (cost(x1) < cost(x2)) {
      hi = x2;
    } else {
      lo = x1;
    }
    x1 = hi - phi * (hi - lo);
    x2 = lo + phi * (hi - lo);
  }
  return 0.5 * (lo + hi);
}

TEST(Smoother, EachRobustLossGivesItsKnownOffset) {
  // Offset only (scale fixed at 1); 40 ranges with noise, 4 of them 3 m long (outliers). The offset
  // minimizes Σ ρ(((o − e_i)/σ)²) + (o/σ_o)² with e_i = h_i − z_i, computed here directly.
  Standing w;
  Rng rng(11);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<double> e;
  for (std::size_t i = 0; i < 40; ++i) {
    const double z = w.trueRange(i) - 0.25 + noise(rng) + (i % 10 == 3 ? 3.0 : 0.0);
    w.z.push_back(z);
    e.push_back(w.trueRange(i) - z);
  }
  EstimatorSpec spec = w.spec();
  spec.smoother.estimate_range_scale = false;
  spec.smoother.select_range_calibration = false;  // the offset state's closed form, kept whatever it saves
  const double sigma = spec.ekf.range_sigma_m, so = spec.smoother.range_offset_sigma_m;
  for (const RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy, RobustLoss::kMixture}) {
    spec.smoother.robust_loss = loss;
    spec.smoother.outlier_weight = 0.05;
    spec.smoother.outlier_range_m = 30.0;
    const double a = loss == RobustLoss::kMixture ? std::sqrt(mixtureCrossover(sigma, 0.05, 30.0))
                                                  : spec.smoother.robust_scale_m / sigma;
    const double expected = minimizeOffset(loss, a, e, sigma, so, -1.0, 1.5);
    const double offset = w.solve(spec).second;
    // Ceres stops when the cost changes by less than 1e-10 of itself (J ≈ 40 here); with the
    // cost's curvature n/σ² = 1000 that leaves |δo| ≲ √(2·4e-9/1000) ≈ 3e-6.
    EXPECT_NEAR(offset, expected, 1e-5) << toString(loss);
    if (loss == RobustLoss::kNone) {
      // The weighted mean, outliers included: pulled 0.3 m towards them.
      const double mean = std::accumulate(e.begin(), e.end(), 0.0) / (e.size() + sigma * sigma / (so * so));
      EXPECT_NEAR(offset, mean, 1e-5);
    } else {
      EXPECT_NEAR(offset, 0.25, 4.0 * sigma / std::sqrt(36.0)) << toString(loss);
    }
  }
}

// ---------------------------------------------------------- marginals against Monte-Carlo ----

struct McRun {
  double pose_nees = 0.0;
  std::vector<double> beacon_nees;
};

/// One noisy drive of the test circle (150 frames, 15 s) among three unknown beacons, smoothed;
/// NEES of the final pose and of each beacon from the smoother's marginals. `sigma_factor` scales
/// the range σ the smoother is told (1: the truth).
McRun smoothOnce(std::uint64_t seed, double sigma_factor) {
  const double sigma = 0.1;
  const std::vector<KnownBeacon> beacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};
  EstimatorSpec spec;
  spec.name = "smoother";
  spec.ekf.range_sigma_m = sigma * sigma_factor;
  spec.smoother.estimate_range_scale = false;
  spec.smoother.estimate_range_offset = false;
  spec.smoother.estimate_heading_drift = false;
  spec.smoother.estimate_range_noise = false;
  spec.smoother.robust_loss = RobustLoss::kNone;
  spec.slam.slam.init_min_baseline_m = 1.0;
  Smoother sm(spec);
  resetOnTheTestCircle(sm);
  Rng rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const Pose2 end = test::driveCircleFrames(150, {}, [&](Frame& f, const Pose2& truth, int k) {
    // The odometry the α-model describes: the true increment plus its noise.
    const Vec2 s = ArcMotion::incrementSigma(spec.ekf.motion, f.odometry, spec.ekf.motion_floor_m, spec.ekf.motion_floor_rad);
    f.odometry.distance_m += s(0) * unit(rng);
    f.odometry.dtheta_rad += s(1) * unit(rng);
    for (int j = 0; j < 3; ++j) {
      const KnownBeacon& b = beacons[static_cast<std::size_t>((k + j) % 3)];
      f.ranges.push_back(test::uwb(f.time_s, b, (b.position - truth.translation()).norm() + sigma * unit(rng)));
    }
    sm.process(f);
  });
  sm.finish();
  const Estimate e = sm.estimate();
  McRun out;
  const Vec3 err(e.pose.x - end.x, e.pose.y - end.y, wrapAngle(e.pose.theta - end.theta));
  out.pose_nees = err.dot(e.pose_cov.ldlt().solve(err));
  for (const BeaconEstimate& b : e.beacons) {
    for (const KnownBeacon& t : beacons) {
      if (t.id == b.id) {
        const Vec2 d = b.mean - t.position;
        out.beacon_nees.push_back(d.dot(b.cov.ldlt().solve(d)));
      }
    }
  }
  EXPECT_EQ(out.beacon_nees.size(), 3u);
  return out;
}

TEST(Smoother, MarginalCovariancesMatchMonteCarloErrors) {
  // Over N independent runs the mean NEES of a d-dimensional error is d when the marginals are right;
  // its standard error is √(2d/N) for χ²_d values (the three beacons of one run are correlated:
  // their mean counts as one sample). Bounds: 4 standard errors. Told a range σ three times too
  // small, the same runs must fail the bound (the test can tell).
  constexpr int kRuns = 40;
  for (const double factor : {1.0, 1.0 / 3.0}) {
    double pose = 0.0, beacon = 0.0;
    for (int r = 0; r < kRuns; ++r) {
      const McRun run = smoothOnce(1000 + static_cast<std::uint64_t>(r), factor);
      pose += run.pose_nees / kRuns;
      beacon += std::accumulate(run.beacon_nees.begin(), run.beacon_nees.end(), 0.0) / (3.0 * kRuns);
    }
    const double pose_bound = 4.0 * std::sqrt(2.0 * 3.0 / kRuns), beacon_bound = 4.0 * std::sqrt(2.0 * 2.0 / kRuns);
    if (factor == 1.0) {
      EXPECT_NEAR(pose, 3.0, pose_bound);
      EXPECT_NEAR(beacon, 2.0, beacon_bound);
    } else {
      EXPECT_GT(beacon, 2.0 + beacon_bound) << "a filter told σ/3 must look inconsistent";
    }
  }
}

TEST(Smoother, OdometryVarianceFactorsAreFittedAgainstGivenBeacons) {
  // Odometry noise drawn with every α tripled (variances × 9), three surveyed beacons. The fitted
  // factors estimate 9 with the configured α's counting as 20 degrees of freedom at 1: the expected
  // value is (9·r + 20)/(r + 20) for redundancy r, and a χ²_r ratio has relative σ √(2/r); bounds 4σ.
  // With the noise as configured the factors stay near 1 by the same rule.
  const std::vector<KnownBeacon> beacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};
  for (const double truth : {9.0, 1.0}) {
    EstimatorSpec spec;
    spec.name = "smoother";
    spec.smoother.estimate_range_noise = false;
    spec.smoother.robust_loss = RobustLoss::kNone;
    spec.smoother.estimate_heading_drift = false;
    spec.smoother.estimate_range_scale = false;
    spec.smoother.estimate_range_offset = false;
    spec.smoother.noise_rounds = 30;
    // Odometry about as precise as the ranges, so both parts carry redundancy to fit from.
    spec.ekf.range_sigma_m = 0.02;
    spec.ekf.motion = {0.1, 0.0, 0.1, 0.05};
    Smoother sm(spec);
    resetOnTheTestCircle(sm, beacons);
    Rng rng(21);
    std::normal_distribution<double> unit(0.0, 1.0);
    test::driveCircleFrames(1500, {}, [&](Frame& f, const Pose2& t, int k) {
      const Vec2 s = ArcMotion::incrementSigma(spec.ekf.motion, f.odometry, spec.ekf.motion_floor_m, spec.ekf.motion_floor_rad);
      f.odometry.distance_m += std::sqrt(truth) * s(0) * unit(rng);
      f.odometry.dtheta_rad += std::sqrt(truth) * s(1) * unit(rng);
      (void)k;
      for (const KnownBeacon& b : beacons)
        f.ranges.push_back(test::uwb(f.time_s, b, (b.position - t.translation()).norm() + 0.02 * unit(rng)));
      sm.process(f);
    });
    sm.finish();
    const SmootherReport& r = sm.solveReport();
    for (const auto& [lambda, red] : {std::pair{r.odometry_lambda_d, r.odometry_redundancy_d},
                                      std::pair{r.odometry_lambda_theta, r.odometry_redundancy_theta}}) {
      ASSERT_TRUE(std::isfinite(red));
      ASSERT_GT(red, 20.0) << "too little redundancy for the test to mean anything";
      const double expected = (truth * red + 20.0) / (red + 20.0);
      EXPECT_NEAR(lambda, expected, 4.0 * std::sqrt(2.0 / red) * expected) << "truth " << truth << ", redundancy " << red;
    }
  }
}

TEST(Smoother, KeyframesGiveOnePosePerFrameAndTheSameSolutionNearly) {
  // Keyframes every 0.5 m compose the frames between them exactly; the revised trajectory still has
  // one pose per frame, at the frames' stamps, and lies within a few σ of the every-frame solution.
  const std::vector<KnownBeacon> beacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};
  auto runWith = [&](double keyframe_m) {
    EstimatorSpec spec;
    spec.name = "smoother";
    spec.smoother.keyframe_distance_m = keyframe_m;
    spec.smoother.estimate_range_noise = false;
    Smoother sm(spec);
    resetOnTheTestCircle(sm, beacons);
    Rng rng(5);
    std::normal_distribution<double> unit(0.0, 1.0);
    test::driveCircleFrames(200, {}, [&](Frame& f, const Pose2& truth, int k) {
      const KnownBeacon& b = test::beaconOfFrame(beacons, k);
      f.ranges.push_back(test::uwb(f.time_s - 0.05, b, (b.position - truth.translation()).norm() + 0.1 * unit(rng)));
      sm.process(f);
    });
    auto revised = sm.finish();
    EXPECT_TRUE(revised);
    if (keyframe_m > 0.0) {
      EXPECT_GE(sm.solveReport().poses, 34);  // 20 m in 0.5 m keyframes (and rounding), plus the start
      EXPECT_LE(sm.solveReport().poses, 42);
    } else {
      EXPECT_EQ(sm.solveReport().poses, 201);
    }
    return *revised;
  };
  const auto every = runWith(0.0), keyed = runWith(0.5);
  ASSERT_EQ(every.size(), 201u);
  ASSERT_EQ(keyed.size(), 201u);
  for (std::size_t i = 0; i < every.size(); ++i) {
    EXPECT_DOUBLE_EQ(every[i].time_s, keyed[i].time_s);
    const double d = (every[i].pose.translation() - keyed[i].pose.translation()).norm();
    const double s = std::sqrt(every[i].pose_cov(0, 0) + every[i].pose_cov(1, 1) + keyed[i].pose_cov(0, 0) + keyed[i].pose_cov(1, 1));
    EXPECT_LT(d, 4.0 * s + 1e-9) << "pose " << i;
  }
}

/// The test circle (600 frames, 60 s) among three unknown beacons, smoothed; the robot is knocked
/// 0.3 m sideways (outwards, without turning) at each frame of `knocks`, which the odometry does not
/// see. Returns the beacons' RMS error in the frame of the start pose, and the fitted slip factor.
std::pair<double, double> smoothKnockedCircle(const std::vector<int>& knocks, double lateral_slip_per_m, bool test_slip = true) {
  const double sigma = 0.05;
  const std::vector<KnownBeacon> beacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};
  EstimatorSpec spec = circleSmootherSpec(sigma);
  spec.smoother.estimate_heading_drift = false;
  spec.smoother.lateral_slip_per_m = lateral_slip_per_m;
  spec.smoother.test_slip = test_slip;
  Smoother sm(spec);
  resetOnTheTestCircle(sm);
  Rng rng(5);
  std::normal_distribution<double> unit(0.0, 1.0);
  Vec2 shift(0.0, 0.0);
  test::driveCircleFrames(600, {}, [&](Frame& f, const Pose2& circle, int k) {
    if (std::find(knocks.begin(), knocks.end(), k) != knocks.end())
      shift += 0.3 * Vec2(std::cos(circle.theta - M_PI / 2), std::sin(circle.theta - M_PI / 2));
    const Vec2 at = circle.translation() + shift;
    const Vec2 s = ArcMotion::incrementSigma(spec.ekf.motion, f.odometry, spec.ekf.motion_floor_m, spec.ekf.motion_floor_rad);
    f.odometry.distance_m += s(0) * unit(rng);
    f.odometry.dtheta_rad += s(1) * unit(rng);
    const KnownBeacon& b = test::beaconOfFrame(beacons, k);
    f.ranges.push_back(test::uwb(f.time_s, b, (b.position - at).norm() + sigma * unit(rng)));
    sm.process(f);
  });
  sm.finish();
  double sum = 0.0;
  int n = 0;
  for (const BeaconEstimate& e : sm.estimate().beacons) {
    for (const KnownBeacon& t : beacons) {
      if (t.id != e.id) continue;
      sum += (e.mean - t.position).squaredNorm();
      ++n;
    }
  }
  EXPECT_EQ(n, 3);
  return {std::sqrt(sum / std::max(n, 1)), sm.solveReport().odometry_lambda_slip};
}

TEST(Smoother, ASidewaysKnockIsASlipNotATurn) {
  // Knocked sideways three times, the first at 2 s, before the map has formed: the α-model can
  // only explain a knock by a turn, which turns the map with it about the start pose; with the
  // slip part (fitted) the knocks are slips. (A knock before the beacons are mapped is not
  // observable at all: the map forms about the knocked pose, an error of its 0.3 m either way.)
  const std::vector<int> knocks{20, 150, 300};
  const auto [with_slip, lambda] = smoothKnockedCircle(knocks, 0.1);
  const auto [without, unused] = smoothKnockedCircle(knocks, 0.0);
  (void)unused;
  std::printf("knocked: beacon RMS %.3f m with the slip part (factor %.3g), %.3f m without\n", with_slip, lambda, without);
  EXPECT_GT(lambda, 1.0) << "the data ask for slip";
  EXPECT_LT(with_slip, 0.5 * without);
  // Not knocked: the data do not ask for more than the nominal slip (by 3σ of the estimate), so the
  // part is dropped (factor 0) and the map is the α-model's.
  const auto [clean_slip, clean_lambda] = smoothKnockedCircle({}, 0.1);
  const auto [clean_plain, unused2] = smoothKnockedCircle({}, 0.0);
  (void)unused2;
  std::printf("not knocked: beacon RMS %.4f m with the slip part (factor %.3g), %.4f m without\n", clean_slip, clean_lambda,
              clean_plain);
  EXPECT_EQ(clean_lambda, 0.0);
  EXPECT_NEAR(clean_slip, clean_plain, 0.1 * clean_plain);
  // A decision already made (smoother.test_slip false, as a profile of `rolab calibrate` states
  // it): the part stays without the test, its factor fitted, below the nominal's where nothing
  // slipped, and it still takes the knocks.
  const auto [kept_clean, kept_clean_lambda] = smoothKnockedCircle({}, 0.1, false);
  const auto [kept_knocked, kept_lambda] = smoothKnockedCircle(knocks, 0.1, false);
  std::printf("slip kept untested: factor %.3g not knocked (RMS %.4f m), %.3g knocked (RMS %.3f m)\n", kept_clean_lambda,
              kept_clean, kept_lambda, kept_knocked);
  EXPECT_GT(kept_clean_lambda, 0.0);
  EXPECT_LT(kept_clean_lambda, 1.0);
  EXPECT_GT(kept_lambda, 1.0);
  EXPECT_LT(kept_knocked, 0.5 * without);
}

}  // namespace
}  // namespace rolab
