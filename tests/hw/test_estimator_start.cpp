// Where an estimator starts on a dataset (hw/estimator_start.h): the rules `rolab replay` and
// `rolab live` share.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "hw/estimator_start.h"

namespace rolab::hw {
namespace {

TEST(EstimatorStart, FullTruthGivesItsFirstPoseAndTime) {
  Dataset ds;
  ds.gt = {{2.0, 1.0, -1.0, 0.5, true}, {2.1, 1.1, -1.0, 0.5, true}};
  ds.dr = {{1.0, 0.0, 0.0}, {3.0, 0.0, 0.0}};
  EstimatorInit init;
  EXPECT_TRUE(startOnDataset(init, ds, {}).empty());
  EXPECT_DOUBLE_EQ(init.time_s, 2.0);
  EXPECT_DOUBLE_EQ(init.initial_pose.x, 1.0);
  EXPECT_DOUBLE_EQ(init.initial_pose.y, -1.0);
  EXPECT_DOUBLE_EQ(init.initial_pose.theta, 0.5);
}

// Truth from another time (a wrong file, a clock offset) once gave the start pose and time of a
// run it does not belong to; it is not used for the start, and the note says why.
TEST(EstimatorStart, TruthThatDoesNotOverlapTheOdometryIsNotTheStart) {
  Dataset ds;
  ds.gt = {{100.0, 1.0, -1.0, 0.5, true}, {101.0, 1.1, -1.0, 0.5, true}};
  ds.dr = {{1.0, 0.0, 0.0}, {3.0, 0.1, 0.0}};
  EstimatorInit init;
  const std::vector<std::string> notes = startOnDataset(init, ds, {});
  EXPECT_DOUBLE_EQ(init.time_s, 1.0);
  EXPECT_DOUBLE_EQ(init.initial_pose.x, 0.0);
  EXPECT_DOUBLE_EQ(init.initial_pose.theta, 0.0);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_EQ(notes[0],
            "the ground truth (100.000 to 101.000 s) does not overlap the odometry (1.000 to 3.000 s) in time: the "
            "estimator starts as without truth, and the path metrics are null");
}

TEST(EstimatorStart, PositionOnlyTruthTakesTheHeadingOfTheFirstThirtyCentimetres) {
  Dataset ds;
  // 0.2 m along +x (not enough), then to (0, 0.4): the first point beyond 0.3 m fixes the heading.
  ds.gt = {{0.0, 0.0, 0.0, 0.0, false}, {0.1, 0.2, 0.0, 0.0, false}, {0.2, 0.0, 0.4, 0.0, false},
           {0.3, 5.0, 0.0, 0.0, false}};
  EstimatorInit init;
  startOnDataset(init, ds, {});
  EXPECT_NEAR(init.initial_pose.theta, std::numbers::pi / 2, 1e-12);
  ds.gt.resize(2);  // never 0.3 m away: heading 0
  startOnDataset(init, ds, {});
  EXPECT_DOUBLE_EQ(init.initial_pose.theta, 0.0);
}

TEST(EstimatorStart, OdometryOnlyStartsAtTheOriginAtItsFirstTime) {
  Dataset ds;
  ds.dr = {{3.5, 0.1, 0.0}};
  EstimatorInit init;
  startOnDataset(init, ds, {{RadioId(1), Vec2(10, 10)}});
  EXPECT_DOUBLE_EQ(init.time_s, 3.5);
  EXPECT_DOUBLE_EQ(init.initial_pose.x, 0.0);
  EXPECT_DOUBLE_EQ(init.initial_pose.y, 0.0);
}

TEST(EstimatorStart, ABareTagStartsAtTheBeaconCentroidWithASpreadCoveringThem) {
  const std::vector<KnownBeacon> beacons = {{RadioId(1), Vec2(0, 0)}, {RadioId(2), Vec2(4, 0)}, {RadioId(3), Vec2(2, 6)}};
  EstimatorInit init;
  startOnDataset(init, Dataset{}, beacons);
  EXPECT_DOUBLE_EQ(init.initial_pose.x, 2.0);
  EXPECT_DOUBLE_EQ(init.initial_pose.y, 2.0);
  // The farthest beacon is (2, 6), 4 m from the centroid.
  EXPECT_DOUBLE_EQ(init.initial_cov(0, 0), 16.0);
  EXPECT_DOUBLE_EQ(init.initial_cov(1, 1), 16.0);
  EXPECT_DOUBLE_EQ(init.initial_cov(2, 2), std::numbers::pi * std::numbers::pi);
  EstimatorInit none;
  startBareTag(none, {});  // no beacons: unchanged
  EXPECT_DOUBLE_EQ(none.initial_cov(0, 0), 1e-6);
}

}  // namespace
}  // namespace rolab::hw
