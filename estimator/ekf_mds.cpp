#include "estimator/ekf_mds.h"

#include <algorithm>
#include <cmath>

#include "core/align2d.h"
#include "estimator/mds.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"
#include "estimator/replay.h"

namespace rolab {

EkfMds::EkfMds(const EkfConfig& ekf, const SlamOptions& slam, const SensorBiasOptions& bias, const MdsOptions& mds,
               std::string name)
    : ekf_(ekf.resolved(false)), slam_(slam), bias_(bias.resolved(false)), mds_(mds), name_(std::move(name)) {
  slam_.beacon_to_beacon = true;
}

void EkfMds::reset(const EstimatorInit& init) {
  init_ = init;
  frames_.clear();
  time_s_ = init.time_s;
  dr_ = Vec3(init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta);
  dr_cov_ = init.initial_cov;
  still_s_ = 0.0;
  stop_ = {};
  corners_.clear();
  b2b_.clear();
  ekf_slam_.reset();
  trajectory_.clear();
  trajectory_.push_back({init.time_s, init.initial_pose, init.initial_cov});
  init_report_ = {};
  latest_.clear();
}

void EkfMds::deadReckon(const Frame& frame) {
  const double dt = frame.time_s - time_s_;
  time_s_ = frame.time_s;
  if (!frame.has_odometry) {
    // No odometry: the pose stays, its uncertainty grows as the no-odometry walk of the EKFs.
    const double s = ekf_.no_odometry_sigma_mps * std::max(dt, 0.0);
    dr_cov_ += Vec3(s * s, s * s, std::max(dt, 0.0)).asDiagonal().toDenseMatrix();
    still_s_ = 0.0;
    return;
  }
  Mat3 F;
  Mat32 G;
  arcPredict(dr_, frame.odometry, &F, &G);
  const Eigen::Vector2d sig = incrementSigma(ekf_.motion, frame.odometry, ekf_.motion_floor_m, ekf_.motion_floor_rad);
  dr_cov_ = F * dr_cov_ * F.transpose() + G * sig.array().square().matrix().asDiagonal() * G.transpose();
  const bool standing = dt > 0.0 && std::abs(frame.odometry.distance_m) < mds_.mds_stop_max_speed_mps * dt;
  if (standing) {
    still_s_ += dt;
  } else {
    closeStop();
  }
}

// A stop ends (the robot moves again): if it was long enough and heard a beacon, it is a corner.
void EkfMds::closeStop() {
  const bool was_corner = still_s_ >= mds_.mds_stop_min_s && !stop_.ranges.empty();
  if (was_corner) corners_.push_back(stop_);
  still_s_ = 0.0;
  stop_ = {};
  if (was_corner && !ekf_slam_) tryInitialize();
}

StepResult EkfMds::process(const Frame& frame) {
  latest_ = frame.ranges;
  if (ekf_slam_) {
    if (slam_.passes == 2) frames_.push_back(frame);  // the EKF's second pass replays frames_
    const StepResult r = ekf_slam_->process(frame);
    const Estimate e = ekf_slam_->estimate();
    trajectory_.push_back({e.time_s, e.pose, e.pose_cov});
    return r;
  }
  frames_.push_back(frame);
  deadReckon(frame);
  StepResult result;
  const RangeCalibration& cal = ekf_.range;
  for (const RangeMeasurement& z : frame.ranges) {
    if (!std::isfinite(z.range_m)) {
      ++result.ranges_ignored;
      continue;
    }
    const double c = RangeModel::corrected(z.range_m, cal);
    if (z.link == LinkKind::kBeaconToBeacon) {
      const auto key = z.from < z.to ? std::make_pair(z.from, z.to) : std::make_pair(z.to, z.from);
      auto& [sum, n] = b2b_[key];
      sum += c;
      ++n;
      ++result.ranges_used;
    } else if (z.from == init_.robot_radio) {
      if (still_s_ > 0.0) {
        auto& [sum, n] = stop_.ranges[z.to];
        stop_.position = dr_.head<2>();
        sum += c;
        ++n;
      }
      ++result.ranges_used;
    } else {
      ++result.ranges_ignored;
    }
  }
  // When a corner just closed inside deadReckon() and the map initialized, the EKF has replayed
  // every kept frame, this one included; later frames go to it directly.
  return result;
}

bool EkfMds::tryInitialize() {
  init_report_.corners = static_cast<int>(corners_.size());
  if (static_cast<int>(corners_.size()) < mds_.mds_min_corners) {
    init_report_.message = "fewer corners than slam.mds_min_corners";
    return false;
  }
  // Nodes: beacons (in id order) then corners.
  std::vector<BeaconId> beacons;
  for (const Corner& c : corners_) {
    for (const auto& [id, s] : c.ranges) beacons.push_back(id);
  }
  for (const auto& [pair, s] : b2b_) {
    beacons.push_back(pair.first);
    beacons.push_back(pair.second);
  }
  std::sort(beacons.begin(), beacons.end());
  beacons.erase(std::unique(beacons.begin(), beacons.end()), beacons.end());
  const int nb = static_cast<int>(beacons.size());
  const int n = nb + static_cast<int>(corners_.size());
  const auto beaconNode = [&beacons](BeaconId id) {
    return static_cast<int>(std::lower_bound(beacons.begin(), beacons.end(), id) - beacons.begin());
  };
  std::vector<NodeDistance> d;
  for (std::size_t k = 0; k < corners_.size(); ++k) {
    const int node = nb + static_cast<int>(k);
    for (const auto& [id, s] : corners_[k].ranges) d.push_back({node, beaconNode(id), s.first / s.second});
    if (k > 0) d.push_back({node - 1, node, (corners_[k].position - corners_[k - 1].position).norm()});
  }
  for (const auto& [pair, s] : b2b_) d.push_back({beaconNode(pair.first), beaconNode(pair.second), s.first / s.second});
  const DistanceMatrices m = buildDistanceMatrices(n, d);
  const PatchResult patch = patchCliqueMaps(m.distance, m.weight);
  if (!patch.ok) {
    init_report_.message = "MDS patching: " + patch.message;
    return false;
  }
  std::vector<int> corner_rows, beacon_rows;
  for (const int i : patch.localized) (i >= nb ? corner_rows : beacon_rows).push_back(i);
  if (static_cast<int>(corner_rows.size()) < mds_.mds_min_corners || beacon_rows.empty()) {
    init_report_.message = "the patched map holds too few corners or no beacon";
    return false;
  }
  MatX src(corner_rows.size(), 2), dst(corner_rows.size(), 2);
  for (std::size_t r = 0; r < corner_rows.size(); ++r) {
    src.row(static_cast<Eigen::Index>(r)) = patch.points.row(corner_rows[r]);
    dst.row(static_cast<Eigen::Index>(r)) = corners_[static_cast<std::size_t>(corner_rows[r] - nb)].position.transpose();
  }
  const Rigid2d fit = fitRigid2d(src, dst, /*allow_reflection=*/true);
  if (fit.degenerate || fit.rms_m > mds_.mds_max_fit_rms_m) {
    init_report_.message = fit.degenerate ? "corners collinear: the fit is not unique" : "corner fit RMS above slam.mds_max_fit_rms_m";
    return false;
  }
  const double sigma = std::max(mds_.mds_init_sigma_m, fit.rms_m);
  std::map<BeaconId, Gaussian2> priors;
  for (const int i : beacon_rows) {
    const Vec2 p = fit.R * patch.points.row(i).transpose() + fit.t;
    priors[beacons[static_cast<std::size_t>(i)]] = Gaussian2{p, sigma * sigma * Mat2::Identity(), 1.0};
  }
  init_report_.done = true;
  init_report_.localized_beacons = static_cast<int>(priors.size());
  init_report_.time_s = time_s_;
  init_report_.fit_rms_m = fit.rms_m;
  init_report_.message.clear();
  startEkf(priors);
  return true;
}

// The EKF from the start, with the MDS beacons in its state, over every kept frame.
void EkfMds::startEkf(const std::map<BeaconId, Gaussian2>& priors) {
  ekf_slam_ = std::make_unique<EkfSlam>(ekf_, slam_, bias_, name_);
  EstimatorInit init = init_;
  init.known_beacons.clear();
  ekf_slam_->replayFrom(&frames_);  // slam.passes = 2: frames_ stays the one log
  ekf_slam_->reset(init);
  for (const auto& [id, g] : priors) ekf_slam_->addBeaconPrior(id, g);
  trajectory_.resize(1);  // the initial pose stays; the rest is the EKF's
  appendReplay(*ekf_slam_, frames_, trajectory_);
  if (slam_.passes != 2) {
    frames_.clear();
    frames_.shrink_to_fit();
  }
}

Estimate EkfMds::estimate() const {
  if (ekf_slam_) return ekf_slam_->estimate();
  Estimate e;
  e.time_s = time_s_;
  e.pose = Pose2(dr_(0), dr_(1), dr_(2));
  e.pose_cov = dr_cov_;
  return e;
}

BeliefSnapshot EkfMds::snapshot() const {
  if (ekf_slam_) {
    BeliefSnapshot s = ekf_slam_->snapshot();
    s.estimator = name_;
    return s;
  }
  BeliefSnapshot s;
  s.estimator = name_;
  s.estimate = estimate();
  s.latest_ranges = latest_;
  return s;
}

std::optional<std::vector<RevisedPose>> EkfMds::finish() {
  if (!ekf_slam_) {
    closeStop();  // a run that ends standing still ends on a corner
  }
  if (!ekf_slam_) {
    if (init_report_.message.empty()) init_report_.message = "no corner set qualified";
    startEkf({});  // SLAM2 with grid initialization only
  }
  // slam.passes = 2: the EKF's second pass over every frame (frames_ holds them all: the early
  // ones startEkf replayed, and every later one).
  if (auto second = ekf_slam_->finish()) return second;
  return trajectory_;
}

}  // namespace rolab
