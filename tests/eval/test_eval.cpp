#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "core/align2d.h"
#include "eval/json.h"
#include "eval/trajectory_metrics.h"

namespace rolab::eval {
namespace {

std::vector<TimedPose> straightLine(double y_offset, int n = 11) {
  std::vector<TimedPose> out;
  for (int i = 0; i < n; ++i) out.push_back({0.1 * i, Pose2(1.0 * i, y_offset, 0.0)});
  return out;
}

TEST(Align, RecoversAKnownRigidTransform) {
  Rigid2d truth;
  truth.R = Eigen::Rotation2Dd(0.7).toRotationMatrix();
  truth.t = Vec2(3.0, -1.0);
  std::vector<Vec2> a{{0, 0}, {1, 0}, {0, 2}, {-3, 1}}, b;
  for (const auto& p : a) b.push_back(truth.apply(p));
  const Rigid2d est = fitRigid2d(a, b);
  EXPECT_NEAR(std::atan2(est.R(1, 0), est.R(0, 0)), 0.7, 1e-12);
  EXPECT_NEAR((est.t - truth.t).norm(), 0.0, 1e-12);
  EXPECT_FALSE(est.reflected);
  // One pair fixes the translation only; none gives the identity.
  EXPECT_EQ(fitRigid2d({Vec2(1, 2)}, {Vec2(4, 6)}).t, Vec2(3, 4));
  EXPECT_EQ(fitRigid2d({}, {}).R, Mat2::Identity());
}

TEST(Polyline, DistanceToSegmentsAndEnds) {
  const std::vector<Vec2> path{{0, 0}, {10, 0}, {10, 10}};
  EXPECT_NEAR(distanceToPolyline(Vec2(5, 2), path), 2.0, 1e-12);   // above the first segment
  EXPECT_NEAR(distanceToPolyline(Vec2(12, 5), path), 2.0, 1e-12);  // right of the second
  EXPECT_NEAR(distanceToPolyline(Vec2(-3, -4), path), 5.0, 1e-12); // beyond the start point
}

TEST(PathMetrics, OffsetPathHasUnitErrorThatAlignmentRemoves) {
  // Expected: every estimate is 1 m off in y -> ATE 1, XTE mean 1 std 0, aligned ATE 0.
  const PathMetrics m = pathMetrics(straightLine(1.0), straightLine(0.0));
  EXPECT_EQ(m.pairs, 11u);
  EXPECT_NEAR(m.ate_rmse_m, 1.0, 1e-12);
  EXPECT_NEAR(m.ate_rmse_aligned_m, 0.0, 1e-9);
  EXPECT_NEAR(m.xte_mean_m, 1.0, 1e-12);
  EXPECT_NEAR(m.xte_std_m, 0.0, 1e-6);
  EXPECT_NEAR(m.final_error_m, 1.0, 1e-12);
}

TEST(PathMetrics, AssociationInterpolatesTruth) {
  // Truth at t = 0 and 1 (x = 0 and 10); an estimate at t = 0.25 on x = 2.5 has zero error.
  const std::vector<TimedPose> truth{{0.0, Pose2(0, 0, 0)}, {1.0, Pose2(10, 0, 0)}};
  const std::vector<TimedPose> est{{0.25, Pose2(2.5, 0, 0)}, {5.0, Pose2(0, 0, 0)}};
  const PathMetrics one = pathMetrics(est, truth);
  EXPECT_EQ(one.pairs, 1u);  // t = 5 is outside the truth's span
  // One pair scores nothing (on a replay it is the start pose, taken from the truth): null.
  EXPECT_TRUE(std::isnan(one.ate_rmse_m));
  EXPECT_TRUE(std::isnan(one.ate_rmse_aligned_m));
  EXPECT_TRUE(std::isnan(one.final_error_m));
  const std::vector<TimedPose> two{{0.25, Pose2(2.5, 0, 0)}, {0.75, Pose2(7.5, 1, 0)}};
  const PathMetrics m = pathMetrics(two, truth);
  EXPECT_EQ(m.pairs, 2u);
  EXPECT_NEAR(m.ate_rmse_m, std::sqrt(0.5), 1e-12);  // errors 0 and 1 m
  EXPECT_NEAR(m.final_error_m, 1.0, 1e-12);
}

TEST(Json, OrderedDeterministicOutput) {
  Json j = Json::object();
  j["b"] = 1.5;
  j["a"]["x"] = 2;
  j["a"]["s"] = "q\"";
  j["n"] = std::nan("");
  EXPECT_EQ(j.dump(0), "{\"b\":1.5,\"a\":{\"x\":2,\"s\":\"q\\\"\"},\"n\":null}\n");
}

}  // namespace
}  // namespace rolab::eval
