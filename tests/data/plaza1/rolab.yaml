# rolab dataset profile of tests/data/plaza1, written by `rolab calibrate` from the odometry and the ranges
# alone: the batch smoother over 9657 frames, 3529 range terms, unknown beacons (the ground truth gives
# the start pose only). `rolab replay DATASET` reads it as DATASET/rolab.yaml.
range:
  scale: 0.936393  # smoother range scale state, ±0.000961706 (1 sigma)
  offset: -0.0189552  # [m] smoother range offset state, ±0.093513 (1 sigma)
  sigma_m: 0.528381  # [m] EM fit of a Gaussian + uniform mixture to the range residuals; outlier share 0.001
  adapt_sigma: auto  # the filters fit sigma online as by default, from sigma_m
motion:
  adapt: auto  # the EKF methods fit the odometry noise online as by default, from these alphas
  # alpha_dd, alpha_dt: not fitted (needs --beacons-known: without surveyed beacons the odometry's
  # distance is the map's only reference of scale)
  alpha_tt: 0.0138561  # start value x sqrt(0.479981), the variance factor of its turn noise (redundancy 38.8458)
  alpha_td: 0.00692807  # start value x sqrt(0.479981), the variance factor of its turn noise (redundancy 38.8458)
slam:
  estimate_heading_drift: false  # the smoother dropped its heading-rate drift (BIC: 2 x cost gain 0.0800546 below ln(n) = 9.48691)
smoother:
  lateral_slip_per_m: 0.12494  # [m/m] nominal x sqrt(1.561), the variance factor of the sideways slip (redundancy 80.1112); the filters' alpha-model has no slip term
  test_slip: false  # the slip was tested here and kept
  estimate_heading_drift: false  # as slam.estimate_heading_drift
