#include "estimator/ekf_slam.h"

#include <cmath>
#include <limits>

#include "core/chi2.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"

namespace rolab {

EkfSlam::EkfSlam(const EkfConfig& ekf, const EkfSlamConfig& slam, std::string name)
    : ekf_(ekf), slam_(slam), name_(std::move(name)) {
  gate_chi2_ = ekf_.gate_probability >= 1.0 ? std::numeric_limits<double>::infinity()
                                             : chi2Quantile(ekf_.gate_probability, 1.0);
}

void EkfSlam::reset(const EstimatorInit& init) {
  init_ = init;
  kept_.clear();
  time_s_ = init.time_s;
  int n = 3;
  scale_index_ = slam_.estimate_range_scale ? n++ : -1;
  offset_index_ = slam_.estimate_range_offset ? n++ : -1;
  drift_index_ = slam_.estimate_heading_drift ? n++ : -1;
  x_ = VecX::Zero(n);
  P_ = MatX::Zero(n, n);
  x_.head<3>() << init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta;
  P_.topLeftCorner<3, 3>() = init.initial_cov;
  P_(0, 0) += ekf_.initial_sigma_xy_m * ekf_.initial_sigma_xy_m;
  P_(1, 1) += ekf_.initial_sigma_xy_m * ekf_.initial_sigma_xy_m;
  P_(2, 2) += ekf_.initial_sigma_theta_rad * ekf_.initial_sigma_theta_rad;
  if (scale_index_ >= 0) {
    x_(scale_index_) = ekf_.range.scale;
    P_(scale_index_, scale_index_) = slam_.range_scale_sigma * slam_.range_scale_sigma;
  }
  if (offset_index_ >= 0) {
    x_(offset_index_) = ekf_.range.offset_m;
    P_(offset_index_, offset_index_) = slam_.range_offset_sigma_m * slam_.range_offset_sigma_m;
  }
  if (drift_index_ >= 0) P_(drift_index_, drift_index_) = slam_.heading_drift_sigma_radps * slam_.heading_drift_sigma_radps;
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

RangeCalibration EkfSlam::calibration() const {
  RangeCalibration c = ekf_.range;
  if (scale_index_ >= 0) c.scale = x_(scale_index_);
  if (offset_index_ >= 0) c.offset_m = x_(offset_index_);
  return c;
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
  Vec3 pose = x_.head<3>();
  Mat3 F;
  Mat32 G;
  const Eigen::Vector2d sig = incrementSigma(ekf_.motion, frame_increment_, ekf_.motion_floor_m, ekf_.motion_floor_rad);
  const Eigen::Matrix2d Q = (sig.array().square() * fraction).matrix().asDiagonal();
  const int n = static_cast<int>(x_.size());
  if (drift_index_ >= 0) {
    // The turn is dθ − ω_b·Δt; the drift enters the pose like the turn does, times −Δt. With T the
    // transition (robot rows [F … Fb …], the rest identity): P' = T P Tᵀ + G Q Gᵀ, where the new
    // robot rows M = F·P(0:3, :) + Fb·P(d, :) give P'(0:3, j≥3) = M(:, j) and
    // P'(0:3, 0:3) = M(:, 0:3) Fᵀ + M(:, d) Fbᵀ + G Q Gᵀ.
    const double dt = span_s_ * fraction;
    const int d = drift_index_;
    arcPredict(pose, Odometry{piece.distance_m, piece.dtheta_rad - x_(d) * dt}, &F, &G);
    x_.head<3>() = pose;
    const Vec3 Fb = -dt * G.col(1);
    const MatX M = F * P_.topRows(3) + Fb * P_.row(d);
    const Mat3 top = M.leftCols(3) * F.transpose() + M.col(d) * Fb.transpose() + G * Q * G.transpose();
    P_.topRows(3) = M;
    P_.leftCols(3) = M.transpose();
    P_.topLeftCorner<3, 3>() = 0.5 * (top + top.transpose());
    P_(d, d) += slam_.heading_drift_walk_radps * slam_.heading_drift_walk_radps * dt;
    return;
  }
  arcPredict(pose, piece, &F, &G);
  x_.head<3>() = pose;
  // Only the robot rows and columns change: O(n) instead of a full F P Fᵀ.
  P_.topLeftCorner<3, 3>() = F * P_.topLeftCorner<3, 3>() * F.transpose() + G * Q * G.transpose();
  if (n > 3) {
    P_.topRightCorner(3, n - 3) = F * P_.topRightCorner(3, n - 3);
    P_.bottomLeftCorner(n - 3, 3) = P_.topRightCorner(3, n - 3).transpose();
  }
}

void EkfSlam::predictNoOdometry(double dt_s) {
  const double q = ekf_.no_odometry_sigma_mps * dt_s;
  P_(0, 0) += q * q;
  P_(1, 1) += q * q;
  P_(2, 2) += dt_s * dt_s;
}

double EkfSlam::correctedRange(double z, std::vector<Entry>* H) const {
  const RangeCalibration c = calibration();
  // g = h − (s·z + o): the calibration states enter with −z and −1.
  if (scale_index_ >= 0) H->push_back({scale_index_, -z});
  if (offset_index_ >= 0) H->push_back({offset_index_, -1.0});
  return RangeModel::corrected(z, c);
}

bool EkfSlam::update(double nu, const std::vector<Entry>& H, double R, StepResult& result) {
  const int n = static_cast<int>(x_.size());
  // PHt = P Hᵀ (n), S = H P Hᵀ + R, all from the few non-zero entries of H.
  VecX PHt = VecX::Zero(n);
  for (const auto& e : H) PHt += P_.col(e.index) * e.value;
  double S = R;
  for (const auto& e : H) S += e.value * PHt(e.index);
  const double nis = nu * nu / S;
  if (!(nis <= gate_chi2_)) {
    ++result.ranges_rejected;
    return false;
  }
  const VecX K = PHt / S;
  x_ += K * nu;
  x_(2) = wrapAngle(x_(2));
  // Joseph form (I−KH)P(I−KH)ᵀ + KRKᵀ = P − K(HP) − (HP)ᵀKᵀ + K(HPHᵀ + R)Kᵀ, with HP = PHtᵀ:
  // O(n²) and it keeps P symmetric positive semi-definite even when K is not exactly optimal.
  P_.noalias() -= K * PHt.transpose();
  P_.noalias() -= PHt * K.transpose();
  P_.noalias() += (S * K) * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  ++result.ranges_used;
  result.nis_sum += nis;
  return true;
}

void EkfSlam::robotRange(const RangeMeasurement& z, StepResult& result) {
  const Vec2 p = x_.head<2>();
  const int bi = beaconIndex(z.to);
  std::vector<Entry> H;
  const double c = correctedRange(z.range_m, &H);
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
  std::vector<Entry> H;
  const double c = correctedRange(z.range_m, &H);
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
          predictNoOdometry(span * fraction);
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
  if (drift_index_ >= 0 && frame.has_odometry && span > 0.0 &&
      std::abs(frame.odometry.distance_m) < slam_.still_max_speed_mps * span &&
      std::abs(frame.odometry.dtheta_rad) < slam_.still_max_turn_radps * span) {
    // Standing still: the true turn is 0, so the reported rate measures the drift.
    const double sigma_theta =
        incrementSigma(ekf_.motion, frame.odometry, ekf_.motion_floor_m, ekf_.motion_floor_rad)(1);
    StepResult scratch;  // not a range: keep it out of the range counts and NIS
    update(frame.odometry.dtheta_rad / span - x_(drift_index_), {{drift_index_, 1.0}},
           std::pow(sigma_theta / span, 2), scratch);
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
  EkfConfig ekf = ekf_;
  // The calibration states (when estimated) restart from the first pass's values.
  ekf.range = calibration();
  EkfSlam second(ekf, one, name_);
  second.reset(init_);
  const double var = slam_.second_pass_sigma_m * slam_.second_pass_sigma_m;
  for (const BeaconId id : order_) {
    if (second.beaconIndex(id) >= 0) continue;  // a known beacon, already in its state
    second.addBeaconPrior(id, Gaussian2{x_.segment<2>(beacons_.at(id)), var * Mat2::Identity(), 1.0});
  }
  std::vector<RevisedPose> revised;
  revised.reserve(kept_.size() + 1);
  const auto push = [&revised](const Estimate& e) { revised.push_back({e.time_s, e.pose, e.pose_cov}); };
  push(second.estimate());
  for (const Frame& f : kept_) {
    second.process(f);
    push(second.estimate());
  }
  // Take the second pass's state (configuration stays: slam_.passes = 2, ekf_ as given).
  time_s_ = second.time_s_;
  x_ = std::move(second.x_);
  P_ = std::move(second.P_);
  scale_index_ = second.scale_index_;
  offset_index_ = second.offset_index_;
  drift_index_ = second.drift_index_;
  beacons_ = std::move(second.beacons_);
  order_ = std::move(second.order_);
  pending_ = std::move(second.pending_);
  latest_ = std::move(second.latest_);
  kept_.clear();
  kept_.shrink_to_fit();
  return revised;
}

}  // namespace rolab
