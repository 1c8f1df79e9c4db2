#pragma once
/// @file ekf_mds.h
/// @brief Djugash et al. 2006's "virtual nodes" method, "ekf-mds": MDS self-localization of the
/// beacon network with the robot's corners as extra nodes, used to initialize EKF-SLAM.
///
/// Until the map is initialized the robot is dead-reckoned (motion_model.h, α-model covariance)
/// and every frame is kept. A corner (virtual node) is a stop: at least slam.mds_stop_min_s of frames
/// whose odometry moves the robot less than slam.mds_stop_max_speed_mps (turning in place is allowed).
/// The node sits at the dead-reckoned position of the stop; its distance to a beacon is the mean
/// corrected range (RangeModel::corrected) heard during the stop. Consecutive corners are joined
/// by the dead-reckoned distance between them (odometry drift over one leg is small; longer links
/// are not used); beacons by the mean of their corrected beacon-to-beacon ranges.
/// At each new corner with at least slam.mds_min_corners localized corners: cliques of ≥ 4 nodes are
/// solved with classical MDS and patched together (mds.h, patchCliqueMaps); the patched map is
/// brought into the odometry frame by the rigid fit (reflection allowed) of its corners onto their
/// dead-reckoned positions; the fit must have an RMS below slam.mds_max_fit_rms_m. Then every localized
/// beacon enters an EKF-SLAM (ekf_slam.h, with beacon-to-beacon ranges) with covariance
/// σ² I, σ = max(slam.mds_init_sigma_m, fit RMS), and the EKF replays the kept frames from the start.
/// Beacons MDS did not localize (or heard later) are initialized by the EKF's grid as in SLAM1.
/// If no corner set ever qualifies, finish() runs the same EKF from the start with grid
/// initialization only (so the method degrades to SLAM2) and says so in initialization().
///
/// finish() returns the EKF's trajectory over all frames (the online estimate before the
/// initialization was dead reckoning).
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "estimator/ekf_slam.h"
#include "estimator/options.h"
#include "estimator/replay.h"

namespace rolab {

class EkfMds final : public Estimator {
 public:
  EkfMds(const EkfConfig& ekf, const SlamOptions& slam, const SensorBiasOptions& bias, const MdsOptions& mds,
         std::string name = "ekf-mds");

  std::string name() const override { return name_; }
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;
  std::optional<std::vector<RevisedPose>> finish() override;

  struct Initialization {
    bool done = false;
    int corners = 0;            ///< corners found when it happened (or at the end)
    int localized_beacons = 0;  ///< beacons MDS placed
    double time_s = 0.0;        ///< [s] frame time of the initialization
    double fit_rms_m = 0.0;     ///< [m] corners' fit onto dead reckoning
    std::string message;        ///< why not, when not done
  };
  const Initialization& initialization() const { return init_report_; }

 private:
  struct Corner {
    Vec2 position = Vec2::Zero();            // dead-reckoned
    std::map<BeaconId, std::pair<double, int>> ranges;  // sum of corrected ranges, count
  };
  void deadReckon(const Frame& frame);
  void closeStop();
  bool tryInitialize();
  void startEkf(const std::map<BeaconId, Gaussian2>& priors);

  EkfConfig ekf_;
  SlamOptions slam_;
  SensorBiasOptions bias_;
  MdsOptions mds_;
  std::string name_;
  EstimatorInit init_;
  // Every frame before initialization (and after it, with slam.passes = 2: the EKF's second pass
  // replays this log).
  FrameLog frames_;
  // Before initialization.
  double time_s_ = 0.0;
  Vec3 dr_ = Vec3::Zero();
  Mat3 dr_cov_ = Mat3::Identity();
  double still_s_ = 0.0;     // [s] duration of the current stop so far
  Corner stop_;              // ranges of the current stop
  std::vector<Corner> corners_;
  std::map<std::pair<BeaconId, BeaconId>, std::pair<double, int>> b2b_;  // sum, count (a < b)
  // After.
  std::unique_ptr<EkfSlam> ekf_slam_;
  std::vector<RevisedPose> trajectory_;  // the EKF's, from the initial estimate on
  Initialization init_report_;
  std::vector<RangeMeasurement> latest_;
};

}  // namespace rolab
