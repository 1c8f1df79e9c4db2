/// The pure geometry behind draw(): grid spacing, scale-bar length, ellipse outlines.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "render/detail/layout.h"
#include "render/renderer.h"

namespace rolab::render::detail {
namespace {

TEST(Layout, GridSpacingIsOneOrFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(gridSpacing(36.0, 24.0), 1.0);   // 1 m = 36 px >= 24
  EXPECT_DOUBLE_EQ(gridSpacing(24.0, 24.0), 1.0);   // exact fit accepted
  EXPECT_DOUBLE_EQ(gridSpacing(7.2, 24.0), 5.0);    // 1 m = 7.2 px too dense; 5 m = 36 px
  EXPECT_DOUBLE_EQ(gridSpacing(2.0, 24.0), 50.0);   // 12 m needed -> 50 m (10 m = 20 px too dense)
  EXPECT_DOUBLE_EQ(gridSpacing(400.0, 24.0), 0.1);  // 0.06 m needed -> 0.1 m
}

TEST(Layout, NiceLengthIsTheLargestOneTwoFiveBelowTheLimit) {
  EXPECT_DOUBLE_EQ(niceLengthAtMost(4.0), 2.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(5.0), 5.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(9.99), 5.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(10.0), 10.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(1000.0), 1000.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(0.3), 0.2);
}

TEST(Layout, EllipseStartsAtTwoSigmaOnTheMajorAxisAndIsMahalanobisTwo) {
  const Vec2 mean(1.0, -2.0);
  Mat2 cov;
  cov << 2.0, 0.8, 0.8, 1.0;
  const auto poly = ellipsePolygon(mean, cov, 2.0, 30.0);
  ASSERT_GE(poly.size(), 24u);
  const Mat2 info = cov.inverse();
  for (const Vec2& p : poly) EXPECT_NEAR((p - mean).dot(info * (p - mean)), 4.0, 1e-9);
  // expected: largest eigenvalue of [[2, .8], [.8, 1]] is 1.5 + sqrt(0.25 + 0.64) = 2.4434
  EXPECT_NEAR((poly.front() - mean).norm(), 2.0 * std::sqrt(1.5 + std::sqrt(0.89)), 1e-9);
}

TEST(Layout, DegenerateCovariancesGiveNoOrFlatEllipses) {
  EXPECT_TRUE(ellipsePolygon({0, 0}, Mat2::Zero(), 2.0, 30.0).empty());
  EXPECT_TRUE(ellipsePolygon({0, 0}, Mat2::Constant(NAN), 2.0, 30.0).empty());
  Mat2 flat;
  flat << 1.0, 0.0, 0.0, -1e-12;  // rounding made it slightly indefinite
  const auto poly = ellipsePolygon({0, 0}, flat, 2.0, 30.0);
  ASSERT_FALSE(poly.empty());
  for (const Vec2& p : poly) EXPECT_NEAR(p.y(), 0.0, 1e-12);
}

TEST(Layout, TessellationFollowsPixelSize) {
  EXPECT_EQ(circleSegments(0.0), 24);
  EXPECT_EQ(circleSegments(300.0), 628);  // 2 pi 300 / 3
  EXPECT_EQ(circleSegments(1e9), 1440);
}

}  // namespace
}  // namespace rolab::render::detail
