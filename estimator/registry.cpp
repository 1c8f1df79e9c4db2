#include "estimator/registry.h"

#include <stdexcept>

#include "estimator/ekf_improved_map.h"
#include "estimator/ekf_localization.h"
#include "estimator/ekf_mds.h"
#include "estimator/ekf_slam.h"
#include "estimator/rbpf_slam.h"
#include "estimator/self_calibration.h"
#include "estimator/smoother.h"
#include "estimator/smoother_fixed_lag.h"

namespace rolab {

namespace {

/// An estimator fed frames whose turns are corrected by a known heading-rate drift
/// (motion.heading_drift_radps): dθ − b·Δt, Δt the time since the previous frame (the reset's
/// time for the first). Everything else is the wrapped estimator's.
class TurnDriftCorrected final : public Estimator {
 public:
  TurnDriftCorrected(std::unique_ptr<Estimator> inner, double drift_radps) : inner_(std::move(inner)), drift_(drift_radps) {}
  std::string name() const override { return inner_->name(); }
  void reset(const EstimatorInit& init) override {
    last_time_s_ = init.time_s;
    inner_->reset(init);
  }
  StepResult process(const Frame& frame) override {
    const double span = frame.time_s - last_time_s_;
    last_time_s_ = frame.time_s;
    return inner_->process(withTurnDriftTakenOff(frame, drift_, span));
  }
  Estimate estimate() const override { return inner_->estimate(); }
  BeliefSnapshot snapshot() const override { return inner_->snapshot(); }
  std::optional<std::vector<RevisedPose>> finish() override { return inner_->finish(); }
  EstimatorReport report() const override { return inner_->report(); }

 private:
  std::unique_ptr<Estimator> inner_;
  double drift_;
  double last_time_s_ = 0.0;
};

}  // namespace

std::unique_ptr<Estimator> makeEstimator(const EstimatorSpec& spec) {
  // A known drift is taken off the frames once, here, and the estimator inside (and whatever it
  // builds from its spec: a self-calibration's restart, a smoother's first guess) sees none.
  if (spec.ekf.heading_drift_radps != 0.0) {
    EstimatorSpec inner = spec;
    inner.ekf.heading_drift_radps = 0.0;
    return std::make_unique<TurnDriftCorrected>(makeEstimator(inner), spec.ekf.heading_drift_radps);
  }
  const std::string label = spec.label.empty() ? spec.name : spec.label;
  const EkfSlamConfig& s = spec.slam;
  if (selfCalibrates(spec)) return std::make_unique<SelfCalibratingFilter>(spec);
  // An RBPF with its odometry EKF restarts once after the window even with nothing to calibrate
  // (estimator/self_calibration.h), so its particles draw the window with the noise fitted over it.
  if (looksAhead(spec)) return std::make_unique<SelfCalibratingFilter>(spec, false);
  if (spec.name == "ekf-loc") return std::make_unique<EkfLocalization>(spec.ekf, s.bias, label);
  if (spec.name == "ekf-slam" || spec.name == "ekf-slam-b2b") {
    SlamOptions slam = s.slam;
    slam.beacon_to_beacon = spec.name == "ekf-slam-b2b";
    return std::make_unique<EkfSlam>(spec.ekf, slam, s.bias, label);
  }
  if (spec.name == "ekf-improved-map") return std::make_unique<EkfImprovedMap>(spec.ekf, s.slam, s.bias, s.improved_map, label);
  if (spec.name == "ekf-mds") return std::make_unique<EkfMds>(spec.ekf, s.slam, s.bias, s.mds, label);
  if (spec.name == "smoother") {
    if (spec.smoother.init_filter == "smoother") throw std::invalid_argument("smoother.init_filter cannot be the smoother itself");
    return std::make_unique<Smoother>(spec);
  }
  if (spec.name == "smoother-fixed-lag") {
    if (spec.smoother.init_filter == "smoother" || spec.smoother.init_filter == "smoother-fixed-lag")
      throw std::invalid_argument("smoother.init_filter must name a filter, not a smoother");
    return std::make_unique<SmootherFixedLag>(spec);
  }
  if (spec.name == "rbpf") return std::make_unique<RbpfSlam>(spec.ekf, spec.rbpf, s.bias, label, s.slam);
  throw std::invalid_argument("unknown estimator '" + spec.name + "'");
}

}  // namespace rolab
