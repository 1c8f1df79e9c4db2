// The two Djugash methods beyond SLAM1/SLAM2: the improved map (offline optimization, then
// localization) and virtual nodes (MDS with the robot's corners). Synthetic frames with exact
// odometry, so the only errors are the ranges' (σ = 0.05 m).
#include <gtest/gtest.h>

#include <cmath>

#include "core/align2d.h"
#include "core/rng.h"
#include "estimator/ekf_improved_map.h"
#include "estimator/ekf_mds.h"
#include "estimator/ekf_slam.h"
#include "estimator/range_model.h"

namespace rolab {
namespace {

constexpr double kSigma = 0.05;  // [m] range noise
constexpr double kDt = 0.1;      // [s]
const RadioId kRobot(100);

const std::vector<KnownBeacon> kBeacons{{RadioId(1), Vec2(-3, -3)}, {RadioId(2), Vec2(12, -2)}, {RadioId(3), Vec2(13, 11)},
                                        {RadioId(4), Vec2(-2, 12)}, {RadioId(5), Vec2(5, 4)}};

/// Two laps of the 10 m square (0,0)-(10,0)-(10,10)-(0,10) at 0.5 m/s, counter-clockwise, with a
/// 2 s stop at every corner during which the robot turns 90° in place. A range every frame to
/// the beacons in turn (σ robot_sigma); a beacon-to-beacon range (σ kSigma) every 5 frames (pairs
/// in turn) when `b2b`.
std::vector<Frame> squareFrames(bool b2b, std::uint64_t seed, double robot_sigma = kSigma) {
  Rng rng = RngStreams(seed).stream("test.square");
  std::vector<Frame> frames;
  Pose2 truth(0, 0, 0);
  double t = 0.0;
  int k = 0;
  const auto emit = [&](const Odometry& u) {
    t += kDt;
    ++k;
    Frame f;
    f.time_s = t;
    f.has_odometry = true;
    f.odometry = u;
    truth = Pose2(truth.x + u.distance_m * std::cos(truth.theta + 0.5 * u.dtheta_rad),
                  truth.y + u.distance_m * std::sin(truth.theta + 0.5 * u.dtheta_rad), truth.theta + u.dtheta_rad);
    const KnownBeacon& b = kBeacons[static_cast<std::size_t>(k) % kBeacons.size()];
    f.ranges.push_back({t, kRobot, b.id, RangeModel::range(truth, b.position) + robot_sigma * gaussian(rng), SensorKind::kUwb,
                        LinkKind::kRobotToBeacon});
    if (b2b && k % 5 == 0) {
      const std::size_t i = static_cast<std::size_t>(k / 5) % kBeacons.size();
      const std::size_t j = (i + 1 + static_cast<std::size_t>(k / 25) % (kBeacons.size() - 1)) % kBeacons.size();
      if (i != j) {
        f.ranges.push_back({t, kBeacons[i].id, kBeacons[j].id,
                            (kBeacons[i].position - kBeacons[j].position).norm() + kSigma * gaussian(rng), SensorKind::kUwb,
                            LinkKind::kBeaconToBeacon});
      }
    }
    frames.push_back(f);
  };
  for (int lap = 0; lap < 2; ++lap) {
    for (int side = 0; side < 4; ++side) {
      for (int s = 0; s < 200; ++s) emit({0.5 * kDt, 0.0});                    // 10 m straight
      for (int s = 0; s < 20; ++s) emit({0.0, (M_PI / 2) / 20.0});             // 2 s stop, turning
    }
  }
  return frames;
}

EkfConfig config() {
  EkfConfig c;
  c.range_sigma_m = kSigma;
  c.motion = {0.01, 0.0, 0.01, 0.002};
  c.gate_probability = 0.999;
  return c;
}

EstimatorInit start() {
  EstimatorInit init;
  init.initial_pose = Pose2(0, 0, 0);
  init.robot_radio = kRobot;
  return init;
}

/// Every frame through `mds` from start(), then finish(): the revised trajectory, if any.
std::optional<std::vector<RevisedPose>> runAll(EkfMds& mds, const std::vector<Frame>& frames) {
  mds.reset(start());
  for (const Frame& f : frames) mds.process(f);
  return mds.finish();
}

double beaconError(const Estimate& e, const KnownBeacon& b) {
  for (const BeaconEstimate& m : e.beacons) {
    if (m.id == b.id) return (m.mean - b.position).norm();
  }
  return INFINITY;
}

TEST(EkfMds, CornersBecomeVirtualNodesAndMdsPlacesEveryBeacon) {
  const std::vector<Frame> frames = squareFrames(/*b2b=*/true, 1);
  EkfMds mds(config(), SlamOptions{}, SensorBiasOptions{}, MdsOptions{});
  const auto revised = runAll(mds, frames);
  ASSERT_TRUE(revised.has_value());
  EXPECT_EQ(revised->size(), frames.size() + 1);
  const auto& init = mds.initialization();
  ASSERT_TRUE(init.done) << init.message;
  EXPECT_EQ(init.localized_beacons, 5);
  // The corners are exact (exact odometry): the fit of the MDS corners onto them is as good as
  // the ranges, a few σ at most.
  EXPECT_LT(init.fit_rms_m, 4 * kSigma);
  // Three corners are the minimum; the first lap has four.
  EXPECT_GE(init.corners, 3);
  EXPECT_LT(init.time_s, frames[frames.size() / 2].time_s);
  // Hundreds of ranges per beacon after initialization: the map is good to well under 4σ.
  const Estimate e = mds.estimate();
  for (const KnownBeacon& b : kBeacons) EXPECT_LT(beaconError(e, b), 4 * kSigma) << "beacon " << b.id.value;
  // The revised trajectory starts at the start and ends where the EKF ends.
  EXPECT_EQ((*revised)[0].pose.x, 0.0);
  EXPECT_NEAR((*revised).back().pose.x, e.pose.x, 1e-12);
}

TEST(EkfMds, WithoutStopsItFallsBackToGridInitialization) {
  std::vector<Frame> frames = squareFrames(/*b2b=*/true, 2);
  for (Frame& f : frames) {
    if (f.odometry.distance_m == 0.0) f.odometry.distance_m = 0.05;  // never standing still
  }
  EkfMds mds(config(), SlamOptions{}, SensorBiasOptions{}, MdsOptions{});
  const auto revised = runAll(mds, frames);
  ASSERT_TRUE(revised.has_value());
  EXPECT_EQ(revised->size(), frames.size() + 1);
  EXPECT_FALSE(mds.initialization().done);
  EXPECT_EQ(mds.initialization().corners, 0);
}

TEST(EkfImprovedMap, BeaconToBeaconRangesImproveTheSlamMap) {
  // The improved map starts from SLAM1's map of the same frames (map_prior_b2b = false) and adds
  // the beacon-to-beacon ranges. With robot ranges 10× noisier than the beacon-to-beacon ones
  // (0.5 m against 0.05 m) the latter carry the map's shape: the improved map must be closer to
  // the truth than SLAM1's.
  constexpr double kRobotSigma = 0.5;
  std::vector<Frame> frames = squareFrames(/*b2b=*/true, 3, kRobotSigma);
  EkfSlamConfig slam;
  slam.slam.b2b_sigma_m = kSigma;
  EkfConfig ekf = config();
  ekf.range_sigma_m = kRobotSigma;
  EkfImprovedMap improved(ekf, slam.slam, slam.bias, slam.improved_map);
  EkfSlam slam1(ekf, slam.slam, slam.bias, "ekf-slam");
  improved.reset(start());
  slam1.reset(start());
  for (const Frame& f : frames) {
    improved.process(f);
    slam1.process(f);
  }
  const auto revised = improved.finish();
  ASSERT_TRUE(revised.has_value());
  EXPECT_EQ(revised->size(), frames.size() + 1);
  ASSERT_TRUE(improved.optimization().ok) << improved.optimization().message;
  EXPECT_GT(improved.optimization().used_ranges, 100);
  EXPECT_LE(improved.optimization().final_cost, improved.optimization().initial_cost);
  const Estimate a = improved.estimate(), b = slam1.estimate();
  ASSERT_EQ(a.beacons.size(), kBeacons.size());
  ASSERT_EQ(b.beacons.size(), kBeacons.size());
  // Shape error: RMS after the best rigid fit onto the truth (the map frame itself is SLAM's and
  // the same in both; beacon-to-beacon ranges cannot move it).
  const auto shapeRms = [](const Estimate& e) {
    MatX src(kBeacons.size(), 2), dst(kBeacons.size(), 2);
    for (std::size_t i = 0; i < kBeacons.size(); ++i) {
      for (const BeaconEstimate& m : e.beacons) {
        if (m.id == kBeacons[i].id) src.row(static_cast<Eigen::Index>(i)) = m.mean.transpose();
      }
      dst.row(static_cast<Eigen::Index>(i)) = kBeacons[i].position.transpose();
    }
    return fitRigid2d(src, dst, /*allow_reflection=*/false).rms_m;
  };
  EXPECT_LT(shapeRms(a), shapeRms(b));
  // A clear margin, not a hair: the beacon-to-beacon ranges are 100× the information per range.
  EXPECT_LT(shapeRms(a), 0.5 * shapeRms(b));
  // Localization on the improved map ends near the truth (the square's start corner, after two
  // laps): within 2 robot-range σ.
  EXPECT_LT(std::hypot(a.pose.x, a.pose.y), 2 * kRobotSigma);
}

}  // namespace
}  // namespace rolab
