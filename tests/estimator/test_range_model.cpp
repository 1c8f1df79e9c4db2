#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include "core/rng.h"
#include "estimator/range_model.h"

namespace rolab {
namespace {

TEST(RangeModel, KnownResidual) {
  // Expected: ||(-4, 11) - (1, 2)|| - 10 = sqrt(106) - 10 = 0.295630141 (the GTSAM golden case).
  const double r = RangeModel::range(Pose2(1.0, 2.0, 0.57), Vec2(-4.0, 11.0)) - RangeModel::corrected(10.0, {});
  EXPECT_NEAR(r, 0.295630141, 1e-9);
}

TEST(RangeModel, CalibrationIsAffineInTheMeasurement) {
  const RangeCalibration cal{0.934, 0.02};
  // Expected: 0.934 * 10 + 0.02 = 9.36, so the residual is sqrt(106) - 9.36.
  EXPECT_NEAR(RangeModel::corrected(10.0, cal), 9.36, 1e-12);
  EXPECT_NEAR(RangeModel::range(Pose2(1, 2, 0.57), Vec2(-4, 11)) - RangeModel::corrected(10.0, cal),
              std::sqrt(106.0) - 9.36, 1e-12);
}

TEST(RangeModel, CostResidualThroughCeresMatchesTheAnalyticJacobians) {
  // k·(‖a − b‖ − target) and, by autodiff, k times the analytic Jacobians of the point form.
  const Vec2 a(1.0, 1.0), b(4.0, 5.0);
  for (const double k : {2.0, -1.0 / 0.1}) {
    ceres::AutoDiffCostFunction<RangeModel::CostResidual, 1, 2, 2> cost(new RangeModel::CostResidual{4.5, k});
    const double* blocks[] = {a.data(), b.data()};
    double residual = 0.0, Ja[2], Jb[2];
    double* J[] = {Ja, Jb};
    ASSERT_TRUE(cost.Evaluate(blocks, &residual, J));
    Jac12 Ha, Hb;
    const double r = RangeModel::range(a, b, &Ha, &Hb);
    EXPECT_DOUBLE_EQ(residual, k * (r - 4.5));
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(Ja[i], k * Ha(i), 1e-14);
      EXPECT_NEAR(Jb[i], k * Hb(i), 1e-14);
    }
  }
  // Coincident points: the value stays, the derivative is dropped.
  ceres::AutoDiffCostFunction<RangeModel::CostResidual, 1, 2, 2> cost(new RangeModel::CostResidual{2.0, 3.0});
  const double* blocks[] = {a.data(), a.data()};
  double residual = 0.0, Ja[2], Jb[2];
  double* J[] = {Ja, Jb};
  ASSERT_TRUE(cost.Evaluate(blocks, &residual, J));
  EXPECT_DOUBLE_EQ(residual, -6.0);
  EXPECT_EQ(Ja[0], 0.0);
  EXPECT_EQ(Jb[1], 0.0);
}

TEST(RangeModel, JacobiansMatchCentralDifferences) {
  Rng rng(RngStreams(11).stream("test.range_model"));
  // Central differences: truncation ~h²|h'''| and rounding ~eps·r/h; with h = 1e-5 and r ≲ 30 m
  // both stay below ~1e-9.
  const double h = 1e-5;
  for (int trial = 0; trial < 50; ++trial) {
    const Pose2 x(5 * gaussian(rng), 5 * gaussian(rng), 3 * gaussian(rng));
    const Vec2 b(5 * gaussian(rng), 5 * gaussian(rng));
    Jac13 H_x;
    Jac12 H_b;
    RangeModel::range(x, b, &H_x, &H_b);
    for (int i = 0; i < 3; ++i) {
      Vec3 d = Vec3::Zero();
      d(i) = h;
      const double fp = RangeModel::range(Pose2(x.x + d(0), x.y + d(1), x.theta + d(2)), b);
      const double fm = RangeModel::range(Pose2(x.x - d(0), x.y - d(1), x.theta - d(2)), b);
      EXPECT_NEAR(H_x(i), (fp - fm) / (2 * h), 1e-9) << "pose coordinate " << i;
    }
    for (int i = 0; i < 2; ++i) {
      Vec2 d = Vec2::Zero();
      d(i) = h;
      const double numeric = (RangeModel::range(x, b + d) - RangeModel::range(x, b - d)) / (2 * h);
      EXPECT_NEAR(H_b(i), numeric, 1e-9) << "beacon coordinate " << i;
    }
  }
}

TEST(RangeModel, PointToPointJacobiansAreOppositeUnitVectors) {
  Jac12 Ha, Hb;
  // Expected: b - a = (3, 4), r = 5, dr/db = (0.6, 0.8), dr/da = -(0.6, 0.8).
  EXPECT_DOUBLE_EQ(RangeModel::range(Vec2(1, 1), Vec2(4, 5), &Ha, &Hb), 5.0);
  EXPECT_NEAR(Hb(0), 0.6, 1e-15);
  EXPECT_NEAR(Hb(1), 0.8, 1e-15);
  EXPECT_NEAR(Ha(0), -0.6, 1e-15);
  EXPECT_NEAR(Ha(1), -0.8, 1e-15);
}

TEST(RangeModel, SingularityGivesZeroJacobians) {
  Jac13 H_x;
  Jac12 H_b;
  const double r = RangeModel::range(Pose2(2, 3, 0), Vec2(2, 3), &H_x, &H_b);
  EXPECT_TRUE(RangeModel::isDegenerate(r));
  EXPECT_TRUE(H_x.isZero());
  EXPECT_TRUE(H_b.isZero());
}

TEST(RangeModel, TemplatedFormAgreesWithDoubleForm) {
  const double a[2] = {1.0, 2.0}, b[2] = {-4.0, 11.0};
  EXPECT_DOUBLE_EQ(RangeModel::range(a, b), RangeModel::range(Pose2(1, 2, 0), Vec2(-4, 11)));
}

}  // namespace
}  // namespace rolab
