#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "circle_drive.h"
#include "core/rng.h"
#include "estimator/motion_model.h"
#include "estimator/registry.h"
#include "estimator/smoother.h"
#include "estimator/smoother_fixed_lag.h"
#include "estimator/smoother_internal.h"
#include "tests/support/report_details.h"

namespace rolab {
namespace {

using namespace smoother_detail;

// ------------------------------------------------------------- the marginalization prior ----

/// A linear term r = Σ_i A_i x_i − b over blocks of the given sizes.
class LinearTerm final : public ceres::CostFunction {
 public:
  LinearTerm(std::vector<MatX> A, Eigen::VectorXd b) : A_(std::move(A)), b_(std::move(b)) {
    set_num_residuals(static_cast<int>(b_.size()));
    for (const MatX& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    Eigen::VectorXd v = -b_;
    for (std::size_t i = 0; i < A_.size(); ++i)
      v += A_[i] * Eigen::Map<const Eigen::VectorXd>(x[i], A_[i].cols());
    Eigen::Map<Eigen::VectorXd>(r, v.size()) = v;
    if (J == nullptr) return true;
    for (std::size_t i = 0; i < A_.size(); ++i) {
      if (J[i] == nullptr) continue;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(J[i], A_[i].rows(), A_[i].cols()) = A_[i];
    }
    return true;
  }

 private:
  std::vector<MatX> A_;
  Eigen::VectorXd b_;
};

/// A chain of three "poses" (3-vectors), a "beacon" (2), a scalar and a constant block, joined by
/// random linear terms: a linear-Gaussian problem with a unique minimum.
struct LinearChain {
  std::array<std::array<double, 3>, 3> pose{};
  std::array<double, 2> beacon{};
  double scalar = 0.0;
  std::array<double, 2> fixed{0.7, -0.4};
  ceres::Problem problem;

  static ceres::Problem::Options options() {
    ceres::Problem::Options o;
    o.enable_fast_removal = true;
    return o;
  }
  explicit LinearChain(std::uint64_t seed) : problem(options()) {
    Rng rng(seed);
    std::normal_distribution<double> unit(0.0, 1.0);
    auto mat = [&](int r, int c) {
      MatX m(r, c);
      for (int i = 0; i < r; ++i)
        for (int j = 0; j < c; ++j) m(i, j) = unit(rng) + (i == j ? 3.0 : 0.0);
      return m;
    };
    auto vec = [&](int n) {
      Eigen::VectorXd v(n);
      for (int i = 0; i < n; ++i) v(i) = unit(rng);
      return v;
    };
    // Start values away from the minimum, headings small (no wrap is involved).
    for (auto& p : pose) p = {2.0 * unit(rng), 2.0 * unit(rng), 0.3 * unit(rng)};
    beacon = {unit(rng), unit(rng)};
    scalar = unit(rng);
    problem.AddParameterBlock(fixed.data(), 2);
    problem.SetParameterBlockConstant(fixed.data());
    problem.AddResidualBlock(new LinearTerm({mat(3, 3), mat(3, 2)}, vec(3)), nullptr, pose[0].data(), fixed.data());
    for (int k = 0; k + 1 < 3; ++k)
      problem.AddResidualBlock(new LinearTerm({mat(3, 3), mat(3, 3), mat(3, 1)}, vec(3)), nullptr, pose[k].data(),
                               pose[k + 1].data(), &scalar);
    for (int k = 0; k < 3; ++k)
      problem.AddResidualBlock(new LinearTerm({mat(2, 3), mat(2, 2), mat(2, 1)}, vec(2)), nullptr, pose[k].data(),
                               beacon.data(), &scalar);
    problem.AddResidualBlock(new LinearTerm({mat(1, 1)}, vec(1)), nullptr, &scalar);
  }
  void solve() {
    ceres::Solver::Options o;
    o.linear_solver_type = ceres::DENSE_QR;
    o.max_num_iterations = 100;
    o.function_tolerance = 1e-20;
    o.gradient_tolerance = 1e-20;
    o.parameter_tolerance = 1e-20;
    ceres::Solver::Summary s;
    ceres::Solve(o, &problem, &s);
  }
  bool isPose(const double* b) const {
    return b == pose[0].data() || b == pose[1].data() || b == pose[2].data();
  }
};

TEST(SmootherFixedLag, MarginalizingALinearProblemsBlocksKeepsTheSolutionOfTheRest) {
  // The prior is the removed terms' exact quadratic, minimized over the removed block: for a linear
  // problem the minimum over the remaining blocks is unchanged, up to rounding (1e-9 for values of
  // order one and a well-conditioned problem). Marginalized at start values far from the minimum,
  // and twice (the second folds the first prior in).
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    LinearChain full(seed), lag(seed);
    full.solve();
    const MarginalizedPrior first = marginalizeBlock(lag.problem, lag.pose[0].data(), [&](const double* b) { return lag.isPose(b); });
    EXPECT_EQ(first.columns, 3 + 2 + 1);  // pose 1, the beacon, the scalar (the constant block is not in it)
    // Pose 0's terms have 3 + 3 + 2 rows over (pose 0, separator), 9 columns: rank 8, of which
    // pose 0 takes 3.
    EXPECT_EQ(first.rows, 5);
    lag.solve();
    for (int k = 1; k < 3; ++k)
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(lag.pose[k][i], full.pose[k][i], 1e-9) << seed << " pose " << k;
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(lag.beacon[i], full.beacon[i], 1e-9);
    EXPECT_NEAR(lag.scalar, full.scalar, 1e-9);

    LinearChain twice(seed);
    marginalizeBlock(twice.problem, twice.pose[0].data(), [&](const double* b) { return twice.isPose(b); });
    const MarginalizedPrior second = marginalizeBlock(twice.problem, twice.pose[1].data(), [&](const double* b) { return twice.isPose(b); });
    EXPECT_EQ(second.columns, 3 + 2 + 1);
    EXPECT_EQ(twice.problem.NumParameterBlocks(), 4);  // pose 2, beacon, scalar, the constant block
    twice.solve();
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(twice.pose[2][i], full.pose[2][i], 1e-9) << seed;
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(twice.beacon[i], full.beacon[i], 1e-9);
    EXPECT_NEAR(twice.scalar, full.scalar, 1e-9);
  }
}

// ------------------------------------------------------------- the estimator on a circle ----

const std::vector<KnownBeacon> kBeacons{{BeaconId(1), {0.0, 0.0}}, {BeaconId(2), {7.0, 3.0}}, {BeaconId(3), {-6.0, 5.0}}};

EstimatorSpec circleSpec(double window_s) {
  EstimatorSpec spec;
  spec.ekf.range_sigma_m = 0.1;
  spec.smoother.estimate_range_noise = false;
  spec.smoother.estimate_odometry_noise = false;
  spec.smoother.robust_loss = RobustLoss::kNone;
  // The same model in both: the fixed-lag smoother has no calibration or drift selection.
  spec.smoother.select_range_calibration = false;
  spec.smoother.select_heading_drift = false;
  spec.smoother.window_s = window_s;
  spec.slam.slam.init_min_baseline_m = 1.0;
  // Beacons enter as soon as the grid has a peak: this file compares the window with the batch, and
  // a later entry (the grid's 2-D spread rule) would drop from the window the ranges taken before it.
  spec.slam.slam.init_min_spread_m = 0.0;
  return spec;
}

/// One noisy drive of the test circle (`steps` frames of 0.1 s, three ranges each) among three
/// unknown beacons, through `est`; `each` is called after every frame. Returns finish()'s
/// trajectory; `truths`, when given, receives the true pose of every frame.
template <class Each>
std::optional<std::vector<RevisedPose>> driveThrough(Estimator& est, int steps, std::uint64_t seed, const EstimatorSpec& spec,
                                                     Each&& each, std::vector<Pose2>* truths = nullptr,
                                                     std::pair<int, int> outage = {0, 0}, const test::CircleDrive& how = {}) {
  EstimatorInit init;
  init.initial_pose = Pose2(4.0, 0.0, M_PI / 2);
  init.robot_radio = RadioId(100);
  est.reset(init);
  Rng rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  test::driveCircleFrames(steps, how, [&](Frame& f, const Pose2& truth, int k) {
    const Vec2 s = ArcMotion::incrementSigma(spec.ekf.motion, f.odometry, spec.ekf.motion_floor_m, spec.ekf.motion_floor_rad);
    f.odometry.distance_m += s(0) * unit(rng);
    f.odometry.dtheta_rad += s(1) * unit(rng);
    for (int j = 0; j < 3 && !(k >= outage.first && k < outage.second); ++j) {
      const KnownBeacon& b = kBeacons[static_cast<std::size_t>((k + j) % 3)];
      f.ranges.push_back(test::uwb(f.time_s, b, (b.position - truth.translation()).norm() + 0.1 * unit(rng)));
    }
    est.process(f);
    if (truths) truths->push_back(truth);
    each(k);
  });
  return est.finish();
}

Estimate batchOf(EstimatorSpec spec, int steps, std::uint64_t seed, std::optional<std::vector<RevisedPose>>* trajectory = nullptr) {
  spec.name = "smoother";
  Smoother sm(spec);
  auto revised = driveThrough(sm, steps, seed, spec, [](int) {});
  if (trajectory) *trajectory = std::move(revised);
  return sm.estimate();
}

/// Mahalanobis distance of a − b under cov.
template <int N>
double sigmas(const Eigen::Matrix<double, N, 1>& d, const Eigen::Matrix<double, N, N>& cov) {
  return std::sqrt(d.dot(cov.ldlt().solve(d)));
}

TEST(SmootherFixedLag, AWindowOverTheWholeRunIsTheBatchSolution) {
  // No pose is marginalized: the final solve minimizes the batch's cost over the batch's unknowns,
  // from another start. Both stop at Ceres' tolerances (relative cost change 1e-10 of a cost of
  // about the number of terms, ~600): the cost differs by ≲ 1e-7, so each estimate by ≲ √(2·1e-7)
  // ≈ 5e-4 of its σ; 1e-2 σ is the bound.
  const EstimatorSpec spec = circleSpec(1000.0);
  const int steps = 150;
  std::optional<std::vector<RevisedPose>> batch_path;
  const Estimate batch = batchOf(spec, steps, 7, &batch_path);
  SmootherFixedLag lag(spec);
  const auto path = driveThrough(lag, steps, 7, spec, [](int) {});
  const Estimate e = lag.estimate();
  // The fixed-lag trajectory (every pose still in the window) is the batch's, pose by pose.
  ASSERT_TRUE(path && batch_path);
  ASSERT_EQ(path->size(), static_cast<std::size_t>(steps) + 1);
  ASSERT_EQ(batch_path->size(), path->size());
  for (std::size_t k = 1; k < path->size(); ++k) {
    const RevisedPose &a = (*path)[k], &b = (*batch_path)[k];
    EXPECT_EQ(a.time_s, b.time_s);
    const Vec3 dk(a.pose.x - b.pose.x, a.pose.y - b.pose.y, wrapAngle(a.pose.theta - b.pose.theta));
    EXPECT_LT(sigmas<3>(dk, b.pose_cov), 1e-2) << "pose " << k << " off by " << dk.transpose();
  }
  EXPECT_EQ(lag.lagReport().poses_marginalized, 0);
  ASSERT_EQ(e.beacons.size(), batch.beacons.size());
  ASSERT_EQ(e.beacons.size(), 3u);
  for (std::size_t i = 0; i < e.beacons.size(); ++i) {
    EXPECT_EQ(e.beacons[i].id, batch.beacons[i].id);
    const Vec2 d = e.beacons[i].mean - batch.beacons[i].mean;
    EXPECT_LT(sigmas<2>(d, batch.beacons[i].cov), 1e-2) << "beacon " << e.beacons[i].id.value << " off by " << d.transpose();
    // The same information: the marginals agree as well (to the same relative order).
    EXPECT_NEAR(e.beacons[i].cov(0, 0), batch.beacons[i].cov(0, 0), 1e-2 * batch.beacons[i].cov(0, 0));
  }
  const Vec3 d(e.pose.x - batch.pose.x, e.pose.y - batch.pose.y, wrapAngle(e.pose.theta - batch.pose.theta));
  EXPECT_LT(sigmas<3>(d, batch.pose_cov), 1e-2) << d.transpose();
  EXPECT_NEAR(e.pose_cov(0, 0), batch.pose_cov(0, 0), 1e-2 * batch.pose_cov(0, 0));
}

TEST(SmootherFixedLag, FitsTheRangeSigmaOnline) {
  // Told σ = 0.02 m for ranges of σ 0.1 m, with the mixture loss (most ranges look like outliers):
  // the window fits σ from the innovations by the filters' median rule. One window of 60 ranges
  // estimates σ² with a relative standard deviation of about √(¼/60) / (f(m)·m) = 0.32 (the median
  // m = 0.455 of χ²₁, density f(m) = 0.439), σ with 0.16: the bound is 4 of those. The fit must also
  // be worth it: beacons nearer the truth than with the told σ kept.
  auto runWith = [](bool fit) {
    EstimatorSpec spec = circleSpec(10.0);
    spec.ekf.range_sigma_m = 0.02;
    spec.smoother.robust_loss = RobustLoss::kMixture;
    spec.smoother.estimate_range_noise = fit;
    SmootherFixedLag lag(spec);
    driveThrough(lag, 600, 3, spec, [](int) {});
    double sigma = std::nan(""), sum = 0.0;
    for (const auto& [key, v] : lag.report().details) {
      if (key == "range_sigma_m") sigma = v;
    }
    for (const BeaconEstimate& b : lag.estimate().beacons) {
      for (const KnownBeacon& t : kBeacons) {
        if (t.id == b.id) sum += (b.mean - t.position).squaredNorm();
      }
    }
    return std::pair{sigma, std::sqrt(sum / 3.0)};
  };
  const auto [sigma, fitted_rms] = runWith(true);
  const auto [unused, told_rms] = runWith(false);
  (void)unused;
  std::printf("fitted sigma %.4f m, beacon RMS %.4f m (told 0.02 m kept: %.4f m)\n", sigma, fitted_rms, told_rms);
  EXPECT_NEAR(sigma, 0.1, 4.0 * 0.16 * 0.1);
  EXPECT_LT(fitted_rms, told_rms);
}

TEST(SmootherFixedLag, AShortWindowStaysWithinTheBatchMarginals) {
  // With a 3 s window (30 poses of the 300) the old poses enter through a prior linearized once;
  // the final estimate differs from the batch's by that linearization only, well inside the batch's
  // uncertainty: within 3 σ of the batch marginals (a loose bound; the linearization error is
  // second order in the marginalized poses' errors, a fraction of σ).
  const EstimatorSpec spec = circleSpec(3.0);
  const int steps = 300;
  const Estimate batch = batchOf(spec, steps, 11);
  SmootherFixedLag lag(spec);
  driveThrough(lag, steps, 11, spec, [](int) {});
  const Estimate e = lag.estimate();
  EXPECT_GT(lag.lagReport().poses_marginalized, 250);
  EXPECT_EQ(lag.lagReport().prior_rows, lag.lagReport().prior_columns);  // every separator direction observed
  ASSERT_EQ(e.beacons.size(), 3u);
  ASSERT_EQ(batch.beacons.size(), 3u);
  for (std::size_t i = 0; i < e.beacons.size(); ++i) {
    const Vec2 d = e.beacons[i].mean - batch.beacons[i].mean;
    EXPECT_LT(sigmas<2>(d, batch.beacons[i].cov), 3.0) << "beacon " << e.beacons[i].id.value << " off by " << d.transpose();
    EXPECT_TRUE(e.beacons[i].cov.allFinite());
  }
  const Vec3 d(e.pose.x - batch.pose.x, e.pose.y - batch.pose.y, wrapAngle(e.pose.theta - batch.pose.theta));
  EXPECT_LT(sigmas<3>(d, batch.pose_cov), 3.0) << d.transpose();
  EXPECT_TRUE(e.pose_cov.allFinite());
}

TEST(SmootherFixedLag, ReportsEachPoseAsItLeftTheWindow) {
  // smoother.lagged_trajectory: finish() returns the initial pose and one pose per frame; a pose
  // that left the 3 s window is the window's estimate from the data up to 3 s after it, so nearer the
  // truth than the online estimate at its own time, which had only the data before it (RMS over the
  // drive: 0.057 against 0.085 m here, so the order is not a matter of the last digits). Its last
  // pose is the final solve's. With the option off: nothing (the online estimate is the trajectory).
  const EstimatorSpec spec = circleSpec(3.0);
  const int steps = 300;
  SmootherFixedLag lag(spec);
  std::vector<Pose2> truth, online;
  const auto path = driveThrough(lag, steps, 13, spec, [&](int) { online.push_back(lag.estimate().pose); }, &truth);
  ASSERT_TRUE(path);
  ASSERT_EQ(path->size(), static_cast<std::size_t>(steps) + 1);
  ASSERT_EQ(truth.size(), static_cast<std::size_t>(steps));
  double lagged2 = 0.0, online2 = 0.0;
  for (int k = 0; k < steps; ++k) {
    const RevisedPose& p = (*path)[static_cast<std::size_t>(k) + 1];
    EXPECT_TRUE(p.pose_cov.allFinite()) << "pose " << k + 1;
    lagged2 += (p.pose.translation() - truth[static_cast<std::size_t>(k)].translation()).squaredNorm();
    online2 += (online[static_cast<std::size_t>(k)].translation() - truth[static_cast<std::size_t>(k)].translation()).squaredNorm();
  }
  std::printf("lagged RMS %.4f m, online RMS %.4f m\n", std::sqrt(lagged2 / steps), std::sqrt(online2 / steps));
  EXPECT_LT(lagged2, online2);
  const Estimate last = lag.estimate();
  EXPECT_EQ(path->back().pose.x, last.pose.x);
  EXPECT_EQ(path->back().pose.y, last.pose.y);
  EXPECT_EQ(path->back().time_s, last.time_s);

  EstimatorSpec off = spec;
  off.smoother.lagged_trajectory = false;
  SmootherFixedLag online_only(off);
  EXPECT_FALSE(driveThrough(online_only, 50, 13, off, [](int) {}));
}

TEST(SmootherFixedLag, TheWindowNeverHoldsMorePosesThanItsSpanAllows) {
  // A pose unknown per frame of 0.1 s, a 2 s window: never more than 2 / 0.1 + 2 pose blocks (21 in
  // [t − 2 s, t] after a step, one more while it solves), and
  // once the run is longer than the window, no fewer than the window's 20 (nothing lost early).
  EstimatorSpec spec = circleSpec(2.0);
  SmootherFixedLag lag(spec);
  const double bound = spec.smoother.window_s / 0.1 + 2.0;
  int most = 0;
  driveThrough(lag, 200, 5, spec, [&](int k) {
    most = std::max(most, lag.windowPoses());
    EXPECT_LE(lag.windowPoses(), bound) << "frame " << k;
    if (k > 30) {
      EXPECT_GE(lag.windowPoses(), 20) << "frame " << k;
    }
  });
  // During a solve the window holds the pose about to leave too: still within the bound.
  EXPECT_LE(most, lag.lagReport().max_window_poses);
  EXPECT_LE(lag.lagReport().max_window_poses, bound);
  EXPECT_EQ(lag.lagReport().poses_marginalized, 201 - lag.windowPoses());
}

TEST(SmootherFixedLag, APoseInARangeOutageWaitsForTheRangesAfterIt) {
  // A 3 s window and a 12 s outage (frames 150–269 without ranges). On the clock alone a pose of the
  // outage's middle leaves the window with only odometry after it; with smoother.window_max_s = 20 s
  // it stays until 3 s of ranges follow it (at most 20 s), so its lagged estimate has the ranges
  // after the outage as the batch's would. The window then grows past the clock's bound, never past
  // window_max_s's. The bound on the ratio: dead reckoning from one end against a bridge between
  // both has, for a random walk of the position alone, 1/√3 = 0.58 of its RMS, for the integrated
  // walk of a heading error 0.17 (its variance t³(T−t)³/3T³ against t³/3); this drive's odometry has
  // both, and measured 0.055 against 0.167 m (0.33): below ½ needs the heading part as well.
  const int steps = 400;
  const std::pair<int, int> outage{150, 270};
  auto run = [&](double window_max_s, int* most) {
    EstimatorSpec spec = circleSpec(3.0);
    spec.smoother.window_max_s = window_max_s;
    SmootherFixedLag lag(spec);
    std::vector<Pose2> truth;
    const auto path = driveThrough(lag, steps, 21, spec, [](int) {}, &truth, outage);
    EXPECT_TRUE(path);
    double e2 = 0.0;
    for (int k = outage.first; k < outage.second; ++k)  // frame k (from 1) is path[k], truth[k − 1]
      e2 += ((*path)[static_cast<std::size_t>(k)].pose.translation() - truth[static_cast<std::size_t>(k) - 1].translation()).squaredNorm();
    *most = lag.lagReport().max_window_poses;
    return std::sqrt(e2 / (outage.second - outage.first));
  };
  int most_clock = 0, most_waiting = 0;
  const double clock = run(0.0, &most_clock), waiting = run(20.0, &most_waiting);
  std::printf("RMS inside the outage: %.4f m on the clock, %.4f m waiting; most poses %d, %d\n", clock, waiting,
              most_clock, most_waiting);
  EXPECT_LT(waiting, 0.5 * clock);
  EXPECT_LE(most_clock, 3.0 / 0.1 + 2.0);
  EXPECT_GT(most_waiting, 3.0 / 0.1 + 2.0);
  EXPECT_LE(most_waiting, 20.0 / 0.1 + 2.0);
}

using test::detail;
using test::hasDetail;

TEST(SmootherFixedLag, TheSelfCalibrationDecidesItsHeadingDrift) {
  // Wrapped by the self-calibration (slam.self_calibrate), the fixed-lag smoother has no drift state
  // of its own: the test's batch solve decides the drift (it keeps it here, 0.02 rad/s reported on
  // top of every turn) and the frames come corrected. So the lagged trajectory is as good as on the
  // same drive without a drift (RMS 0.042 against 0.040 m; drift found 0.0193 rad/s), and without
  // the test — no drift state, nothing corrected — the 0.8 rad of drift over the drive leave it
  // ten times worse (0.418 m). Bounds 1.5× and 3× the clean run: tighter than issue 17's 2× on the
  // quirk the test is built for, and the uncorrected run must miss that 2× by a margin.
  const test::CircleDrive drifting{1.0, 0.02, false};
  const int steps = 400;
  auto rms = [&](const std::optional<std::vector<RevisedPose>>& path, const std::vector<Pose2>& truth) {
    double s2 = 0.0;
    for (int k = 0; k < steps; ++k)
      s2 += ((*path)[static_cast<std::size_t>(k) + 1].pose.translation() - truth[static_cast<std::size_t>(k)].translation()).squaredNorm();
    return std::sqrt(s2 / steps);
  };
  EstimatorSpec spec = circleSpec(3.0);
  spec.name = "smoother-fixed-lag";
  spec.smoother.select_heading_drift = true;  // the test's solve selects it
  spec.slam.bias.self_calibrate = AutoSwitch::kOn;
  spec.slam.bias.self_calibration_window_s = 20.0;
  std::unique_ptr<Estimator> calibrated = makeEstimator(spec);
  std::vector<Pose2> truth;
  const auto path = driveThrough(*calibrated, steps, 21, spec, [](int) {}, &truth, {0, 0}, drifting);
  ASSERT_TRUE(path);
  ASSERT_EQ(path->size(), static_cast<std::size_t>(steps) + 1);
  const EstimatorReport rep = calibrated->report();
  EXPECT_EQ(detail(rep, "self_calibration_drift_kept"), 1.0);
  const double b = detail(rep, "self_calibration_drift_radps");
  EXPECT_TRUE(std::isfinite(b));  // its accuracy shows in the trajectory below
  EXPECT_FALSE(hasDetail(rep, "heading_drift_radps"));  // the fixed-lag smoother's own state: none
  // (This solve reports no σ of the drift, so no residual drift state either: the quirk test
  // Inspect/SlamFiltersWithNoFlag covers the residual.)
  EXPECT_TRUE(std::isnan(detail(rep, "self_calibration_residual_drift_sigma_radps")));

  EstimatorSpec plain = spec;
  plain.slam.bias.self_calibrate = AutoSwitch::kOff;
  plain.smoother.estimate_heading_drift = false;
  SmootherFixedLag clean_run(plain), uncorrected(plain);
  std::vector<Pose2> clean_truth, drift_truth;
  const auto clean_path = driveThrough(clean_run, steps, 21, plain, [](int) {}, &clean_truth);
  const auto drift_path = driveThrough(uncorrected, steps, 21, plain, [](int) {}, &drift_truth, {0, 0}, drifting);
  ASSERT_TRUE(clean_path && drift_path);
  EXPECT_TRUE(hasDetail(SmootherFixedLag(spec).report(), "heading_drift_radps"));  // unwrapped, it has one
  const double with = rms(path, truth), clean = rms(clean_path, clean_truth), without = rms(drift_path, drift_truth);
  std::printf("calibrated %.4f m, no drift %.4f m, uncorrected %.4f m; drift %.5f rad/s\n", with, clean, without, b);
  EXPECT_LT(with, 1.5 * clean);
  EXPECT_GT(without, 3.0 * clean);
}

TEST(Smoother, FitsNoRangeScaleWhereTheRangesHaveNone) {
  // Unbiased ranges (σ 0.1 m), three unknown beacons, the range scale and offset estimated (the
  // model selection off, so they always are). The mean fitted scale over 12 drives must be 1 within
  // 4 of its own standard errors (the marginal σ it reports / √12). Weighing s·z + o by σ alone
  // let the fit shrink the noise with the scale: on the Blanco replica every one of 20 seeds fitted
  // 0.981–0.989 at σ ≈ 0.003 (rangeResidual in smoother_factors.h).
  EstimatorSpec spec = circleSpec(1000.0);
  spec.name = "smoother";
  spec.smoother.estimate_range_scale = true;
  spec.smoother.estimate_range_offset = true;
  const int n = 12;
  double sum = 0.0, sigma_sum = 0.0;
  for (int run = 0; run < n; ++run) {
    Smoother sm(spec);
    driveThrough(sm, 300, 100 + static_cast<std::uint64_t>(run), spec, [](int) {});
    double scale = std::nan(""), sigma = std::nan("");
    for (const auto& [name, v] : sm.solveReport().calibration)
      if (name == "range_scale") scale = v;
    for (const auto& [name, v] : sm.solveReport().calibration_sigma)
      if (name == "range_scale") sigma = v;
    ASSERT_TRUE(std::isfinite(scale) && std::isfinite(sigma) && sigma > 0.0) << "run " << run;
    sum += scale - 1.0;
    sigma_sum += sigma;
  }
  const double mean = sum / n, se = sigma_sum / n / std::sqrt(static_cast<double>(n));
  EXPECT_LT(std::abs(mean), 4.0 * se) << "mean scale error " << mean << ", standard error " << se;
}

TEST(SmootherFixedLag, TheSameRunGivesTheSameBitsWhereverItsMemoryLies) {
  // Ceres hands back a block's terms, and removes them, in the order of a hash set of their
  // addresses; the prior's sums and the problem's layout then depend on where the heap put the
  // terms, and the same run ended in other last digits now and then (Plaza1: 3 of 8 replays). Run
  // the same 3 s window over the same 300 frames four times, each after a different amount of
  // memory was taken and kept, so that the terms lie elsewhere each time: every estimate the same
  // to the bit.
  const EstimatorSpec spec = circleSpec(3.0);
  std::vector<std::vector<double>> ballast;
  std::optional<Estimate> first;
  for (int run = 0; run < 4; ++run) {
    for (int k = 0; k < 97 * (run + 1); ++k) ballast.emplace_back(static_cast<std::size_t>(1 + (k * 37) % 301), 0.0);
    SmootherFixedLag lag(spec);
    driveThrough(lag, 300, 11, spec, [](int) {});
    ASSERT_GT(lag.lagReport().poses_marginalized, 250);
    const Estimate e = lag.estimate();
    if (!first) {
      first = e;
      continue;
    }
    SCOPED_TRACE("run " + std::to_string(run));
    EXPECT_EQ(e.pose.x, first->pose.x);
    EXPECT_EQ(e.pose.y, first->pose.y);
    EXPECT_EQ(e.pose.theta, first->pose.theta);
    EXPECT_EQ(e.pose_cov, first->pose_cov);
    ASSERT_EQ(e.beacons.size(), first->beacons.size());
    for (std::size_t i = 0; i < e.beacons.size(); ++i) {
      EXPECT_EQ(e.beacons[i].mean, first->beacons[i].mean) << "beacon " << e.beacons[i].id.value;
      EXPECT_EQ(e.beacons[i].cov, first->beacons[i].cov) << "beacon " << e.beacons[i].id.value;
    }
  }
}

}  // namespace
}  // namespace rolab
