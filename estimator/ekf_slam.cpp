#include "estimator/ekf_slam.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "estimator/range_model.h"
#include "estimator/replay.h"

namespace rolab {

EkfSlam::EkfSlam(const EkfConfig& ekf, const SlamOptions& slam, const SensorBiasOptions& bias, std::string name)
    : filter_(ekf.resolved(false), bias.resolved(false)), slam_(slam), bias_(bias.resolved(false)), name_(std::move(name)) {}

void EkfSlam::reset(const EstimatorInit& init) {
  init_ = init;
  kept_.clear();
  state_ = SlamState{filter_.start(init, restart_), {}, {}, {}};
  state_.nis_check = NisCheck(filter_.config().self_check);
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

void EkfSlam::addMapPrior(const std::vector<BeaconId>& ids, const VecX& mean, const MatX& cov) {
  std::vector<int> at;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const int k = static_cast<int>(2 * i);
    if (state_.beacons.contains(ids[i])) throw std::invalid_argument("EkfSlam::addMapPrior: a beacon already in the state");
    addBeaconPrior(ids[i], Gaussian2{mean.segment<2>(k), cov.block<2, 2>(k, k), 1.0});
    at.push_back(state_.beacons.at(ids[i]));
  }
  for (std::size_t i = 0; i < at.size(); ++i) {
    for (std::size_t j = 0; j < at.size(); ++j) {
      if (i != j) state_.P.block<2, 2>(at[i], at[j]) = cov.block<2, 2>(static_cast<int>(2 * i), static_cast<int>(2 * j));
    }
  }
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

void EkfSlam::correlateWithPath(const PendingBeacon& pending, const Vec2& b) {
  MatX& P = state_.P;
  const int n = static_cast<int>(state_.x.size()) - 2;  // the beacon just added
  // The beacon's error is a linear function of the errors of what its grid was built from, plus
  // the grid's own: e_b = L e_x + (independent part). L has two parts.
  MatX L = MatX::Zero(2, n);
  // The path: its error averaged over the grid's ranges, ē; the robot's now is ē plus what the
  // odometry added since, so Cov(ē, robot now) = P̄ and ē's regression on the state is
  // P̄ P_pp⁻¹ on the robot position. When ranges to other beacons have shrunk P_pp below P̄ since,
  // that regression would claim more than P̄ allows (a joint that is not positive semi-definite;
  // ekf-slam-b2b diverged to 14 m on djugash_replica): M is scaled down until M P_pp⁻¹ Mᵀ ≤ P̄.
  const Mat2 path_cov = pending.robot_cov_sum / pending.grid->ranges();
  const Mat2 P_pp = P.block<2, 2>(0, 0);
  const double lambda = Eigen::GeneralizedSelfAdjointEigenSolver<Mat2>(path_cov, P_pp).eigenvalues().maxCoeff();
  const Mat2 M = path_cov / std::sqrt(std::max(1.0, lambda));
  const Mat2 K = M * P_pp.inverse();
  L.leftCols<2>() = K;
  // The calibration: the grid's rings were drawn with the current range scale and offset, so a
  // scale error e_s moves every ring by z·e_s and the peak by ∂b/∂c·z·e_s, linearized at the peak
  // (weighted least squares over the rings the cap did not cut). Without this a beacon entered
  // certain of a position that holds only for today's scale, and the scale state could no longer
  // learn (EkfSlam.EstimatesAGlobalRangeScale: 0.971 for 0.952, 4σ = 0.005).
  const auto& rings = pending.grid->rings();
  const double cap = pending.grid->outlierNats();
  Mat2 N = Mat2::Zero();
  std::vector<Vec2> wu(rings.size(), Vec2::Zero());
  for (std::size_t i = 0; i < rings.size(); ++i) {
    const Vec2 d = b - rings[i].robot_xy;
    const double dist = d.norm();
    const double e = dist - rings[i].range_m;
    if (dist < 1e-9 || e * e * rings[i].inv2s2 >= cap) continue;
    const Vec2 u = d / dist;
    wu[i] = 2.0 * rings[i].inv2s2 * u;
    N += wu[i] * u.transpose();
  }
  if (std::abs(N.determinant()) > 1e-12 * N.squaredNorm()) {
    const Mat2 N_inv = N.inverse();
    for (std::size_t i = 0; i < rings.size() && i < pending.calibration.size(); ++i)
      for (const auto& entry : pending.calibration[i])
        if (entry.index < n) L.col(entry.index) -= N_inv * wu[i] * entry.value;  // ∂c/∂x = −entry
  }
  const MatX cross = L * P.topLeftCorner(n, n);
  const Mat2 own = path_cov - K * P_pp * K.transpose();  // the part of ē not seen in the state
  P.block(n, 0, 2, n) = cross;
  P.block(0, n, n, 2) = cross.transpose();
  P.block<2, 2>(n, n) += own + cross * L.transpose();
}

void EkfSlam::robotRange(const RangeMeasurement& z, StepResult& result) {
  VecX& x = state_.x;
  MatX& P = state_.P;
  const Vec2 p = x.head<2>();
  const int bi = beaconIndex(z.to);
  std::vector<SparseEntry> H;
  const double c = state_.bias.corrected(z, x, P, &H);
  if (bi < 0) {
    // Not yet mapped: accumulate in its grid with the robot's position uncertainty folded in
    // (its variation between the ranges; the part common to all of them is P̄ below).
    const double s2 = state_.range_noise.variance() + 0.5 * (P(0, 0) + P(1, 1));
    auto& pending = state_.pending[z.to];
    if (!pending.grid) {
      pending.grid = std::make_unique<BeaconGrid>(slam_, p, c, std::sqrt(s2));
    } else {
      pending.grid->addRange(p, c, std::sqrt(s2));
    }
    pending.robot_cov_sum += P.block<2, 2>(0, 0);
    pending.calibration.push_back(std::move(H));
    ++result.ranges_ignored;
    if (auto g = pending.grid->dominantPeak()) {
      addBeacon(z.to, *g);
      if (slam_.init_path_correlation) correlateWithPath(pending, g->mean);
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
  const double t0 = state_.time_s;
  StepResult step = filter_.process(state_, frame, [&](const RangeMeasurement& z, StepResult& result) {
    if (z.link == LinkKind::kRobotToBeacon) {
      robotRange(z, result);
    } else {
      beaconRange(z, result);
    }
  });
  // Inflate and continue (nis_check.h): the means stay, the robot pose's covariance widens by the
  // factor (its rows and columns by its square root, P ← D P D, so P stays positive semi-definite).
  if (const std::optional<double> factor = state_.nis_check.check(t0, frame.time_s)) {
    const double d = std::sqrt(*factor);
    state_.P.topRows(3) *= d;
    state_.P.leftCols(3) *= d;
  }
  return step;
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
  filter_.reportGate(r);
  state_.nis_check.report(r, "the pose covariance");
  return r;
}

BeliefSnapshot EkfSlam::snapshot() const {
  BeliefSnapshot s;
  s.estimator = name_;
  s.estimate = estimate();
  s.latest_ranges = state_.latest;
  for (const auto& b : s.estimate.beacons) s.beacons.push_back({b.id, {}, {Gaussian2{b.mean, b.cov, 1.0}}});
  for (const auto& [id, pending] : state_.pending) s.beacons.push_back({id, pending.grid->samples(2000), {}});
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
  // The beacons this filter mapped: the known ones are in the new pass's state from its reset.
  std::vector<BeaconId> mapped;
  for (const BeaconId id : state_.order)
    if (second.beaconIndex(id) < 0) mapped.push_back(id);
  if (mapped.empty()) return std::nullopt;  // nothing to place again: the one pass stands
  // The map prior (kMap): the first pass's map with its joint covariance, plus one shift of the
  // whole map, N(0, σ² I), common to every beacon. Why the shift only: the first pass fixed where
  // its map sits from the robot's dead-reckoned position when the first beacons entered, so an
  // odometry error before then (Plaza1: 0.8 m between 45 and 55 s, where the batch smoother is
  // 0.02 m off) moves the whole map and every later pose with it; from the start, with the map in
  // the state, the ranges place it again (Plaza1 stands 47 s at its start). The rotation is not
  // freed: while the robot stands its ranges cannot tell a rotation of the map about it, and the
  // first metres of motion would decide it alone (with the rotation free as well, σ 0.1 rad about
  // the map's centre: Plaza1 0.350 m path against 0.337, its 5 mrad/s drifted copy 0.526 against
  // 0.318, the simulated clean drive of tools/experiments/quirks.sh 0.459 against 0.164). Nor the
  // shape, which the whole first pass made.
  const bool whole = slam_.second_pass_prior == SecondPassPrior::kMap;
  const int m = static_cast<int>(mapped.size());
  VecX mean(2 * m);
  MatX cov = MatX::Zero(2 * m, 2 * m);
  const double var = slam_.second_pass_sigma_m * slam_.second_pass_sigma_m;
  for (int i = 0; i < m; ++i) {
    const int a = state_.beacons.at(mapped[static_cast<std::size_t>(i)]);
    mean.segment<2>(2 * i) = state_.x.segment<2>(a);
    for (int j = 0; j < m; ++j) {
      const int b = state_.beacons.at(mapped[static_cast<std::size_t>(j)]);
      if (whole) {
        cov.block<2, 2>(2 * i, 2 * j) = state_.P.block<2, 2>(a, b) + var * Mat2::Identity();
      } else if (i == j) {
        cov.block<2, 2>(2 * i, 2 * i) = var * Mat2::Identity();
      }
    }
  }
  second.addMapPrior(mapped, mean, cov);
  // The odometry noise the first pass fitted over the whole run, where the second starts (as the
  // RBPF's look-ahead, rbpf_slam.h): otherwise the frames before the first beacon, the ones that
  // place the map, are drawn with the α's again (Plaza1's turn factor ends at 0.07). Plaza1 with
  // no flag 0.367 / 0.394 → 0.337 / 0.349 m, with its profile 0.302 / 0.237 → 0.257 / 0.120 m; the
  // simulated clean drive 0.180 → 0.164 m. The range σ is not handed over as well: Plaza1 0.314 m
  // with it, but that drive 0.182 m.
  if (state_.motion_noise.enabled()) second.state_.motion_noise = state_.motion_noise.fitOnly();
  std::vector<RevisedPose> revised = replayFrames(second, log());
  // Take the second pass's state whole (configuration stays: slam_.passes = 2, the filter's as given).
  state_ = std::move(second.state_);
  kept_.clear();
  kept_.shrink_to_fit();
  return revised;
}

}  // namespace rolab
