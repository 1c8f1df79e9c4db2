#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <vector>

#include "core/rng.h"
#include "estimator/motion_model.h"
#include "tests/estimator/circle_drive.h"
#include "tests/estimator/fixed_model.h"
#include "estimator/ekf_localization.h"
#include "estimator/range_model.h"

namespace rolab {
namespace {

using test::asConfigured;
using test::noBias;

EkfConfig noiselessMotion(double range_sigma) {
  EkfConfig c;
  c.range_sigma_m = range_sigma;
  c.motion = {0.0, 0.0, 0.0, 0.0};
  c.motion_floor_m = 0.0;
  c.motion_floor_rad = 0.0;
  c.gate_probability = 0.99;
  return c;
}

EstimatorInit initAt(const Pose2& p, const Mat3& P, std::vector<KnownBeacon> beacons) {
  EstimatorInit init;
  init.initial_pose = p;
  init.initial_cov = P;
  init.robot_radio = RadioId(100);
  init.known_beacons = std::move(beacons);
  return init;
}

RangeMeasurement rangeTo(std::uint32_t beacon, double r, double t) {
  return {t, RadioId(100), RadioId(beacon), r, SensorKind::kUwb, LinkKind::kRobotToBeacon};
}

TEST(EkfLocalization, SingleRangeUpdateHasTheLinearAnswer) {
  // Beacon straight ahead at (10, 0): H = (-1, 0, 0). Prior var_x = 1, R = 0.25, measured 9.5.
  // Expected: K_x = -1/1.25 = -0.8, x = 0 + (-0.8)(9.5 - 10) = 0.4, var_x = 1 - 0.8 = 0.2.
  EkfLocalization ekf(asConfigured(noiselessMotion(0.5)), noBias(), "ekf-loc");
  ekf.reset(initAt(Pose2(0, 0, 0), Vec3(1.0, 1.0, 0.01).asDiagonal(), {{RadioId(1), Vec2(10, 0)}}));
  Frame f;
  f.time_s = 0.1;
  f.has_odometry = true;
  f.ranges = {rangeTo(1, 9.5, 0.1)};
  const StepResult r = ekf.process(f);
  EXPECT_EQ(r.ranges_used, 1);
  EXPECT_NEAR(ekf.mean()(0), 0.4, 1e-12);
  EXPECT_NEAR(ekf.mean()(1), 0.0, 1e-12);
  EXPECT_NEAR(ekf.covariance()(0, 0), 0.2, 1e-12);
  EXPECT_NEAR(r.nis_sum, 0.25 / 1.25, 1e-12);  // ν²/S
}

TEST(EkfLocalization, StraightLineWithExactDataStaysOnTruth) {
  // 20 steps of 0.5 m along x with exact odometry and exact ranges to three beacons.
  // Expected: the estimate equals the true pose (10, 0, 0) to rounding.
  const std::vector<KnownBeacon> beacons{{RadioId(1), Vec2(0, 5)}, {RadioId(2), Vec2(12, -4)}, {RadioId(3), Vec2(5, 8)}};
  EkfLocalization ekf(asConfigured(noiselessMotion(0.05)), noBias(), "ekf-loc");
  ekf.reset(initAt(Pose2(0, 0, 0), Mat3::Identity() * 1e-4, beacons));
  for (int k = 1; k <= 20; ++k) {
    Frame f;
    f.time_s = 0.1 * k;
    f.has_odometry = true;
    f.odometry = {0.5, 0.0};
    const Pose2 truth(0.5 * k, 0.0, 0.0);
    for (const auto& b : beacons) f.ranges.push_back(rangeTo(b.id.value, RangeModel::range(truth, b.position), f.time_s));
    EXPECT_EQ(ekf.process(f).ranges_used, 3);
  }
  EXPECT_NEAR(ekf.mean()(0), 10.0, 1e-9);
  EXPECT_NEAR(ekf.mean()(1), 0.0, 1e-9);
  EXPECT_NEAR(ekf.mean()(2), 0.0, 1e-9);
}

TEST(EkfLocalization, GateRejectsAFarOutlier) {
  EkfLocalization ekf(asConfigured(noiselessMotion(0.1)), noBias(), "ekf-loc");
  ekf.reset(initAt(Pose2(0, 0, 0), Mat3::Identity() * 0.01, {{RadioId(1), Vec2(10, 0)}}));
  Frame f;
  f.time_s = 0.1;
  f.has_odometry = true;
  f.ranges = {rangeTo(1, 15.0, 0.1)};  // 5 m off; S = 0.01 + 0.01, NIS = 25/0.02 >> χ²₁(0.99) = 6.63
  const StepResult r = ekf.process(f);
  EXPECT_EQ(r.ranges_rejected, 1);
  EXPECT_EQ(r.ranges_used, 0);
  EXPECT_DOUBLE_EQ(ekf.mean()(0), 0.0);
}

Frame splitFrame(double d, double dth, const std::vector<double>& range_times) {
  Frame f;
  f.time_s = 1.0;
  f.has_odometry = true;
  f.odometry = {d, dth};
  for (double t : range_times) f.ranges.push_back(rangeTo(9, 3.0, t));  // beacon 9 is unknown
  return f;
}

/// Two default filters from the same start: `whole` gets the frame (d, dth) as one, `split` the
/// same frame with ranges to an unknown beacon at `range_times`, which split it in time.
struct SplitPair {
  EkfLocalization whole{asConfigured({}), noBias(), "ekf-loc"}, split{asConfigured({}), noBias(), "ekf-loc"};
  int ranges_ignored = 0;  ///< by `split`

  SplitPair(const Pose2& start, double d, double dth, const std::vector<double>& range_times) {
    const auto init = initAt(start, Mat3::Identity() * 0.01, {{RadioId(1), Vec2(10, 0)}});
    whole.reset(init);
    split.reset(init);
    whole.process(splitFrame(d, dth, {}));
    ranges_ignored = split.process(splitFrame(d, dth, range_times)).ranges_ignored;
  }
};

TEST(EkfLocalization, SplittingAFrameAtRangeTimesKeepsMeanAndShareOfNoise) {
  // Ranges to an unknown beacon are ignored but still split the frame in time. Arcs compose, so the
  // mean is unchanged; heading variance adds up the shared-out increment noise (fractions sum to 1).
  const SplitPair p(Pose2(1, 2, 0.3), 1.0, 0.4, {0.2, 0.5, 0.9});
  EXPECT_EQ(p.ranges_ignored, 3);
  EXPECT_LT((p.whole.mean() - p.split.mean()).norm(), 1e-12);
  EXPECT_NEAR(p.whole.covariance()(2, 2), p.split.covariance()(2, 2), 1e-15);
}

TEST(EkfLocalization, SplittingAStraightFrameKeepsAlongTrackVariance) {
  // Driving along +x: the along-track variance only collects the distance noise, which is shared
  // out exactly. (Cross-track variance legitimately differs: heading noise injected early in the
  // frame acts over a longer lever arm, the continuous-time answer the split is closer to.)
  const SplitPair p(Pose2(0, 0, 0), 2.0, 0.0, {0.1, 0.3, 0.35, 0.8});
  EXPECT_LT((p.whole.mean() - p.split.mean()).norm(), 1e-12);
  EXPECT_NEAR(p.whole.covariance()(0, 0), p.split.covariance()(0, 0), 1e-15);
  EXPECT_NEAR(p.whole.covariance()(2, 2), p.split.covariance()(2, 2), 1e-15);
}

TEST(EkfLocalization, CovarianceStaysSymmetricPositiveDefiniteUnderHammering) {
  Rng rng(RngStreams(5).stream("test.ekf.hammer"));
  EkfConfig c;
  c.range_sigma_m = 1e-4;  // very confident ranges stress the update
  c.gate_probability = 1.0;
  const std::vector<KnownBeacon> beacons{{RadioId(1), Vec2(0, 0)}, {RadioId(2), Vec2(1e3, 0)}};
  EkfLocalization ekf(asConfigured(c), noBias(), "ekf-loc");
  ekf.reset(initAt(Pose2(5, 5, 0), Mat3::Identity() * 100.0, beacons));
  for (int k = 1; k <= 2000; ++k) {
    Frame f;
    f.time_s = 0.1 * k;
    f.has_odometry = true;
    f.odometry = {uniform01(rng), gaussian(rng)};
    f.ranges = {rangeTo(1 + (k % 2), 1e3 * uniform01(rng), f.time_s)};
    ekf.process(f);
    const Mat3& P = ekf.covariance();
    ASSERT_LT((P - P.transpose()).norm(), 1e-12 * std::max(1.0, P.norm()));
    ASSERT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(P).eigenvalues().minCoeff(), 0.0) << "step " << k;
  }
}

// smooth_trajectory: a drive of the test circle among three known beacons with odometry noise
// drawn from the α-model, ranges (σ 0.1 m) every frame but in frames [gap_from, gap_to).
struct SmoothedDrive {
  std::vector<Pose2> truth, online;
  std::optional<std::vector<RevisedPose>> revised;
  std::vector<Mat3> online_cov;
};
SmoothedDrive driveSmoothed(int steps, int gap_from, int gap_to, bool ranges, std::uint64_t seed) {
  const std::vector<KnownBeacon> beacons = {{RadioId(1), {0.0, 0.0}}, {RadioId(2), {8.0, 0.0}}, {RadioId(3), {0.0, 8.0}}};
  EkfConfig c = asConfigured(EkfConfig{});
  c.smooth_trajectory = true;
  EkfLocalization ekf(c, noBias(), "ekf-loc");
  ekf.reset(initAt(Pose2(4.0, 0.0, M_PI / 2), Mat3::Identity() * 1e-6, beacons));
  Rng rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  SmoothedDrive out;
  test::driveCircleFrames(steps, {}, [&](Frame& f, const Pose2& truth, int k) {
    const Vec2 s = ArcMotion::incrementSigma(c.motion, f.odometry, c.motion_floor_m, c.motion_floor_rad);
    f.odometry.distance_m += s(0) * unit(rng);
    f.odometry.dtheta_rad += s(1) * unit(rng);
    if (ranges && (k < gap_from || k >= gap_to)) {
      const KnownBeacon& b = test::beaconOfFrame(beacons, k);
      f.ranges.push_back(test::uwb(f.time_s, b, (b.position - truth.translation()).norm() + 0.1 * unit(rng)));
    }
    ekf.process(f);
    out.truth.push_back(truth);
    out.online.push_back(Pose2(ekf.mean()(0), ekf.mean()(1), ekf.mean()(2)));
    out.online_cov.push_back(ekf.covariance());
  });
  out.revised = ekf.finish();
  return out;
}

TEST(EkfLocalization, TheSmoothedTrajectoryWithoutRangesIsTheFilteredOne) {
  // With no update the smoothed state after a prediction is its prior, so every RTS correction
  // is zero: the smoothed poses and covariances are the filtered ones (to rounding).
  const SmoothedDrive d = driveSmoothed(200, 0, 0, false, 3);
  ASSERT_TRUE(d.revised);
  ASSERT_EQ(d.revised->size(), 201u);
  for (std::size_t k = 0; k < 200; ++k) {
    const RevisedPose& p = (*d.revised)[k + 1];
    EXPECT_NEAR(p.pose.x, d.online[k].x, 1e-9) << k;
    EXPECT_NEAR(p.pose.y, d.online[k].y, 1e-9) << k;
    EXPECT_NEAR(wrapAngle(p.pose.theta - d.online[k].theta), 0.0, 1e-9) << k;
    EXPECT_NEAR(p.pose_cov(0, 0), d.online_cov[k](0, 0), 1e-9 * (1.0 + d.online_cov[k](0, 0))) << k;
  }
}

TEST(EkfLocalization, TheSmoothedTrajectoryUsesTheRangesAfterEachPose) {
  // Ranges every frame but in a 20 s outage (frames 200–399). The online estimate through the
  // outage is dead reckoning; the smoothed one is pinned at both ends of it, so its error there is
  // far smaller (0.046 against 0.105 m RMS here; the bound is half), and over the whole drive it is
  // below the online one. The
  // last pose is the filter's own (nothing comes after it).
  const SmoothedDrive d = driveSmoothed(600, 200, 400, true, 5);
  ASSERT_TRUE(d.revised);
  ASSERT_EQ(d.revised->size(), 601u);
  double gap_online = 0.0, gap_smoothed = 0.0, all_online = 0.0, all_smoothed = 0.0;
  for (std::size_t k = 0; k < 600; ++k) {
    const Vec2 t = d.truth[k].translation();
    const double eo = (d.online[k].translation() - t).squaredNorm();
    const double es = ((*d.revised)[k + 1].pose.translation() - t).squaredNorm();
    all_online += eo;
    all_smoothed += es;
    if (k >= 199 && k < 399) {
      gap_online += eo;
      gap_smoothed += es;
    }
    EXPECT_TRUE((*d.revised)[k + 1].pose_cov.allFinite());
    // A smoothed covariance is never larger than the filtered one (more data).
    EXPECT_LE((*d.revised)[k + 1].pose_cov.trace(), d.online_cov[k].trace() * (1.0 + 1e-9)) << k;
  }
  std::printf("outage RMS online %.4f m, smoothed %.4f m; whole drive %.4f / %.4f m\n", std::sqrt(gap_online / 200),
              std::sqrt(gap_smoothed / 200), std::sqrt(all_online / 600), std::sqrt(all_smoothed / 600));
  EXPECT_LT(gap_smoothed, 0.25 * gap_online);  // RMS below half
  EXPECT_LT(all_smoothed, all_online);
  EXPECT_EQ(d.revised->back().pose.x, d.online.back().x);
  EXPECT_EQ(d.revised->back().pose.y, d.online.back().y);
}

TEST(EkfLocalization, NeedsKnownBeacons) {
  EkfLocalization ekf{EkfConfig{}};
  EXPECT_THROW(ekf.reset(initAt(Pose2(), Mat3::Identity(), {})), std::invalid_argument);
}

}  // namespace
}  // namespace rolab
