// ekf-loc's self-check and recovery (estimator/relocalization.h): a filter started with its heading
// off by π/2 or π among surveyed beacons must find itself from the ranges and end as well as one
// started right.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/rng.h"
#include "estimator/ekf_localization.h"
#include "estimator/range_model.h"
#include "tests/estimator/circle_drive.h"
#include "tests/support/report_details.h"

namespace rolab {
namespace {

struct DriveResult {
  double rms_last_half_m = 0.0;
  std::size_t recoveries = 0;
  EstimatorReport report;
  double smoothed_rms_last_half_m = std::nan("");  ///< with smooth_trajectory: the smoothed poses'
  bool smoothed_finite = false;
  double smoothed_first_minute_m = 0.0;  ///< the largest smoothed position error in the first 60 s
};

// The circle of circle_drive.h (radius 4 m, 1 m/s) among four surveyed beacons, one range per
// frame (σ 0.1 m), noisy odometry at the configured α's; the filter starts `heading_error_rad` off.
DriveResult driveFrom(double heading_error_rad, bool relocalize = true, bool smooth = false) {
  const std::vector<KnownBeacon> beacons{
      {RadioId(1), Vec2(6, 2)}, {RadioId(2), Vec2(-5, 4)}, {RadioId(3), Vec2(1, -6)}, {RadioId(4), Vec2(-3, -5)}};
  EkfConfig c;
  c.range_sigma_m = 0.1;
  c.relocalization.enabled = relocalize;
  c.smooth_trajectory = smooth;
  EkfLocalization ekf(c, SensorBiasOptions{}, "ekf-loc");  // the defaults: bias states, adaptation
  EstimatorInit init;
  init.initial_pose = Pose2(4.0, 0.0, M_PI / 2 + heading_error_rad);
  init.initial_cov = Mat3::Identity() * 1e-4;
  init.robot_radio = RadioId(100);
  init.known_beacons = beacons;
  ekf.reset(init);
  Rng rng = RngStreams(21).stream("test.relocalize");
  double se = 0.0;
  int n = 0;
  const int steps = 3000;  // 300 s
  std::vector<Pose2> truths;
  test::driveCircleFrames(steps, {}, [&](Frame& f, const Pose2& truth, int k) {
    const Vec2 s = ArcMotion::incrementSigma(c.motion, f.odometry, c.motion_floor_m, c.motion_floor_rad);
    f.odometry.distance_m += s(0) * gaussian(rng);
    f.odometry.dtheta_rad += s(1) * gaussian(rng);
    const KnownBeacon& b = beacons[static_cast<std::size_t>(k) % beacons.size()];
    f.ranges = {{f.time_s, RadioId(100), b.id, RangeModel::range(truth, b.position) + 0.1 * gaussian(rng),
                 SensorKind::kUwb, LinkKind::kRobotToBeacon}};
    ekf.process(f);
    truths.push_back(truth);
    if (k > steps / 2) {
      const Estimate e = ekf.estimate();
      se += std::pow(e.pose.x - truth.x, 2) + std::pow(e.pose.y - truth.y, 2);
      ++n;
    }
  });
  DriveResult out{std::sqrt(se / n), ekf.recoveries(), ekf.report()};
  if (const auto revised = ekf.finish()) {
    double ss = 0.0;
    out.smoothed_finite = revised->size() == truths.size() + 1;
    for (std::size_t k = 0; k < truths.size() && out.smoothed_finite; ++k) {
      const RevisedPose& p = (*revised)[k + 1];
      out.smoothed_finite = std::isfinite(p.pose.x) && std::isfinite(p.pose.y) && p.pose_cov.allFinite();
      if (static_cast<int>(k) + 1 > steps / 2) ss += (p.pose.translation() - truths[k].translation()).squaredNorm();
      if (static_cast<int>(k) < 600) out.smoothed_first_minute_m = std::max(out.smoothed_first_minute_m, (p.pose.translation() - truths[k].translation()).norm());
    }
    out.smoothed_rms_last_half_m = std::sqrt(ss / n);
  }
  return out;
}

using test::detail;

TEST(Relocalization, TheSmoothedTrajectorySurvivesARelocalization) {
  // smooth_trajectory with a start off by π: the smoothing chain ends where the re-localization
  // replaced the state (the pass never carries a correction across a jump it did not predict).
  // Every smoothed pose is finite and, over the last half (long after the recovery at 2.1 s),
  // nearer the truth than the online one. (Cutting the chain or not changed the 2 s before the
  // recovery by 2 cm on this drive, 3.96 against 3.98 m at worst: this test holds the pass to
  // working across a re-localization, not to the cut's benefit.)
  const DriveResult r = driveFrom(M_PI, true, true);
  EXPECT_GE(r.recoveries, 1u);
  EXPECT_TRUE(r.smoothed_finite);
  std::printf("last half RMS online %.4f m, smoothed %.4f m; first minute's largest smoothed error %.3f m, first recovery at %.1f s\n",
              r.rms_last_half_m, r.smoothed_rms_last_half_m, r.smoothed_first_minute_m, detail(r.report, "recovery_first_s"));
  EXPECT_LT(r.smoothed_rms_last_half_m, r.rms_last_half_m);
}

TEST(Relocalization, AStartOffByAQuarterOrAHalfTurnIsFoundAndEndsAsWellAsARightOne) {
  const DriveResult right = driveFrom(0.0);
  EXPECT_EQ(right.recoveries, 0u);
  EXPECT_DOUBLE_EQ(detail(right.report, "recoveries"), 0.0);
  for (const double off : {M_PI / 2, M_PI}) {
    const DriveResult wrong = driveFrom(off);
    EXPECT_GE(wrong.recoveries, 1u) << "heading off by " << off;
    // Found within a minute of ranges.
    EXPECT_LT(detail(wrong.report, "recovery_first_s"), 60.0) << off;
    EXPECT_FALSE(wrong.report.diagnostics.empty()) << off;
    // The bar: the final error within 20 % of a right start's (plus 1 cm for two RMS
    // values of ~3 cm that differ by noise alone).
    EXPECT_LT(wrong.rms_last_half_m, 1.2 * right.rms_last_half_m + 0.01) << off;
  }
}

TEST(Relocalization, WithoutItAHalfTurnStaysLost) {
  // The comparison that shows the test above is about the recovery: the plain filter does not
  // find a start off by π on its own.
  const DriveResult right = driveFrom(0.0, false);
  const DriveResult lost = driveFrom(M_PI, false);
  EXPECT_GT(lost.rms_last_half_m, 10.0 * right.rms_last_half_m);
}

}  // namespace
}  // namespace rolab
