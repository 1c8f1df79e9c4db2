# Djugash replica: a robot among ranging beacons in an open field (after Djugash, Singh, Kantor and
# Zhang, "Range-only SLAM for robots operating cooperatively with sensor networks", ICRA 2006, whose
# data became the CMU Plaza sets in tests/data/plaza1).
#
# What it exercises:
# - an open field (no walls): every link is line-of-sight;
# - beacon-to-beacon ranges (the beacons form a network; SLAM2, the improved map and MDS use them):
#   one beacon sends per slot (round robin), 1 Hz, TD.txt rows with the beacon as sender;
# - a path with corners where the robot stops, turns in place and waits (polygon path with dwell):
#   the Djugash virtual-node method takes these stops as extra nodes of the network;
# - radios that read long, like Plaza's (about 7 %): r = 1.07·d + noise, with a few multipath
#   outliers and range-dependent dropouts; the estimator corrects with range.scale = 1/1.07.
#
# Range model: r = max(0, 1.07·||b − p|| + 0.12·N(0,1) + excess), excess ~ Exp(1 m) with p = 0.02.
version: 1
name: djugash_replica
seed: 11
duration_s: 300.0         # [s] two laps
dt_s: 0.1                 # [s]
world:
  bounds: {min: [-25.0, -20.0], max: [25.0, 20.0]}   # [m]
robot:
  radio_id: 100
  start: {x: -15.0, y: -10.0, theta: 0.0}
  path:
    type: polygon           # stop at every corner, turn in place, wait dwell_s
    waypoints: [[15.0, -10.0], [15.0, 10.0], [0.0, 10.0], [0.0, 0.0], [-15.0, 0.0], [-15.0, -10.0]]
    loop: true
    dwell_s: 3.0            # [s]
  speed_mps: 0.8
  max_turn_rate_radps: 0.8
  max_accel_mps2: 0.5       # [m/s²]
  max_angular_accel_radps2: 1.5
beacons:
  - {id: 1, position: [-20.0, -15.0]}
  - {id: 2, position: [0.0, -16.0]}
  - {id: 3, position: [20.0, -14.0]}
  - {id: 4, position: [21.0, 4.0]}
  - {id: 5, position: [18.0, 16.0]}
  - {id: 6, position: [-2.0, 17.0]}
  - {id: 7, position: [-19.0, 14.0]}
  - {id: 8, position: [-21.0, -2.0]}
  - {id: 9, position: [7.0, 3.0]}
sensors:
  uwb:
    rate_hz: 4.0            # [Hz] ranging slots; round robin: each beacon about every 2.3 s
    polling: round_robin
    jitter_s: 0.02          # [s]
    sigma_m: 0.12
    scale: 1.07
    offset_m: 0.0
    max_range_m: 45.0
    multipath: {probability: 0.02, distribution: exponential, mean_m: 1.0}
    dropout: {probability_near: 0.05, probability_far: 0.4, exponent: 2.0}
    beacon_to_beacon: {enabled: true, rate_hz: 1.0, polling: round_robin}
odometry:
  alpha_dd: 0.02
  alpha_dt: 0.0
  alpha_tt: 0.02
  alpha_td: 0.005
  scale_error: 0.01         # wheels a little larger than the controller believes
estimators:
  - name: ekf-loc
    beacons_known: true
    range: {sigma_m: 0.15, scale: 0.934579, offset: 0.0}
    gate: {probability: 0.999}
    motion: {alpha_dd: 0.03, alpha_dt: 0.0, alpha_tt: 0.03, alpha_td: 0.01}
    # The paper's beacon initialization: a beacon leaves its grid with the grid's covariance
    # alone. rolab's default (true) also gives it the robot path's and the range calibration's
    # error it inherits, which makes EKF-SLAM consistent (scenarios/studies/consistency) but moves
    # this table: SLAM1 XTE 0.125 -> 0.147 m, beacons unaligned 0.213 -> 0.233 m (20 seeds).
    slam: {init_path_correlation: false}
output:
  width: 1280
  height: 720
  fps: 10
  every_n_steps: 5
