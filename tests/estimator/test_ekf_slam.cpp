#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "circle_drive.h"
#include "core/chi2.h"
#include "core/rng.h"
#include "estimator/beacon_grid.h"
#include "estimator/ekf_slam.h"
#include "estimator/nis_check.h"
#include "estimator/range_model.h"
#include "estimator/registry.h"

namespace rolab {
namespace {

TEST(BeaconGrid, BeaconSeenFromThreeRobotPositionsHasOnePeakAtTheBeacon) {
  // Exact ranges from (0,0), (4,0), (0,4) to a beacon at (3, 5): three rings meet at one point.
  EkfSlamConfig c;
  c.slam.grid_resolution_m = 0.05;
  c.slam.init_min_ranges = 3;
  c.slam.init_min_baseline_m = 1.0;
  const Vec2 beacon(3.0, 5.0);
  const std::vector<Vec2> robot{{0, 0}, {4, 0}, {0, 4}};
  BeaconGrid grid(c.slam, robot[0], (beacon - robot[0]).norm(), 0.05);
  EXPECT_FALSE(grid.dominantPeak());  // one ring: no peak yet
  grid.addRange(robot[1], (beacon - robot[1]).norm(), 0.05);
  EXPECT_FALSE(grid.dominantPeak());  // two rings: mirror ambiguity (and too few ranges)
  grid.addRange(robot[2], (beacon - robot[2]).norm(), 0.05);
  const auto g = grid.dominantPeak();
  ASSERT_TRUE(g);
  // The peak is within a cell of the beacon; its σ is of the order of the ring thickness.
  EXPECT_LT((g->mean - beacon).norm(), c.slam.grid_resolution_m);
  EXPECT_LT(std::sqrt(g->cov.trace()), 0.2);
}

TEST(BeaconGrid, TwoPositionsLeaveTheMirrorAmbiguity) {
  // Ranges only from points on the x axis: beacons at (2, 3) and (2, -3) explain them equally.
  EkfSlamConfig c;
  c.slam.init_min_ranges = 2;
  c.slam.init_min_baseline_m = 0.0;
  const Vec2 beacon(2.0, 3.0);
  BeaconGrid grid(c.slam, Vec2(0, 0), beacon.norm(), 0.1);
  for (double x : {1.0, 2.0, 3.0, 4.0}) grid.addRange(Vec2(x, 0), (beacon - Vec2(x, 0)).norm(), 0.1);
  EXPECT_FALSE(grid.dominantPeak());
}

// Rings narrower than a cell (σ 0.05 m on the default 0.25 m cells) from exactly known robot
// positions along an L (8 m east, then north, a range every 0.2 m), the beacon entering at the
// first dominant peak: the Gaussian the grid hands over must not claim more than the beacon's
// error shows. Over 200 beacons at random places within a cell the mean NEES (2 DOF, variance 4
// per draw) must not exceed 2 by more than 4 · 2/√200 = 0.57. On the cells alone (before the fine
// moments) it was 8.1 with an RMS error of 0.21 m; now 1.8 and 0.049 m (the lattice's cell
// variance and entry at the first dominant peak make it a little conservative).
TEST(BeaconGrid, ItsGaussianDescribesTheErrorOfRingsNarrowerThanACell) {
  SlamOptions slam;
  const double sigma = 0.05;
  Rng rng(2026);
  const int trials = 200;
  double nees_sum = 0.0;
  for (int k = 0; k < trials; ++k) {
    const Vec2 beacon(-10.0 + 0.25 * uniform01(rng), -7.0 + 0.25 * uniform01(rng));
    std::optional<BeaconGrid> grid;
    std::optional<Gaussian2> g;
    for (int i = 0; i < 400 && !g; i += 2) {
      const Vec2 robot = i < 80 ? Vec2(-8.0 + 0.1 * i, -5.0) : Vec2(0.0, -5.0 + 0.1 * (i - 80));
      const double r = (beacon - robot).norm() + sigma * gaussian(rng);
      if (!grid) {
        grid.emplace(slam, robot, r, sigma);
      } else {
        grid->addRange(robot, r, sigma);
      }
      g = grid->dominantPeak();
    }
    ASSERT_TRUE(g) << "trial " << k;
    const Vec2 e = g->mean - beacon;
    nees_sum += e.dot(g->cov.inverse() * e);
  }
  EXPECT_LT(nees_sum / trials, 2.0 + 4.0 * 2.0 / std::sqrt(static_cast<double>(trials)));
}

EkfConfig quietEkf() {
  EkfConfig c;
  c.range_sigma_m = 0.05;
  c.motion = {0.01, 0.0, 0.01, 0.005};
  return c;
}

/// A robot driving the circle (circle_drive.h) with exact odometry and ranges drawn with σ = 0.05 m
/// to beacons, read as scale · r + offset; with `b2b` also a beacon-to-beacon range every 5 frames.
void driveCircle(EkfSlam& slam, const std::vector<KnownBeacon>& beacons, int steps, double scale = 1.0,
                 double offset = 0.0, bool b2b = false) {
  Rng rng = RngStreams(9).stream("test.slam");
  test::driveCircleFrames(steps, {}, [&](Frame& f, const Pose2& truth, int k) {
    const KnownBeacon& b = test::beaconOfFrame(beacons, k);
    const double r = RangeModel::range(truth, b.position) + 0.05 * gaussian(rng);
    f.ranges.push_back(test::uwb(f.time_s, b, scale * r + offset));
    if (b2b && k % 5 == 0) {
      const auto& a = beacons[static_cast<std::size_t>(k / 5) % beacons.size()];
      const auto& c = beacons[static_cast<std::size_t>(k / 5 + 1) % beacons.size()];
      const double rb = (a.position - c.position).norm() + 0.05 * gaussian(rng);
      f.ranges.push_back({f.time_s, a.id, c.id, scale * rb + offset, SensorKind::kUwb, LinkKind::kBeaconToBeacon});
    }
    slam.process(f);
  });
}

const std::vector<KnownBeacon> kBeacons{{RadioId(1), Vec2(6, 2)}, {RadioId(2), Vec2(-5, 4)}, {RadioId(3), Vec2(1, -6)}};

EstimatorInit startOnCircle() {
  EstimatorInit init;
  init.initial_pose = Pose2(4.0, 0.0, M_PI / 2);
  init.robot_radio = RadioId(100);
  return init;
}

TEST(EkfSlam, MapsUnknownBeaconsOnACircle) {
  EkfSlam slam(quietEkf(), SlamOptions{}, SensorBiasOptions{}, "ekf-slam");
  slam.reset(startOnCircle());
  driveCircle(slam, kBeacons, 600);  // 60 s: 2.4 laps
  for (const auto& b : kBeacons) {
    const int i = slam.beaconIndex(b.id);
    ASSERT_GE(i, 0) << "beacon " << b.id.value << " never initialized";
    const Vec2 err = slam.mean().segment<2>(i) - b.position;
    // Range-only EKF SLAM is known to be overconfident after initialization, so no NEES bound is
    // asserted here; 0.5 m is 10 range σ: a filter that maps the wrong mirror image or diverges is
    // off by metres.
    EXPECT_LT(err.norm(), 0.5) << "beacon " << b.id.value;
  }
}

// The self-check's bound (nis_check.h): over independent windows of 100 consistent innovations
// (ν²/S ~ χ²₁) at most 0.1 % of the windows are flagged, within 4 binomial σ over 20 000 windows;
// with the innovations 9 times their claimed variance (median 4.1 against the bound 0.89; a window
// is missed with probability 1e-7) all are.
TEST(NisCheck, FlagsAWindowOnlyWhenItsMedianIsImprobable) {
  NisCheckOptions o;
  o.act_after_s = 0.0;  // act on the first inconsistent window
  o.inflate = true;     // (a window is emptied only when acted on)
  Rng rng = RngStreams(3).stream("test.nis");
  for (const double variance : {1.0, 9.0}) {
    NisCheck check(o);
    const int windows = 20000;
    int flagged = 0;
    double t = 0.0;
    for (int w = 0; w < windows; ++w) {
      for (int i = 0; i < o.window_ranges; ++i) check.record(t, variance * std::pow(gaussian(rng), 2));
      if (check.check(t, t + 0.1)) ++flagged;
      t += 0.1;
    }
    const double share = static_cast<double>(flagged) / windows;
    if (variance == 1.0) {
      EXPECT_LT(share, 0.001 + 4.0 * std::sqrt(0.001 * 0.999 / windows)) << flagged;
    } else {
      EXPECT_EQ(flagged, windows);
    }
  }
  EXPECT_NEAR(NisCheck::medianBound(100), chi2Quantile(0.5 + 3.09 * 0.05, 1.0), 1e-12);
}

// An odometry slip: at 40 s (the beacons mapped) one frame reports a turn 1.5 rad too large, and
// the filter, sure of its pose, follows the wrong heading. Expected: the self-check finds its
// innovations (taken before the gate) inconsistent from then on (first at or after 40 s), and
// says so in a diagnostic; without the slip it never does (inconsistent_s 0) and the estimate is
// that of the filter without the check, to the bit; with self_check.inflate it also reports a
// recovery after 40 s. (Whether inflating helps is a matter of the run: on this circle it made
// the final error 0.92 m against 0.22 m without; README "Self-check".)
TEST(EkfSlam, SelfCheckFindsAnOdometrySlip) {
  for (const bool inflate : {false, true}) {
    SCOPED_TRACE(inflate ? "inflate" : "report only");
    EkfConfig c = quietEkf();
    c.self_check.inflate = inflate;
    EkfSlam slam(c, SlamOptions{}, SensorBiasOptions{}, "ekf-slam");
    slam.reset(startOnCircle());
    Rng rng = RngStreams(9).stream("test.slam");
    test::driveCircleFrames(900, {}, [&](Frame& f, const Pose2& t, int k) {
      if (k == 400) f.odometry.dtheta_rad += 1.5;
      const KnownBeacon& b = test::beaconOfFrame(kBeacons, k);
      f.ranges.push_back(test::uwb(f.time_s, b, RangeModel::range(t, b.position) + 0.05 * gaussian(rng)));
      slam.process(f);
    });
    const EstimatorReport r = slam.report();
    double inconsistent = std::nan(""), first = std::nan(""), recoveries = std::nan(""), recovery = std::nan("");
    for (const auto& [name, value] : r.details) {
      if (name == "inconsistent_s") inconsistent = value;
      if (name == "inconsistent_first_s") first = value;
      if (name == "recoveries") recoveries = value;
      if (name == "recovery_first_s") recovery = value;
    }
    EXPECT_GE(inconsistent, 1.0);
    EXPECT_GE(first, 40.0);
    ASSERT_FALSE(r.diagnostics.empty());
    EXPECT_NE(r.diagnostics.back().find("innovations exceeded their covariance"), std::string::npos) << r.diagnostics.back();
    if (inflate) {
      EXPECT_GE(recoveries, 1.0);
      EXPECT_GE(recovery, 40.0);
    } else {
      EXPECT_EQ(recoveries, 0.0);
    }
  }

  Eigen::VectorXd mean[2];
  for (const bool on : {true, false}) {
    EkfConfig c = quietEkf();
    c.self_check.enabled = on;
    c.self_check.inflate = on;
    EkfSlam slam(c, SlamOptions{}, SensorBiasOptions{}, "ekf-slam");
    slam.reset(startOnCircle());
    driveCircle(slam, kBeacons, 900);
    mean[on ? 0 : 1] = slam.mean();
    if (on) {
      for (const auto& [name, value] : slam.report().details) {
        if (name == "inconsistent_s") {
          EXPECT_EQ(value, 0.0);
        }
      }
    }
  }
  EXPECT_EQ(mean[0], mean[1]);
}

TEST(EkfSlam, EstimatesAGlobalRangeScale) {
  // Ranges read 5 % long; the filter starts at scale 1 and must learn 1/1.05 = 0.952.
  EkfSlamConfig c;
  c.bias.estimate_range_scale = AutoSwitch::kOn;
  EkfSlam slam(quietEkf(), c.slam, c.bias, "ekf-slam");
  slam.reset(startOnCircle());
  driveCircle(slam, kBeacons, 1500, 1.05);
  const double sigma = std::sqrt(slam.covariance()(3, 3));
  EXPECT_NEAR(slam.calibration().scale, 1.0 / 1.05, std::max(4.0 * sigma, 0.005));
}

// Odometry that reads 10 % long and a wide motion model: by the time the first pass initializes
// its beacons the dead-reckoned pose is off, and its map sits in that offset frame. The second
// pass (the default) has the first pass's map from the start, its placement free, while the pose
// is still known, so its map is anchored to the start: its unaligned beacon error must be smaller.
TEST(EkfSlam, SecondPassAnchorsTheMapToTheStart) {
  EkfConfig e = quietEkf();
  e.motion = {0.1, 0.0, 0.05, 0.01};
  EkfSlamConfig two;
  two.slam.init_min_ranges = 30;
  two.slam.init_min_baseline_m = 6.0;
  EXPECT_EQ(two.slam.passes, 2);
  EkfSlamConfig one = two;
  one.slam.passes = 1;
  EkfSlam a(e, one.slam, one.bias, "ekf-slam"), b(e, two.slam, two.bias, "ekf-slam");
  // The same frames for both.
  a.reset(startOnCircle());
  b.reset(startOnCircle());
  Rng rng = RngStreams(21).stream("test.slam.passes");
  long frames = 0;
  test::driveCircleFrames(900, {.odometry_scale = 1.1}, [&](Frame& f, const Pose2& truth, int k) {
    const KnownBeacon& bc = test::beaconOfFrame(kBeacons, k);
    f.ranges.push_back(test::uwb(f.time_s, bc, RangeModel::range(truth, bc.position) + 0.05 * gaussian(rng)));
    a.process(f);
    b.process(f);
    ++frames;
  });
  EXPECT_FALSE(a.finish().has_value());
  const auto revised = b.finish();
  ASSERT_TRUE(revised.has_value());
  EXPECT_EQ(revised->size(), static_cast<std::size_t>(frames) + 1);
  const auto rms = [](const EkfSlam& s) {
    double sum = 0.0;
    for (const auto& bc : kBeacons) {
      const int i = s.beaconIndex(bc.id);
      EXPECT_GE(i, 0);
      if (i >= 0) sum += (s.mean().segment<2>(i) - bc.position).squaredNorm();
    }
    return std::sqrt(sum / static_cast<double>(kBeacons.size()));
  };
  EXPECT_LT(rms(b), rms(a)) << "first pass " << rms(a) << " m, second " << rms(b) << " m";
  // The second pass's state is the filter's now: its last pose is the revised trajectory's.
  EXPECT_NEAR(revised->back().pose.x, b.mean()(0), 1e-12);
}

// addMapPrior puts the beacons in with the joint covariance it is given (the second pass's map
// prior: the first pass's covariance plus one shift common to all), uncorrelated with the robot.
TEST(EkfSlam, AMapPriorEntersWithItsJointCovariance) {
  EkfSlam slam(quietEkf(), SlamOptions{}, SensorBiasOptions{}, "ekf-slam");
  slam.reset(startOnCircle());
  const std::vector<BeaconId> ids{RadioId(1), RadioId(2)};
  VecX mean(4);
  mean << 6.0, 2.0, -5.0, 4.0;
  MatX cov(4, 4);
  cov << 0.5, 0.1, 0.4, 0.0,  //
      0.1, 0.6, 0.0, 0.4,     //
      0.4, 0.0, 0.7, 0.2,     //
      0.0, 0.4, 0.2, 0.8;
  slam.addMapPrior(ids, mean, cov);
  const int i = slam.beaconIndex(ids[0]), j = slam.beaconIndex(ids[1]);
  ASSERT_GE(i, 3);
  ASSERT_GE(j, 3);
  EXPECT_EQ(slam.mean().segment<2>(i), mean.head<2>());
  EXPECT_EQ(slam.mean().segment<2>(j), mean.tail<2>());
  EXPECT_EQ(MatX(slam.covariance().block<2, 2>(i, j)), MatX(cov.block<2, 2>(0, 2)));
  EXPECT_EQ(MatX(slam.covariance().block<2, 2>(j, i)), MatX(cov.block<2, 2>(2, 0)));
  EXPECT_EQ(MatX(slam.covariance().block<2, 2>(j, j)), MatX(cov.block<2, 2>(2, 2)));
  EXPECT_EQ(MatX(slam.covariance().block<3, 2>(0, i)), MatX::Zero(3, 2));
  EXPECT_THROW(slam.addMapPrior({RadioId(1)}, mean.head<2>(), cov.topLeftCorner<2, 2>()), std::invalid_argument);
}

// With every beacon given there is no map to place again: the second pass is not run.
TEST(EkfSlam, NoSecondPassWhenEveryBeaconWasGiven) {
  EkfSlamConfig c;
  ASSERT_EQ(c.slam.passes, 2);
  EkfSlam slam(quietEkf(), c.slam, c.bias, "ekf-slam");
  EstimatorInit init = startOnCircle();
  init.known_beacons = kBeacons;
  slam.reset(init);
  driveCircle(slam, kBeacons, 100);
  EXPECT_FALSE(slam.finish().has_value());
}

// A gyro that drifts 0.02 rad/s: the reported turn is the true one plus 0.02·Δt. The robot drives
// the circle and stands still for 10 s every 20 s; the stops measure the drift directly, so the
// estimate must land within 4σ of it (σ the filter's own), and the path must stay on the circle.
TEST(EkfSlam, EstimatesAHeadingDriftFromStandstills) {
  constexpr double kDrift = 0.02;  // [rad/s]
  EkfSlamConfig c;
  c.bias.estimate_heading_drift = AutoSwitch::kOn;
  EkfConfig e = quietEkf();
  EkfSlam slam(e, c.slam, c.bias, "ekf-slam");
  slam.reset(startOnCircle());
  Rng rng = RngStreams(31).stream("test.slam.drift");
  const Pose2 truth =
      test::driveCircleFrames(1500, {.drift_radps = kDrift, .stops = true}, [&](Frame& f, const Pose2& now, int k) {
        const KnownBeacon& b = test::beaconOfFrame(kBeacons, k);
        f.ranges.push_back(test::uwb(f.time_s, b, RangeModel::range(now, b.position) + 0.05 * gaussian(rng)));
        slam.process(f);
      });
  const int d = slam.headingDriftIndex();
  ASSERT_GE(d, 0);
  const double sigma = std::sqrt(slam.covariance()(d, d));
  EXPECT_NEAR(slam.headingDrift(), kDrift, 4.0 * sigma);
  EXPECT_LT(sigma, 0.25 * kDrift);  // and it is actually resolved, not just inside a wide prior
  EXPECT_LT(std::abs(wrapAngle(slam.mean()(2) - truth.theta)), 0.05);
}

TEST(EkfSlam, AKnownHeadingDriftIsTakenOffEveryTurnBeforeTheFilter) {
  // motion.heading_drift_radps = b (what a profile of `rolab calibrate` writes): the drive's
  // odometry reports b more turn rate than the robot made, and the filter built with the key runs
  // as the plain filter on the undrifted drive, to rounding; built without it, it drifts off.
  constexpr double kDrift = 0.02;  // [rad/s]: 1.2 rad over the 60 s
  EstimatorSpec spec;
  spec.name = "ekf-slam";
  spec.ekf = quietEkf();
  spec.slam.bias.self_calibrate = AutoSwitch::kOff;
  auto drive = [&](Estimator& e, double drift) {
    e.reset(startOnCircle());
    Rng rng = RngStreams(9).stream("test.slam");
    std::vector<Pose2> poses;
    test::driveCircleFrames(600, {1.0, drift, false}, [&](Frame& f, const Pose2& truth, int k) {
      const KnownBeacon& b = test::beaconOfFrame(kBeacons, k);
      f.ranges.push_back(test::uwb(f.time_s, b, RangeModel::range(truth, b.position) + 0.05 * gaussian(rng)));
      e.process(f);
      poses.push_back(e.estimate().pose);
    });
    return poses;
  };
  const auto plain = drive(*makeEstimator(spec), 0.0);
  const auto uncorrected = drive(*makeEstimator(spec), kDrift);
  EstimatorSpec corrected_spec = spec;
  corrected_spec.ekf.heading_drift_radps = kDrift;
  const auto corrected = drive(*makeEstimator(corrected_spec), kDrift);
  ASSERT_EQ(plain.size(), corrected.size());
  double worst = 0.0, worst_uncorrected = 0.0;
  for (std::size_t k = 0; k < plain.size(); ++k) {
    worst = std::max(worst, (corrected[k].translation() - plain[k].translation()).norm());
    worst_uncorrected = std::max(worst_uncorrected, (uncorrected[k].translation() - plain[k].translation()).norm());
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(worst_uncorrected, 0.1);
}

TEST(EkfSlam, CovarianceStaysSymmetricPositiveDefinite) {
  EkfSlamConfig c;
  c.bias.estimate_range_scale = c.bias.estimate_range_offset = c.bias.estimate_heading_drift = AutoSwitch::kOn;
  EkfConfig e = quietEkf();
  e.range_sigma_m = 1e-3;
  e.gate_probability = 1.0;
  EkfSlam slam(e, c.slam, c.bias, "ekf-slam-b2b");
  slam.reset(startOnCircle());
  driveCircle(slam, kBeacons, 1200, 1.0, 0.0, true);
  const MatX& P = slam.covariance();
  EXPECT_EQ(P.rows(), 3 + 2 + 1 + 2 * 3);
  EXPECT_LT((P - P.transpose()).norm(), 1e-12 * P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatX>(P).eigenvalues().minCoeff(), 0.0);
}

}  // namespace
}  // namespace rolab
