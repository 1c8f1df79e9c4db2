// Beacon map errors: RMSE unaligned and aligned, NEES, and the per-frame CSV.
#include <gtest/gtest.h>

#include <cmath>

#include "eval/beacon_metrics.h"

namespace rolab::eval {
namespace {

std::vector<KnownBeacon> square() {
  return {{BeaconId(1), Vec2(0, 0)}, {BeaconId(2), Vec2(4, 0)}, {BeaconId(3), Vec2(4, 4)}, {BeaconId(4), Vec2(0, 4)}};
}

TEST(BeaconMetrics, RigidlyMovedMapHasErrorOnlyUnaligned) {
  // The true square turned by 0.1 rad about (2, 2) and shifted by (0.3, -0.2): every beacon moves,
  // the aligned error is 0 (to rounding). Expected unaligned RMSE: the rms of the moves.
  const double a = 0.1, c = std::cos(a), s = std::sin(a);
  std::vector<BeaconEstimate> est;
  double se = 0.0;
  for (const KnownBeacon& b : square()) {
    const Vec2 d = b.position - Vec2(2, 2);
    const Vec2 moved = Vec2(2, 2) + Vec2(c * d.x() - s * d.y(), s * d.x() + c * d.y()) + Vec2(0.3, -0.2);
    est.push_back({b.id, moved, Mat2::Identity() * 0.01});
    se += (moved - b.position).squaredNorm();
  }
  const BeaconMetrics m = beaconMetrics(est, square());
  EXPECT_EQ(m.matched, 4u);
  EXPECT_NEAR(m.rmse_m, std::sqrt(se / 4.0), 1e-12);
  EXPECT_NEAR(m.rmse_aligned_m, 0.0, 1e-9);
}

TEST(BeaconMetrics, NeesIsTheMahalanobisSquareAndSkipsSurveyedBeacons) {
  // Beacon 1 off by (0.3, 0.4) with cov diag(0.09, 0.04): NEES = 1 + 4 = 5. Beacon 2 exact with a
  // zero covariance (surveyed): no NEES. Beacon 9 has no truth: not matched.
  const std::vector<BeaconEstimate> est{{BeaconId(1), Vec2(0.3, 0.4), Vec2(0.09, 0.04).asDiagonal()},
                                        {BeaconId(2), Vec2(4, 0), Mat2::Zero()},
                                        {BeaconId(9), Vec2(1, 1), Mat2::Identity()}};
  const BeaconMetrics m = beaconMetrics(est, square());
  EXPECT_EQ(m.matched, 2u);
  EXPECT_EQ(m.nees_count, 1u);
  EXPECT_NEAR(m.nees_mean, 5.0, 1e-12);
  EXPECT_NEAR(m.rmse_m, std::sqrt(0.25 / 2.0), 1e-12);
  ASSERT_EQ(m.per_beacon.size(), 2u);
  EXPECT_TRUE(std::isnan(m.per_beacon[1].nees));
}

TEST(BeaconErrorSeries, OneRowPerFrameOneColumnPerTrueBeacon) {
  // Frame 1 maps beacon 2 only (error 0.5); frame 2 maps both 1 and 2. Unmapped cells stay empty.
  BeaconErrorSeries series;
  const std::vector<KnownBeacon> truth{{BeaconId(1), Vec2(0, 0)}, {BeaconId(2), Vec2(4, 0)}};
  series.add(1, 0.5, {{BeaconId(2), Vec2(4.5, 0), Mat2::Identity()}}, truth);
  series.add(2, 1.0, {{BeaconId(1), Vec2(0, 0.1), Mat2::Identity()}, {BeaconId(2), Vec2(4, 0), Mat2::Identity()}},
             truth);
  const std::string csv = series.csv(truth);
  const std::string header = "step,time_s,mapped,rmse_m,rmse_aligned_m,nees_mean,e_1,e_2\n";
  ASSERT_EQ(csv.substr(0, header.size()), header);
  EXPECT_NE(csv.find("\n1,0.500000,1,0.5,0,0.25,,0.5\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n2,1.000000,2,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",0.1,0\n"), std::string::npos) << csv;
}

}  // namespace
}  // namespace rolab::eval
