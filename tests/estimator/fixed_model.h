#pragma once
/// @file fixed_model.h
/// @brief Test helpers: the EKF family exactly as configured, for tests of the filter's algebra
/// against closed forms or of one bias state at a time.
#include "estimator/options.h"

namespace rolab::test {

/// `c` with the online noise adaptation off (range σ and odometry factors stay as configured).
inline EkfConfig asConfigured(EkfConfig c) {
  c.range_adaptation.enabled = false;
  c.adapt_motion = AutoSwitch::kOff;
  return c;
}

/// No bias state at all (ekf-loc's default is all three).
inline SensorBiasOptions noBias() {
  SensorBiasOptions b;
  b.estimate_range_scale = b.estimate_range_offset = b.estimate_heading_drift = AutoSwitch::kOff;
  return b;
}

}  // namespace rolab::test
