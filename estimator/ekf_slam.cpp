#include "estimator/ekf_slam.h"

#include <cmath>

#include "estimator/range_model.h"
#include "estimator/replay.h"

namespace rolab {

EkfSlam::EkfSlam(const EkfConfig& ekf, const SlamOptions& slam, const SensorBiasOptions& bias, std::string name)
    : filter_(ekf.resolved(false), bias.resolved(false)), slam_(slam), bias_(bias.resolved(false)), name_(std::move(name)) {}

void EkfSlam::reset(const EstimatorInit& init) {
  init_ = init;
  kept_.clear();
  state_ = SlamState{filter_.start(init, restart_), {}, {}, {}};
  for (const auto& b : init.known_beacons) addBeacon(b.id, Gaussian2{b.position, Mat2::Identity() * 1e-6, 1.0});
}

int EkfSlam::beaconIndex(BeaconId id) const {
  const auto it = state_.beacons.find(id);
  return it == state_.beacons.end() ? -1 : it->second;
}

void EkfSlam::addBeaconPrior(BeaconId id, const Gaussian2& g) {
  if (state_.beacons.contains(id)) return;
  state_.pending.erase(id);
  addBeacon(id, g);
}

void EkfSlam::addBeacon(BeaconId id, const Gaussian2& g) {
  VecX& x = state_.x;
  MatX& P = state_.P;
  const int n = static_cast<int>(x.size());
  x.conservativeResize(n + 2);
  x.segment<2>(n) = g.mean;
  P.conservativeResize(n + 2, n + 2);
  P.rightCols<2>().setZero();
  P.bottomRows<2>().setZero();
  P.block<2, 2>(n, n) = g.cov;
  state_.beacons[id] = n;
  state_.order.push_back(id);
}

void EkfSlam::robotRange(const RangeMeasurement& z, StepResult& result) {
  VecX& x = state_.x;
  MatX& P = state_.P;
  const Vec2 p = x.head<2>();
  const int bi = beaconIndex(z.to);
  std::vector<SparseEntry> H;
  const double c = state_.bias.corrected(z, x, P, &H);
  if (bi < 0) {
    // Not yet mapped: accumulate in its grid with the robot's position uncertainty folded in.
    const double s2 = state_.range_noise.variance() + 0.5 * (P(0, 0) + P(1, 1));
    auto& grid = state_.pending[z.to];
    if (!grid) {
      grid = std::make_unique<BeaconGrid>(slam_, p, c, std::sqrt(s2));
    } else {
      grid->addRange(p, c, std::sqrt(s2));
    }
    ++result.ranges_ignored;
    if (auto g = grid->dominantPeak()) {
      addBeacon(z.to, *g);
      state_.pending.erase(z.to);
    }
    return;
  }
  const Pose2 pose(x(0), x(1), x(2));
  Jac13 H_p;
  Jac12 H_b;
  const double h = RangeModel::range(pose, x.segment<2>(bi), &H_p, &H_b);
  if (RangeModel::isDegenerate(h)) {
    ++result.ranges_ignored;
    return;
  }
  H.push_back({0, H_p(0)});
  H.push_back({1, H_p(1)});
  H.push_back({bi, H_b(0)});
  H.push_back({bi + 1, H_b(1)});
  if (filter_.updateRobotRange(state_, c - h, H, result)) state_.latest.push_back(z);
}

void EkfSlam::beaconRange(const RangeMeasurement& z, StepResult& result) {
  const int a = beaconIndex(z.from), b = beaconIndex(z.to);
  if (!slam_.beacon_to_beacon || a < 0 || b < 0 || a == b) {
    ++result.ranges_ignored;
    return;
  }
  VecX& x = state_.x;
  std::vector<SparseEntry> H;
  const double c = state_.bias.corrected(z, x, state_.P, &H);
  Jac12 H_a, H_b;
  const double h = RangeModel::range(Vec2(x.segment<2>(a)), Vec2(x.segment<2>(b)), &H_a, &H_b);
  if (RangeModel::isDegenerate(h)) {
    ++result.ranges_ignored;
    return;
  }
  H.push_back({a, H_a(0)});
  H.push_back({a + 1, H_a(1)});
  H.push_back({b, H_b(0)});
  H.push_back({b + 1, H_b(1)});
  if (filter_.update(state_, c - h, H, slam_.b2b_sigma_m * slam_.b2b_sigma_m, result)) state_.latest.push_back(z);
}

StepResult EkfSlam::process(const Frame& frame) {
  if (slam_.passes == 2 && !shared_log_) kept_.push_back(frame);
  return filter_.process(state_, frame, [&](const RangeMeasurement& z, StepResult& result) {
    if (z.link == LinkKind::kRobotToBeacon) {
      robotRange(z, result);
    } else {
      beaconRange(z, result);
    }
  });
}

Estimate EkfSlam::estimate() const {
  Estimate e = state_.poseEstimate();
  for (const BeaconId id : state_.order) {
    const int i = state_.beacons.at(id);
    e.beacons.push_back({id, state_.x.segment<2>(i), state_.P.block<2, 2>(i, i)});
  }
  return e;
}

EstimatorReport EkfSlam::report() const {
  EstimatorReport r;
  state_.reportNoise(r);
  return r;
}

BeliefSnapshot EkfSlam::snapshot() const {
  BeliefSnapshot s;
  s.estimator = name_;
  s.estimate = estimate();
  s.latest_ranges = state_.latest;
  for (const auto& b : s.estimate.beacons) s.beacons.push_back({b.id, {}, {Gaussian2{b.mean, b.cov, 1.0}}});
  for (const auto& [id, grid] : state_.pending) s.beacons.push_back({id, grid->samples(2000), {}});
  return s;
}

std::optional<std::vector<RevisedPose>> EkfSlam::finish() {
  if (slam_.passes != 2) return std::nullopt;
  SlamOptions one = slam_;
  one.passes = 1;
  // The calibration states (when estimated) restart from the first pass's values.
  EkfSlam second(filter_.config(), one, bias_, name_);
  second.setCalibrationRestart(calibrations());
  second.reset(init_);
  const double var = slam_.second_pass_sigma_m * slam_.second_pass_sigma_m;
  for (const BeaconId id : state_.order) {
    if (second.beaconIndex(id) >= 0) continue;  // a known beacon, already in its state
    second.addBeaconPrior(id, Gaussian2{state_.x.segment<2>(state_.beacons.at(id)), var * Mat2::Identity(), 1.0});
  }
  std::vector<RevisedPose> revised = replayFrames(second, log());
  // Take the second pass's state whole (configuration stays: slam_.passes = 2, the filter's as given).
  state_ = std::move(second.state_);
  kept_.clear();
  kept_.shrink_to_fit();
  return revised;
}

}  // namespace rolab
