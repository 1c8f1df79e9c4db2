# rolab dataset profile of tests/data/labyrinth-uwb, written by `rolab calibrate` from the odometry and the ranges
# alone: the batch smoother over 233 frames, 233 range terms, unknown beacons (the ground truth gives
# the start pose only). `rolab replay DATASET` reads it as DATASET/rolab.yaml.
range:
  # scale, offset: none needed, the smoother dropped its range calibration states (BIC: 2 x cost gain 4.00314 below 10.9021)
  sigma_m: 0.0821524  # [m] EM fit of a Gaussian + uniform mixture to the range residuals; outlier share 0.034075
  adapt_sigma: auto  # the filters fit sigma online as by default, from sigma_m
motion:
  adapt: auto  # the EKF methods fit the odometry noise online as by default, from these alphas
  # alpha_dd, alpha_dt: not fitted (needs --beacons-known: without surveyed beacons the odometry's
  # distance is the map's only reference of scale)
  alpha_tt: 0.0204247  # start value x sqrt(1.04292), the variance factor of its turn noise (redundancy 2.08581)
  alpha_td: 0.0102124  # start value x sqrt(1.04292), the variance factor of its turn noise (redundancy 2.08581)
slam:
  estimate_heading_drift: false  # the smoother dropped its heading-rate drift (BIC: 2 x cost gain 1.28428 below ln(n) = 6.14419)
smoother:
  lateral_slip_per_m: 0  # the data did not ask for more than the nominal sideways slip; the smoother dropped it
  estimate_heading_drift: false  # as slam.estimate_heading_drift
