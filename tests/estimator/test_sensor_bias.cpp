// Online sensor biases (estimator/sensor_bias.h) in ekf-loc and ekf-slam: per-beacon and
// per-sensor range calibration pairs, the heading-rate drift in ekf-loc, and the no-odometry
// process noise that must not depend on how ranges split a frame.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <functional>

#include "circle_drive.h"
#include "core/rng.h"
#include "tests/estimator/fixed_model.h"
#include "estimator/ekf_localization.h"
#include "estimator/ekf_slam.h"
#include "estimator/range_model.h"

namespace rolab {
namespace {

const std::vector<KnownBeacon> kBeacons{
    {RadioId(1), Vec2(6, 2)}, {RadioId(2), Vec2(-5, 4)}, {RadioId(3), Vec2(1, -6)}, {RadioId(4), Vec2(-3, -5)}};
constexpr double kSigma = 0.05;  // [m] range noise

using test::asConfigured;
using test::noBias;

EkfConfig quietEkf() {
  EkfConfig c;
  c.range_sigma_m = kSigma;
  c.motion = {0.01, 0.0, 0.01, 0.005};
  return asConfigured(c);
}

EstimatorInit startOnCircle() {
  EstimatorInit init;
  init.initial_pose = Pose2(4.0, 0.0, M_PI / 2);
  init.initial_cov = Mat3::Identity() * 1e-6;
  init.robot_radio = RadioId(100);
  init.known_beacons = kBeacons;
  return init;
}

/// The measured range the test's sensors report for true range r to beacon b.
using Distort = std::function<RangeMeasurement(double t, const KnownBeacon& b, double r, int k)>;

/// Drives the circle (circle_drive.h) with exact odometry plus `drift_radps` on the reported turn,
/// standing still 10 s of every 30 s when `stops`; one range per frame, σ = kSigma, distorted by
/// `distort`. Returns the true final pose.
Pose2 drive(Estimator& est, int steps, const Distort& distort, double drift_radps = 0.0, bool stops = false) {
  Rng rng = RngStreams(47).stream("test.sensor_bias");
  return test::driveCircleFrames(steps, {.drift_radps = drift_radps, .stops = stops},
                                 [&](Frame& f, const Pose2& truth, int k) {
                                   const KnownBeacon& b = test::beaconOfFrame(kBeacons, k);
                                   const double r = RangeModel::range(truth, b.position) + kSigma * gaussian(rng);
                                   f.ranges.push_back(distort(f.time_s, b, r, k));
                                   est.process(f);
                                 });
}

CalibrationKey beaconKey(std::uint32_t id) { return CalibrationKey::ofBeacon(BeaconId(id)); }

using test::uwb;

// Each beacon's radio reads long or short by its own amount (antenna delays): z = r + δ_b, so the
// offset that corrects it is o_b = −δ_b. One pair per beacon must find every o_b within 4σ of the
// filter's own σ (and resolve it: σ well below the spread of the δ_b); one global pair cannot, and
// localizes worse.
TEST(SensorBias, EkfLocFindsOneRangeOffsetPerBeacon) {
  const std::map<std::uint32_t, double> delta{{1, 0.3}, {2, -0.2}, {3, 0.0}, {4, 0.5}};
  const Distort distort = [&](double t, const KnownBeacon& b, double r, int) { return uwb(t, b, r + delta.at(b.id.value)); };
  SensorBiasOptions bias = noBias();
  bias.estimate_range_offset = AutoSwitch::kOn;
  bias.range_calibration_per = RangeCalibrationScope::kBeacon;
  EkfLocalization per_beacon(quietEkf(), bias, "ekf-loc");
  per_beacon.reset(startOnCircle());
  const Pose2 truth = drive(per_beacon, 1200, distort);
  const auto cal = per_beacon.calibrations();
  ASSERT_EQ(cal.size(), 4u);
  for (const auto& [id, d] : delta) {
    const CalibrationKey key = beaconKey(id);
    ASSERT_TRUE(cal.contains(key)) << "beacon " << id;
    EXPECT_DOUBLE_EQ(cal.at(key).scale, 1.0);  // not estimated: fixed
  }
  // σ of each offset state: the states after the pose, in order of first range (beacons 2, 3, 4, 1).
  const MatX& P = per_beacon.stateCovariance();
  ASSERT_EQ(P.rows(), 3 + 4);
  const std::uint32_t order[] = {2, 3, 4, 1};
  for (int i = 0; i < 4; ++i) {
    const double sigma = std::sqrt(P(3 + i, 3 + i));
    const CalibrationKey key = beaconKey(order[i]);
    EXPECT_NEAR(cal.at(key).offset_m, -delta.at(order[i]), 4.0 * sigma) << "beacon " << order[i];
    EXPECT_LT(sigma, 0.05) << "beacon " << order[i];
  }
  const double err_per_beacon = (per_beacon.mean().head<2>() - Vec2(truth.x, truth.y)).norm();

  bias.range_calibration_per = RangeCalibrationScope::kGlobal;
  EkfLocalization global(quietEkf(), bias, "ekf-loc");
  global.reset(startOnCircle());
  drive(global, 1200, distort);
  ASSERT_EQ(global.calibrations().size(), 1u);
  const double err_global = (global.mean().head<2>() - Vec2(truth.x, truth.y)).norm();
  EXPECT_LT(err_per_beacon, err_global);
  // The per-beacon filter's final position is within 4σ of the truth (σ its own, per axis).
  const Mat3 Pp = per_beacon.covariance();
  EXPECT_NEAR(per_beacon.mean()(0), truth.x, 4.0 * std::sqrt(Pp(0, 0)));
  EXPECT_NEAR(per_beacon.mean()(1), truth.y, 4.0 * std::sqrt(Pp(1, 1)));
}

// UWB reads 5 % long and sonar 3 % short: z = r / s with s the scale that corrects it. One pair
// per sensor kind finds both within 4σ.
TEST(SensorBias, EkfLocFindsOneRangeScalePerSensorKind) {
  const Distort distort = [](double t, const KnownBeacon& b, double r, int k) {
    RangeMeasurement z = uwb(t, b, r / 1.05);
    if (k % 2 == 0) {
      z.sensor = SensorKind::kSonar;
      z.range_m = r / 0.97;
    }
    return z;
  };
  SensorBiasOptions bias = noBias();
  bias.estimate_range_scale = AutoSwitch::kOn;
  bias.range_calibration_per = RangeCalibrationScope::kSensor;
  EkfLocalization ekf(quietEkf(), bias, "ekf-loc");
  ekf.reset(startOnCircle());
  drive(ekf, 1200, distort);
  const auto cal = ekf.calibrations();
  ASSERT_EQ(cal.size(), 2u);
  const MatX& P = ekf.stateCovariance();
  ASSERT_EQ(P.rows(), 5);
  // First range is k = 1 (odd: UWB), then sonar.
  const double s_uwb = std::sqrt(P(3, 3)), s_sonar = std::sqrt(P(4, 4));
  EXPECT_NEAR(cal.at(CalibrationKey::ofSensor(SensorKind::kUwb)).scale, 1.05, 4.0 * s_uwb);
  EXPECT_NEAR(cal.at(CalibrationKey::ofSensor(SensorKind::kSonar)).scale, 0.97, 4.0 * s_sonar);
  EXPECT_LT(s_uwb, 0.005);
  EXPECT_LT(s_sonar, 0.005);
}

// The gyro drifts 0.02 rad/s; the robot stands still 10 s of every 30 s. ekf-loc (known beacons)
// must find the drift within 4σ and resolve it, as ekf-slam does.
TEST(SensorBias, EkfLocEstimatesAHeadingDriftFromStandstills) {
  constexpr double kDrift = 0.02;
  SensorBiasOptions bias = noBias();
  bias.estimate_heading_drift = AutoSwitch::kOn;
  EkfLocalization ekf(quietEkf(), bias, "ekf-loc");
  ekf.reset(startOnCircle());
  const Pose2 truth =
      drive(ekf, 1500, [](double t, const KnownBeacon& b, double r, int) { return uwb(t, b, r); }, kDrift, true);
  const MatX& P = ekf.stateCovariance();
  ASSERT_EQ(P.rows(), 4);
  const double sigma = std::sqrt(P(3, 3));
  EXPECT_NEAR(ekf.headingDrift(), kDrift, 4.0 * sigma);
  EXPECT_LT(sigma, 0.25 * kDrift);
  EXPECT_LT(std::abs(wrapAngle(ekf.mean()(2) - truth.theta)), 0.05);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatX>(P).eigenvalues().minCoeff(), 0.0);
}

// Without the drift state the same data leaves a heading error that grows with time; the drift
// state is what removes it (the comparison shows the test above is not passing by luck).
TEST(SensorBias, WithoutTheDriftStateTheHeadingIsWorse) {
  constexpr double kDrift = 0.02;
  const Distort exact = [](double t, const KnownBeacon& b, double r, int) { return uwb(t, b, r); };
  EkfSlamConfig on;
  on.bias = noBias();
  on.bias.estimate_heading_drift = AutoSwitch::kOn;
  EkfLocalization with(quietEkf(), on.bias, "ekf-loc"), without(quietEkf(), noBias(), "ekf-loc");
  with.reset(startOnCircle());
  without.reset(startOnCircle());
  const Pose2 truth = drive(with, 1500, exact, kDrift, true);
  drive(without, 1500, exact, kDrift, true);
  EXPECT_LT(std::abs(wrapAngle(with.mean()(2) - truth.theta)), std::abs(wrapAngle(without.mean()(2) - truth.theta)));
}

// ekf-slam takes the same per-beacon pairs (here with surveyed beacons, so the offsets are
// observable as in ekf-loc): they enter the state at each beacon's first range.
TEST(SensorBias, EkfSlamTakesPerBeaconPairs) {
  const std::map<std::uint32_t, double> delta{{1, 0.3}, {2, -0.2}, {3, 0.0}, {4, 0.5}};
  EkfSlamConfig c;
  c.bias.estimate_range_offset = AutoSwitch::kOn;
  c.bias.range_calibration_per = RangeCalibrationScope::kBeacon;
  EkfSlam slam(quietEkf(), c.slam, c.bias, "ekf-slam");
  slam.reset(startOnCircle());
  EXPECT_EQ(slam.covariance().rows(), 3 + 2 * 4);  // pose + surveyed beacons, no pair yet
  drive(slam, 1200, [&](double t, const KnownBeacon& b, double r, int) { return uwb(t, b, r + delta.at(b.id.value)); });
  EXPECT_EQ(slam.covariance().rows(), 3 + 2 * 4 + 4);
  const auto cal = slam.calibrations();
  const MatX& P = slam.covariance();
  const std::uint32_t order[] = {2, 3, 4, 1};
  for (int i = 0; i < 4; ++i) {
    const int idx = 3 + 8 + i;
    const CalibrationKey key = beaconKey(order[i]);
    EXPECT_NEAR(cal.at(key).offset_m, -delta.at(order[i]), 4.0 * std::sqrt(P(idx, idx))) << "beacon " << order[i];
  }
  // Beacon-to-beacon ranges have no robot end: they keep the fixed calibration.
  EXPECT_DOUBLE_EQ(slam.calibration().offset_m, 0.0);
}

// A frame without odometry adds (σ·Δt)² of position variance however its ranges split it: the same
// frame with three ranges to a beacon nobody knows (ignored) must leave the same covariance as
// the frame without them.
TEST(SensorBias, NoOdometryNoiseDoesNotDependOnHowRangesSplitTheFrame) {
  EkfConfig e = quietEkf();
  e.no_odometry_sigma_mps = 0.5;
  const auto run = [&](Estimator& est, bool with_ranges) {
    est.reset(startOnCircle());
    Frame f;
    f.time_s = 1.0;
    if (with_ranges) {
      for (double t : {0.2, 0.5, 0.9}) f.ranges.push_back(uwb(t, {RadioId(77), Vec2(0, 0)}, 3.0));
    }
    est.process(f);
    return est.estimate().pose_cov;
  };
  EkfLocalization a(e, noBias(), "ekf-loc"), b(e, noBias(), "ekf-loc");
  const Mat3 split = run(a, true), whole = run(b, false);
  EXPECT_NEAR(whole(0, 0), 1e-6 + 0.25, 1e-12);  // (0.5 m/s · 1 s)² on the prior
  EXPECT_NEAR(split(0, 0), whole(0, 0), 1e-12);
  EXPECT_NEAR(split(2, 2), whole(2, 2), 1e-12);
  EkfSlamConfig c;
  c.slam.init_min_ranges = 100;  // the unknown beacon stays in its grid
  EkfSlam s1(e, c.slam, c.bias, "ekf-slam"), s2(e, c.slam, c.bias, "ekf-slam");
  const Mat3 slam_split = run(s1, true), slam_whole = run(s2, false);
  EXPECT_NEAR(slam_split(0, 0), slam_whole(0, 0), 1e-12);
  EXPECT_NEAR(slam_whole(0, 0), whole(0, 0), 1e-12);
}

}  // namespace
}  // namespace rolab
