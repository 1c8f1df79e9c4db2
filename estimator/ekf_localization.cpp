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
    : config_(config), name_(std::move(name)) {
  gate_chi2_ = config_.gate_probability >= 1.0 ? std::numeric_limits<double>::infinity()
                                                : chi2Quantile(config_.gate_probability, 1.0);
}

void EkfLocalization::reset(const EstimatorInit& init) {
  if (init.known_beacons.empty())
    throw std::invalid_argument(name_ + " needs known beacon positions (surveyed beacons)");
  time_s_ = init.time_s;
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
}

void EkfLocalization::predict(const Odometry& part, double fraction) {
  Mat3 F;
  Mat32 G;
  arcPredict(x_, part, &F, &G);
  // The whole frame's increment noise, shared out by this piece's time fraction, so the increment
  // noise summed over a frame does not depend on how the ranges split it.
  const Eigen::Vector2d sig = incrementSigma(config_.motion, frame_increment_, config_.motion_floor_m,
                                             config_.motion_floor_rad);
  const Eigen::Matrix2d Q = (sig.array().square() * fraction).matrix().asDiagonal();
  P_ = F * P_ * F.transpose() + G * Q * G.transpose();
}

void EkfLocalization::predictNoOdometry(double dt_s) {
  // A tag without odometry: position random walk; heading is unobservable from ranges alone and
  // irrelevant to them, so it only keeps a generous variance.
  const double q = config_.no_odometry_sigma_mps * dt_s;
  P_(0, 0) += q * q;
  P_(1, 1) += q * q;
  P_(2, 2) += dt_s * dt_s;
}

bool EkfLocalization::updateRange(const RangeMeasurement& z, StepResult& result) {
  const auto it = beacons_.find(z.to);
  if (z.link != LinkKind::kRobotToBeacon || it == beacons_.end()) {
    ++result.ranges_ignored;
    return false;
  }
  const Pose2 pose(x_(0), x_(1), x_(2));
  Jac13 H;
  const double h = RangeModel::range(pose, it->second, &H);
  if (RangeModel::isDegenerate(h)) {
    ++result.ranges_ignored;
    return false;
  }
  const double nu = RangeModel::corrected(z.range_m, config_.range) - h;
  const double R = config_.range_sigma_m * config_.range_sigma_m;
  const double S = (H * P_ * H.transpose())(0, 0) + R;
  const double nis = nu * nu / S;
  if (nis > gate_chi2_) {
    ++result.ranges_rejected;
    return false;
  }
  const Eigen::Vector3d K = P_ * H.transpose() / S;
  x_ += K * nu;
  x_(2) = wrapAngle(x_(2));
  const Mat3 IKH = Mat3::Identity() - K * H;
  P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();  // Joseph form: stays PD
  P_ = 0.5 * (P_ + P_.transpose());
  ++result.ranges_used;
  result.nis_sum += nis;
  latest_.push_back(z);
  return true;
}

StepResult EkfLocalization::process(const Frame& frame) {
  StepResult result;
  latest_.clear();
  frame_increment_ = frame.has_odometry ? frame.odometry : Odometry{};
  const double span = frame.time_s - time_s_;
  stepThroughFrame(
      frame, time_s_,
      [&](const Odometry& piece, double fraction) {
        if (frame.has_odometry) {
          predict(piece, fraction);
        } else {
          predictNoOdometry(span * fraction);
        }
      },
      [&](const RangeMeasurement& z) { updateRange(z, result); });
  time_s_ = frame.time_s;
  return result;
}

Estimate EkfLocalization::estimate() const {
  Estimate e;
  e.time_s = time_s_;
  e.pose = Pose2(x_(0), x_(1), x_(2));
  e.pose_cov = P_;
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
