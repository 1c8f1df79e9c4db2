#include "estimator/ekf_localization.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "core/pose2.h"
#include "estimator/range_model.h"

namespace rolab {

EkfLocalization::EkfLocalization(const EkfConfig& config, std::string name)
    : EkfLocalization(config, SensorBiasOptions{}, std::move(name)) {}

EkfLocalization::EkfLocalization(const EkfConfig& config, const SensorBiasOptions& bias, std::string name)
    : filter_(config.resolved(true), bias.resolved(true)), name_(std::move(name)) {}

void EkfLocalization::reset(const EstimatorInit& init) {
  if (init.known_beacons.empty())
    throw std::invalid_argument(name_ + " needs known beacon positions (surveyed beacons)");
  state_ = filter_.start(init, restart_);
  reloc_ = Relocalizer(filter_.config().relocalization, filter_.config().range_sigma_m);
  robot_radio_ = init.robot_radio;
  beacons_.clear();
  beacon_list_ = init.known_beacons;
  for (const auto& b : init.known_beacons) beacons_[b.id] = b.position;
  records_.clear();
  frame_end_.clear();
  breaks_.clear();
  t0_ = init.time_s;
  if (filter_.config().smooth_trajectory) state_.rts = &records_;
}

bool EkfLocalization::updateRange(const RangeMeasurement& z, StepResult& result) {
  const auto it = beacons_.find(z.to);
  if (z.link != LinkKind::kRobotToBeacon || it == beacons_.end()) {
    ++result.ranges_ignored;
    return false;
  }
  const Pose2 pose(state_.x(0), state_.x(1), state_.x(2));
  Jac13 H_p;
  const double h = RangeModel::range(pose, it->second, &H_p);
  if (RangeModel::isDegenerate(h)) {
    ++result.ranges_ignored;
    return false;
  }
  std::vector<SparseEntry> H{{0, H_p(0)}, {1, H_p(1)}};
  const double c = state_.bias.corrected(z, state_.x, state_.P, &H);
  reloc_.addRange(z.time_s, pose.translation(), it->second, c);
  if (!filter_.updateRobotRange(state_, c - h, H, result))
    return false;
  state_.latest.push_back(z);
  return true;
}

StepResult EkfLocalization::process(const Frame& frame) {
  reloc_.beginFrame(state_.time_s, frame.time_s, frame.odometry, frame.has_odometry);
  const StepResult r =
      filter_.process(state_, frame, [&](const RangeMeasurement& z, StepResult& res) { updateRange(z, res); });
  if (const std::optional<Pose2> found = reloc_.check()) {
    if (state_.rts) breaks_[records_.size()] = {state_.x, state_.P};
    // Restart the pose from the search's answer with the uncertainty of its grid (the refined
    // grid's cell and heading step, widened 10×: it is a starting point, the ranges do the rest);
    // the biases keep their estimates, their correlation with the lost pose is dropped.
    const int n = static_cast<int>(state_.x.size());
    state_.x(0) = found->x;
    state_.x(1) = found->y;
    state_.x(2) = found->theta;
    state_.P.topRows(3).setZero();
    state_.P.leftCols(3).setZero();
    const double sxy = filter_.config().relocalization.grid_m, sth = 2.0 * M_PI / std::max(4, filter_.config().relocalization.headings);
    state_.P(0, 0) = state_.P(1, 1) = sxy * sxy;
    state_.P(2, 2) = sth * sth;
    for (int j = 0; j < state_.motion_noise.channels() && state_.motion_noise.enabled(); ++j) {
      state_.motion_noise.covarianceSensitivity(j, n).topRows(3).setZero();
      state_.motion_noise.covarianceSensitivity(j, n).leftCols(3).setZero();
      state_.motion_noise.meanSensitivity(j, n).head<3>().setZero();
    }
  }
  if (state_.rts) {
    frame_end_.emplace_back(frame.time_s, records_.size());
  }
  return r;
}

std::optional<std::vector<RevisedPose>> EkfLocalization::finish() {
  if (!state_.rts) return std::nullopt;
  // Backward over the predictions: the smoothed state after prediction k is the smoothed state
  // before prediction k + 1 (the updates between them do not move a smoothed estimate), restricted
  // to the states that existed then (bias pairs enter at the end of the state). Then
  //   C = P⁺ Tᵀ (P⁻)⁻¹,  x̂ = x⁺ + C (x̂_next − x⁻),  P̂ = P⁺ + C (P̂_next − P⁻) Cᵀ.
  const std::size_t K = records_.size();
  std::vector<Vec3> pose(K + 1);
  std::vector<Mat3> cov(K + 1);
  VecX xs = state_.x;
  MatX Ps = state_.P;
  pose[K] = xs.head<3>();
  cov[K] = Ps.topLeftCorner<3, 3>();
  for (std::size_t k = K; k-- > 0;) {
    const PredictRecord& r = records_[k];
    if (const auto b = breaks_.find(k + 1); b != breaks_.end()) {
      xs = b->second.first;  // a re-localization: the chain before it ends at the state it replaced
      Ps = b->second.second;
    }
    const int n = static_cast<int>(r.x_after.size());
    MatX T = MatX::Identity(n, n);
    T.topLeftCorner<3, 3>() = r.F;
    if (r.drift_index >= 0) T.block<3, 1>(0, r.drift_index) += r.Fb;
    const MatX C = r.P_after.ldlt().solve(T * r.P_before).transpose();
    VecX dx = xs.head(n) - r.x_after;
    dx(2) = wrapAngle(dx(2));
    const MatX dP = Ps.topLeftCorner(n, n) - r.P_after;
    xs = r.x_before + C * dx;
    Ps = r.P_before + C * dP * C.transpose();
    Ps = 0.5 * (Ps + Ps.transpose());
    pose[k] = xs.head<3>();
    cov[k] = Ps.topLeftCorner<3, 3>();
  }
  std::vector<RevisedPose> out;
  out.reserve(frame_end_.size() + 1);
  out.push_back({t0_, Pose2(pose[0](0), pose[0](1), pose[0](2)), cov[0]});
  for (const auto& [t, j] : frame_end_) out.push_back({t, Pose2(pose[j](0), pose[j](1), pose[j](2)), cov[j]});
  records_ = {};  // the records are the memory the option costs: freed, not kept for a second call
  frame_end_ = {};
  breaks_.clear();
  state_.rts = nullptr;
  return out;
}

Estimate EkfLocalization::estimate() const {
  Estimate e = state_.poseEstimate();
  for (const auto& b : beacon_list_) e.beacons.push_back({b.id, b.position, Mat2::Zero()});
  return e;
}

EstimatorReport EkfLocalization::report() const {
  EstimatorReport r;
  state_.reportNoise(r);
  filter_.reportGate(r);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto& times = reloc_.recoveryTimes();
  const bool on = filter_.config().relocalization.enabled;
  r.details.emplace_back("inconsistent_s", on ? reloc_.inconsistentSeconds() : nan);
  r.details.emplace_back("recoveries", on ? static_cast<double>(times.size()) : nan);
  r.details.emplace_back("recovery_first_s", times.empty() ? nan : times.front());
  r.details.emplace_back("recovery_last_s", times.empty() ? nan : times.back());
  if (!times.empty()) {
    std::string when;
    for (std::size_t i = 0; i < std::min<std::size_t>(times.size(), 5); ++i)
      when += (i ? ", " : "") + std::to_string(static_cast<long>(std::lround(times[i])));
    if (times.size() > 5) when += ", …";
    r.diagnostics.push_back("lost its track (the last " + std::to_string(static_cast<int>(filter_.config().relocalization.window_s)) +
                            " s of ranges disagreed with it) and re-localized " + std::to_string(times.size()) +
                            (times.size() == 1 ? " time" : " times") + " from the ranges, at t = " + when + " s");
  } else if (on && reloc_.inconsistentSeconds() >= std::max(60.0, 0.1 * reloc_.elapsedSeconds())) {
    // A few inconsistent windows are normal while the bias states converge (Plaza1: 18 s at the
    // start, before the 7 % range scale is learned); a minute, or a tenth of the run, is not.
    r.diagnostics.push_back("its ranges disagreed with its track for " +
                            std::to_string(static_cast<long>(std::lround(reloc_.inconsistentSeconds()))) +
                            " s in all, and no start explained them better");
  }
  return r;
}

BeliefSnapshot EkfLocalization::snapshot() const {
  BeliefSnapshot s;
  s.estimator = name_;
  s.estimate = estimate();
  s.latest_ranges = state_.latest;
  return s;
}

}  // namespace rolab
