#include "estimator/ekf_localization.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/chi2.h"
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
  // Constant-curvature arc: the chord has length d·sinc(dθ/2) along θ + dθ/2. Unlike the plain
  // midpoint model, arcs compose exactly, so splitting a frame at range times moves the mean not
  // at all.
  const double d = part.distance_m, dth = part.dtheta_rad;
  const double half = 0.5 * dth;
  const bool tiny = std::abs(half) < 1e-6;
  const double sinc = tiny ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  // d(sinc(u))/du, series near 0
  const double dsinc = tiny ? -half / 3.0 : (std::cos(half) - sinc) / half;
  const double chord = d * sinc;
  const double m = x_(2) + half;
  const double c = std::cos(m), s = std::sin(m);
  x_(0) += chord * c;
  x_(1) += chord * s;
  x_(2) = wrapAngle(x_(2) + dth);

  // Noise of the whole frame's increment, shared out by the time fraction of this piece, so the
  // increment noise (in d, dθ) summed over a frame does not depend on how it was split.
  const auto& a = config_.motion;
  const double D = std::abs(frame_increment_.distance_m), T = std::abs(frame_increment_.dtheta_rad);
  const double sd = std::max(a.alpha_dd * D + a.alpha_dt * T, config_.motion_floor_m);
  const double st = std::max(a.alpha_tt * T + a.alpha_td * D, config_.motion_floor_rad);
  Mat3 F = Mat3::Identity();
  F(0, 2) = -chord * s;
  F(1, 2) = chord * c;
  Eigen::Matrix<double, 3, 2> G;
  const double dchord_dth = 0.5 * d * dsinc;
  G << sinc * c, dchord_dth * c - 0.5 * chord * s,  //
      sinc * s, dchord_dth * s + 0.5 * chord * c,   //
      0.0, 1.0;
  const Eigen::Matrix2d Q = Eigen::Vector2d(sd * sd * fraction, st * st * fraction).asDiagonal();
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
  const double t0 = time_s_, t1 = frame.time_s;
  const double span = t1 - t0;
  frame_increment_ = frame.has_odometry ? frame.odometry : Odometry{};
  double done = 0.0;  // fraction of the frame already predicted
  auto advanceTo = [&](double t) {
    const double f = span > 0.0 ? std::clamp((t - t0) / span, 0.0, 1.0) : 1.0;
    if (f <= done) return;
    const double piece = f - done;
    if (frame.has_odometry) {
      predict({frame_increment_.distance_m * piece, frame_increment_.dtheta_rad * piece}, piece);
    } else {
      predictNoOdometry(span * piece);
    }
    done = f;
  };
  for (const auto& z : frame.ranges) {
    advanceTo(z.time_s);
    updateRange(z, result);
  }
  advanceTo(t1);
  time_s_ = t1;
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
