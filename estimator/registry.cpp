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

std::unique_ptr<Estimator> makeEstimator(const EstimatorSpec& spec) {
  const std::string label = spec.label.empty() ? spec.name : spec.label;
  const EkfSlamConfig& s = spec.slam;
  if (selfCalibrates(spec)) return std::make_unique<SelfCalibratingFilter>(spec);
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
  if (spec.name == "rbpf") return std::make_unique<RbpfSlam>(spec.ekf, spec.rbpf, s.bias, label);
  throw std::invalid_argument("unknown estimator '" + spec.name + "'");
}

}  // namespace rolab
