#include "estimator/ekf_localization.h"

#include <stdexcept>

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
  robot_radio_ = init.robot_radio;
  beacons_.clear();
  beacon_list_ = init.known_beacons;
  for (const auto& b : init.known_beacons) beacons_[b.id] = b.position;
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
  if (!filter_.updateRobotRange(state_, c - h, H, result))
    return false;
  state_.latest.push_back(z);
  return true;
}

StepResult EkfLocalization::process(const Frame& frame) {
  return filter_.process(state_, frame, [&](const RangeMeasurement& z, StepResult& r) { updateRange(z, r); });
}

Estimate EkfLocalization::estimate() const {
  Estimate e = state_.poseEstimate();
  for (const auto& b : beacon_list_) e.beacons.push_back({b.id, b.position, Mat2::Zero()});
  return e;
}

EstimatorReport EkfLocalization::report() const {
  EstimatorReport r;
  state_.reportNoise(r);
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
