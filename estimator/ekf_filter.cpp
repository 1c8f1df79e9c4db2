#include "estimator/ekf_filter.h"

#include <limits>

#include "core/chi2.h"
#include "core/pose2.h"

namespace rolab {

Estimate EkfState::poseEstimate() const {
  Estimate e;
  e.time_s = time_s;
  e.pose = Pose2(x(0), x(1), x(2));
  e.pose_cov = P.topLeftCorner<3, 3>();
  return e;
}

EkfFilter::EkfFilter(const EkfConfig& config, const SensorBiasOptions& bias)
    : config_(config),
      bias_(bias),
      gate_chi2_(config.gate_probability >= 1.0 ? std::numeric_limits<double>::infinity()
                                                 : chi2Quantile(config.gate_probability, 1.0)) {}

EkfState EkfFilter::start(const EstimatorInit& init, const std::map<CalibrationKey, RangeCalibration>& restart) const {
  EkfState s;
  s.time_s = init.time_s;
  s.x = VecX::Zero(3);
  s.x << init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta;
  s.P = init.initial_cov;
  s.P(0, 0) += config_.initial_sigma_xy_m * config_.initial_sigma_xy_m;
  s.P(1, 1) += config_.initial_sigma_xy_m * config_.initial_sigma_xy_m;
  s.P(2, 2) += config_.initial_sigma_theta_rad * config_.initial_sigma_theta_rad;
  s.bias = SensorBias(bias_, config_.range);
  s.bias.reset(s.x, s.P, restart);
  return s;
}

bool EkfFilter::update(EkfState& s, double nu, const std::vector<SparseEntry>& H, double R, StepResult& result) const {
  const std::optional<double> nis = sparseUpdate(s.x, s.P, nu, H, R, gate_chi2_);
  if (!nis) {
    ++result.ranges_rejected;
    return false;
  }
  ++result.ranges_used;
  result.nis_sum += *nis;
  return true;
}

void EkfFilter::predict(EkfState& s, const Odometry& piece, double fraction, const Odometry& frame_increment,
                      double span_s) const {
  // The whole frame's increment noise, shared out by this piece's time fraction, so the increment
  // noise summed over a frame does not depend on how the ranges split it.
  const Eigen::Vector2d sig =
      incrementSigma(config_.motion, frame_increment, config_.motion_floor_m, config_.motion_floor_rad);
  const Mat2 Q = (sig.array().square() * fraction).matrix().asDiagonal();
  predictPose(s.x, s.P, piece, Q, span_s * fraction, s.bias.driftIndex(), s.bias.driftWalk());
}

void EkfFilter::observeStandstill(EkfState& s, const Frame& frame, double span_s) const {
  s.bias.observeStandstill(
      s.x, s.P, frame, span_s,
      incrementSigma(config_.motion, frame.odometry, config_.motion_floor_m, config_.motion_floor_rad)(1), gate_chi2_);
}

}  // namespace rolab
