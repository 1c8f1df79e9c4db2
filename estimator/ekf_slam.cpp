#include "estimator/ekf_slam.h"

#include <cmath>
#include <limits>

#include "core/chi2.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"
#include "estimator/replay.h"

namespace rolab {

EkfSlam::EkfSlam(const EkfConfig& ekf, const EkfSlamConfig& slam, std::string name)
    : ekf_(ekf), slam_(slam), name_(std::move(name)), bias_(slam, ekf.range) {
  gate_chi2_ = ekf_.gate_probability >= 1.0 ? std::numeric_limits<double>::infinity()
                                             : chi2Quantile(ekf_.gate_probability, 1.0);
}

void EkfSlam::reset(const EstimatorInit& init) {
  init_ = init;
  kept_.clear();
  time_s_ = init.time_s;
  x_ = VecX::Zero(3);
  P_ = MatX::Zero(3, 3);
  x_ << init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta;
  P_ = init.initial_cov;
  P_(0, 0) += ekf_.initial_sigma_xy_m * ekf_.initial_sigma_xy_m;
  P_(1, 1) += ekf_.initial_sigma_xy_m * ekf_.initial_sigma_xy_m;
  P_(2, 2) += ekf_.initial_sigma_theta_rad * ekf_.initial_sigma_theta_rad;
  bias_.reset(x_, P_, restart_);
  beacons_.clear();
  order_.clear();
  pending_.clear();
  latest_.clear();
  for (const auto& b : init.known_beacons) addBeacon(b.id, Gaussian2{b.position, Mat2::Identity() * 1e-6, 1.0});
}

int EkfSlam::beaconIndex(BeaconId id) const {
  const auto it = beacons_.find(id);
  return it == beacons_.end() ? -1 : it->second;
}

void EkfSlam::addBeaconPrior(BeaconId id, const Gaussian2& g) {
  if (beacons_.contains(id)) return;
  pending_.erase(id);
  addBeacon(id, g);
}

void EkfSlam::addBeacon(BeaconId id, const Gaussian2& g) {
  const int n = static_cast<int>(x_.size());
  x_.conservativeResize(n + 2);
  x_.segment<2>(n) = g.mean;
  P_.conservativeResize(n + 2, n + 2);
  P_.rightCols<2>().setZero();
  P_.bottomRows<2>().setZero();
  P_.block<2, 2>(n, n) = g.cov;
  beacons_[id] = n;
  order_.push_back(id);
}

void EkfSlam::predict(const Odometry& piece, double fraction) {
  const Eigen::Vector2d sig = incrementSigma(ekf_.motion, frame_increment_, ekf_.motion_floor_m, ekf_.motion_floor_rad);
  const Mat2 Q = (sig.array().square() * fraction).matrix().asDiagonal();
  predictPose(x_, P_, piece, Q, span_s_ * fraction, bias_.driftIndex(), bias_.driftWalk());
}


bool EkfSlam::update(double nu, const std::vector<SparseEntry>& H, double R, StepResult& result) {
  const std::optional<double> nis = sparseUpdate(x_, P_, nu, H, R, gate_chi2_);
  if (!nis) {
    ++result.ranges_rejected;
    return false;
  }
  ++result.ranges_used;
  result.nis_sum += *nis;
  return true;
}

void EkfSlam::robotRange(const RangeMeasurement& z, StepResult& result) {
  const Vec2 p = x_.head<2>();
  const int bi = beaconIndex(z.to);
  std::vector<SparseEntry> H;
  const double c = bias_.corrected(z, x_, P_, &H);
  if (bi < 0) {
    // Not yet mapped: accumulate in its grid with the robot's position uncertainty folded in.
    const double s2 = ekf_.range_sigma_m * ekf_.range_sigma_m + 0.5 * (P_(0, 0) + P_(1, 1));
    auto& grid = pending_[z.to];
    if (!grid) {
      grid = std::make_unique<BeaconGrid>(slam_, p, c, std::sqrt(s2));
    } else {
      grid->addRange(p, c, std::sqrt(s2));
    }
    ++result.ranges_ignored;
    if (auto g = grid->dominantPeak()) {
      addBeacon(z.to, *g);
      pending_.erase(z.to);
    }
    return;
  }
  const Pose2 pose(x_(0), x_(1), x_(2));
  Jac13 H_p;
  Jac12 H_b;
  const double h = RangeModel::range(pose, x_.segment<2>(bi), &H_p, &H_b);
  if (RangeModel::isDegenerate(h)) {
    ++result.ranges_ignored;
    return;
  }
  H.push_back({0, H_p(0)});
  H.push_back({1, H_p(1)});
  H.push_back({bi, H_b(0)});
  H.push_back({bi + 1, H_b(1)});
  if (update(c - h, H, ekf_.range_sigma_m * ekf_.range_sigma_m, result)) latest_.push_back(z);
}

void EkfSlam::beaconRange(const RangeMeasurement& z, StepResult& result) {
  const int a = beaconIndex(z.from), b = beaconIndex(z.to);
  if (!slam_.beacon_to_beacon || a < 0 || b < 0 || a == b) {
    ++result.ranges_ignored;
    return;
  }
  std::vector<SparseEntry> H;
  const double c = bias_.corrected(z, x_, P_, &H);
  Jac12 H_a, H_b;
  const double h = RangeModel::range(Vec2(x_.segment<2>(a)), Vec2(x_.segment<2>(b)), &H_a, &H_b);
  if (RangeModel::isDegenerate(h)) {
    ++result.ranges_ignored;
    return;
  }
  H.push_back({a, H_a(0)});
  H.push_back({a + 1, H_a(1)});
  H.push_back({b, H_b(0)});
  H.push_back({b + 1, H_b(1)});
  if (update(c - h, H, slam_.b2b_sigma_m * slam_.b2b_sigma_m, result)) latest_.push_back(z);
}

StepResult EkfSlam::process(const Frame& frame) {
  if (slam_.passes == 2) kept_.push_back(frame);
  StepResult result;
  latest_.clear();
  frame_increment_ = frame.has_odometry ? frame.odometry : Odometry{};
  const double span = frame.time_s - time_s_;
  span_s_ = span;
  stepThroughFrame(
      frame, time_s_,
      [&](const Odometry& piece, double fraction) {
        if (frame.has_odometry) {
          predict(piece, fraction);
        } else {
          addNoOdometryNoise(P_, ekf_.no_odometry_sigma_mps, span, fraction);
        }
      },
      [&](const RangeMeasurement& z) {
        if (z.link == LinkKind::kRobotToBeacon) {
          robotRange(z, result);
        } else {
          beaconRange(z, result);
        }
      });
  time_s_ = frame.time_s;
  if (frame.has_odometry) {
    bias_.observeStandstill(
        x_, P_, frame, span,
        incrementSigma(ekf_.motion, frame.odometry, ekf_.motion_floor_m, ekf_.motion_floor_rad)(1), gate_chi2_);
  }
  return result;
}

Estimate EkfSlam::estimate() const {
  Estimate e;
  e.time_s = time_s_;
  e.pose = Pose2(x_(0), x_(1), x_(2));
  e.pose_cov = P_.topLeftCorner<3, 3>();
  for (const BeaconId id : order_) {
    const int i = beacons_.at(id);
    e.beacons.push_back({id, x_.segment<2>(i), P_.block<2, 2>(i, i)});
  }
  return e;
}

BeliefSnapshot EkfSlam::snapshot() const {
  BeliefSnapshot s;
  s.estimator = name_;
  s.estimate = estimate();
  s.latest_ranges = latest_;
  for (const auto& b : s.estimate.beacons) s.beacons.push_back({b.id, {}, {Gaussian2{b.mean, b.cov, 1.0}}});
  for (const auto& [id, grid] : pending_) s.beacons.push_back({id, grid->samples(2000), {}});
  return s;
}

std::optional<std::vector<RevisedPose>> EkfSlam::finish() {
  if (slam_.passes != 2) return std::nullopt;
  EkfSlamConfig one = slam_;
  one.passes = 1;
  // The calibration states (when estimated) restart from the first pass's values.
  EkfSlam second(ekf_, one, name_);
  second.setCalibrationRestart(calibrations());
  second.reset(init_);
  const double var = slam_.second_pass_sigma_m * slam_.second_pass_sigma_m;
  for (const BeaconId id : order_) {
    if (second.beaconIndex(id) >= 0) continue;  // a known beacon, already in its state
    second.addBeaconPrior(id, Gaussian2{x_.segment<2>(beacons_.at(id)), var * Mat2::Identity(), 1.0});
  }
  std::vector<RevisedPose> revised = replayFrames(second, kept_);
  // Take the second pass's state (configuration stays: slam_.passes = 2, ekf_ as given).
  time_s_ = second.time_s_;
  x_ = std::move(second.x_);
  P_ = std::move(second.P_);
  bias_ = std::move(second.bias_);
  beacons_ = std::move(second.beacons_);
  order_ = std::move(second.order_);
  pending_ = std::move(second.pending_);
  latest_ = std::move(second.latest_);
  kept_.clear();
  kept_.shrink_to_fit();
  return revised;
}

}  // namespace rolab
