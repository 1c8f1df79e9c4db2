# A benign localization scenario for consistency studies: an open 16 m x 12 m yard (no walls, so no
# NLOS), four surveyed beacons at the corners, UWB ranges at 5 Hz with Gaussian noise (sigma 0.1 m,
# no bias, no outliers, no dropouts) and odometry with the alpha-model noise. The filter's range
# sigma and motion alphas equal the simulator's, so the EKF's pose NEES should be chi-square with
# 3 degrees of freedom up to linearization error (the robot turns at corners, ranges are >= 2 m).
version: 1
name: benign_loc
seed: 1
duration_s: 20.0          # [s] one lap of the square at 1 m/s
dt_s: 0.1                 # [s]
world:
  bounds: {min: [-8.0, -6.0], max: [8.0, 6.0]}
robot:
  radio_id: 100
  start: {x: -4.0, y: -3.0, theta: 0.0}
  path:
    type: polygon         # stop at each corner and turn in place
    waypoints: [[4.0, -3.0], [4.0, 3.0], [-4.0, 3.0], [-4.0, -3.0]]
    loop: true
  speed_mps: 1.0
  max_turn_rate_radps: 1.0
beacons:
  - {id: 1, position: [-7.0, -5.0]}
  - {id: 2, position: [7.0, -5.0]}
  - {id: 3, position: [7.0, 5.0]}
  - {id: 4, position: [-7.0, 5.0]}
sensors:
  uwb: {rate_hz: 5.0, sigma_m: 0.1, max_range_m: 40.0}
odometry: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
estimators:
  - name: ekf-loc
    beacons_known: true
    # The filter exactly as configured: a consistency study tests this noise model, which the
    # online adaptation (range.adapt_sigma, motion.adapt) would re-fit, and there is no sensor
    # bias here for the bias states (on by default in ekf-loc) to find.
    range: {sigma_m: 0.1, adapt_sigma: false}
    gate: {probability: 0.999}
    motion: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01, adapt: false}
    slam: {estimate_range_scale: false, estimate_range_offset: false, estimate_heading_drift: false}
output:
  video: false
