#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "core/rng.h"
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

TEST(EkfLocalization, NeedsKnownBeacons) {
  EkfLocalization ekf{EkfConfig{}};
  EXPECT_THROW(ekf.reset(initAt(Pose2(), Mat3::Identity(), {})), std::invalid_argument);
}

}  // namespace
}  // namespace rolab
