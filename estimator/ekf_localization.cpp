#include "estimator/ekf_localization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/chi2.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"

namespace rolab {

EkfLocalization::EkfLocalization(const EkfConfig& config, std::string name)
    : EkfLocalization(config, EkfSlamConfig{}, std::move(name)) {}

EkfLocalization::EkfLocalization(const EkfConfig& config, const EkfSlamConfig& bias, std::string name)
    : config_(config), name_(std::move(name)), bias_(bias, config.range) {
  gate_chi2_ = config_.gate_probability >= 1.0 ? std::numeric_limits<double>::infinity()
                                                : chi2Quantile(config_.gate_probability, 1.0);
}

void EkfLocalization::reset(const EstimatorInit& init) {
  if (init.known_beacons.empty())
    throw std::invalid_argument(name_ + " needs known beacon positions (surveyed beacons)");
  time_s_ = init.time_s;
  x_ = VecX::Zero(3);
  x_ << init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta;
  P_ = init.initial_cov;
  P_(0, 0) += config_.initial_sigma_xy_m * config_.initial_sigma_xy_m;
  P_(1, 1) += config_.initial_sigma_xy_m * config_.initial_sigma_xy_m;
  P_(2, 2) += config_.initial_sigma_theta_rad * config_.initial_sigma_theta_rad;
  robot_radio_ = init.robot_radio;
  beacons_.clear();
  beacon_list_ = init.known_beacons;
  for (const auto& b : init.known_beacons) beacons_[b.id] = b.position;
  latest_.clear();
  bias_.reset(x_, P_, restart_);
}

void EkfLocalization::predict(const Odometry& part, double fraction) {
  // The whole frame's increment noise, shared out by this piece's time fraction, so the increment
  // noise summed over a frame does not depend on how the ranges split it.
  const Eigen::Vector2d sig = incrementSigma(config_.motion, frame_increment_, config_.motion_floor_m,
                                             config_.motion_floor_rad);
  const Mat2 Q = (sig.array().square() * fraction).matrix().asDiagonal();
  predictPose(x_, P_, part, Q, span_s_ * fraction, bias_.driftIndex(), bias_.driftWalk());
}


bool EkfLocalization::updateRange(const RangeMeasurement& z, StepResult& result) {
  const auto it = beacons_.find(z.to);
  if (z.link != LinkKind::kRobotToBeacon || it == beacons_.end()) {
    ++result.ranges_ignored;
    return false;
  }
  const Pose2 pose(x_(0), x_(1), x_(2));
  Jac13 H_p;
  const double h = RangeModel::range(pose, it->second, &H_p);
  if (RangeModel::isDegenerate(h)) {
    ++result.ranges_ignored;
    return false;
  }
  std::vector<SparseEntry> H{{0, H_p(0)}, {1, H_p(1)}};
  const double c = bias_.corrected(z, x_, P_, &H);
  const std::optional<double> nis =
      sparseUpdate(x_, P_, c - h, H, config_.range_sigma_m * config_.range_sigma_m, gate_chi2_);
  if (!nis) {
    ++result.ranges_rejected;
    return false;
  }
  ++result.ranges_used;
  result.nis_sum += *nis;
  latest_.push_back(z);
  return true;
}

StepResult EkfLocalization::process(const Frame& frame) {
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
          addNoOdometryNoise(P_, config_.no_odometry_sigma_mps, span, fraction);
        }
      },
      [&](const RangeMeasurement& z) { updateRange(z, result); });
  time_s_ = frame.time_s;
  if (frame.has_odometry) {
    bias_.observeStandstill(
        x_, P_, frame, span,
        incrementSigma(config_.motion, frame.odometry, config_.motion_floor_m, config_.motion_floor_rad)(1),
        gate_chi2_);
  }
  return result;
}

Estimate EkfLocalization::estimate() const {
  Estimate e;
  e.time_s = time_s_;
  e.pose = Pose2(x_(0), x_(1), x_(2));
  e.pose_cov = P_.topLeftCorner<3, 3>();
  for (const auto& b : beacon_list_) e.beacons.push_back({b.id, b.position, Mat2::Zero()});
  return e;
}

BeliefSnapshot EkfLocalization::snapshot() const {
  BeliefSnapshot s;
  s.estimator = name_;
  s.estimate = estimate();
  s.latest_ranges = latest_;
  return s;
}

}  // namespace rolab
