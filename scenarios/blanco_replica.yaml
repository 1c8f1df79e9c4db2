# Blanco replica: the synthetic experiment of Blanco, González, Fernández-Madrigal, "A Pure
# Probabilistic Approach to Range-Only SLAM" (ICRA 2008), section 4.2: a robot drives a circular
# path while ranging 15 beacons whose positions it does not know (range-only SLAM).
#
# Path: a circle of radius 5 m around the origin, approximated by 16 waypoints (22.5° apart) driven
# counter-clockwise in a loop at 0.4 m/s, starting on the circle at (5, 0) heading north; one lap is
# 31.4 m, about 79 s. 80 s in all.
# Sensing: 160 UWB ranging cycles (2 Hz, the 160 time steps of Blanco et al. 2008), σ = 0.1 m, to every beacon
# within 8 m, so beacons enter the map at different times as in the paper's "Added #k" marks; the
# beacon ids are the paper's 0..14. Odometry: the usual α-model, one increment per 0.1 s frame
# (800 frames; 5 per ranging cycle). The frames are short because the simulator moves the robot
# along its heading and then turns it in each step while the estimators drive arcs: at 0.5 s steps
# that difference alone rotates the dead-reckoned path by dθ/2 = 0.02 rad (0.13 m ATE), at 0.1 s by
# 0.004 rad (0.03 m).
# Estimators: rbpf with unknown beacons (beacons_known: false), 100 particles, once with Monte-Carlo
# rings (rbpf-mc, the paper's method) and once with rings of Gaussians (rbpf-sog), on the same frames.
# Errors are meaningful unaligned: the map frame is fixed by the known start pose.
#
#   build/bin/rolab run scenarios/blanco_replica.yaml --no-video
#   -> estimates/rbpf-mc_beacon_errors.csv, estimates/rbpf-sog_beacon_errors.csv: beacon errors over
#      time (one column per beacon); metrics.json: beacon_rmse_m, beacon_rmse_aligned_m,
#      beacon_nees_mean, ms_per_step_mean per estimator.
version: 1
name: blanco_replica
seed: 1
duration_s: 80.0          # [s] 160 ranging cycles
dt_s: 0.1                 # [s] simulation / odometry step = one frame
world:
  bounds: {min: [-11.0, -11.0], max: [11.0, 11.0]}   # [m]
robot:
  radio_id: 100
  start: {x: 5.0, y: 0.0, theta: 1.5707963267948966}   # [m, m, rad] on the circle, heading north
  path:
    waypoints: [[4.619, 1.913], [3.536, 3.536], [1.913, 4.619], [0.000, 5.000], [-1.913, 4.619],
                [-3.536, 3.536], [-4.619, 1.913], [-5.000, 0.000], [-4.619, -1.913], [-3.536, -3.536],
                [-1.913, -4.619], [0.000, -5.000], [1.913, -4.619], [3.536, -3.536], [4.619, -1.913],
                [5.000, 0.000]]
    loop: true
  speed_mps: 0.4
  max_turn_rate_radps: 1.0
  waypoint_tolerance_m: 0.3
beacons:
  - {id: 0, position: [-7.5, 6.0]}
  - {id: 1, position: [-2.0, 8.0]}
  - {id: 2, position: [4.0, 7.5]}
  - {id: 3, position: [8.0, 4.5]}
  - {id: 4, position: [8.5, -2.0]}
  - {id: 5, position: [6.0, -7.5]}
  - {id: 6, position: [0.5, -8.5]}
  - {id: 7, position: [-5.5, -7.0]}
  - {id: 8, position: [-8.5, -1.5]}
  - {id: 9, position: [-3.0, 2.5]}
  - {id: 10, position: [2.5, 2.0]}
  - {id: 11, position: [1.5, -3.0]}
  - {id: 12, position: [-2.5, -3.5]}
  - {id: 13, position: [8.5, 8.5]}
  - {id: 14, position: [-8.0, -8.5]}
sensors:
  uwb:
    rate_hz: 2.0
    sigma_m: 0.1
    max_range_m: 8.0
odometry:                 # alpha model: std_d = a_dd|d| + a_dt|dth|, std_th = a_tt|dth| + a_td|d|
  alpha_dd: 0.02
  alpha_dt: 0.0
  alpha_tt: 0.02
  alpha_td: 0.01
estimators:               # the same frames for both beacon representations
  - name: rbpf
    label: rbpf-mc          # Blanco et al. 2008's method: Monte-Carlo rings, then Gaussians
    beacons_known: false
    range: {sigma_m: 0.1, scale: 1.0, offset: 0.0}
    motion: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
    rbpf:
      particles: 100
      representation: mc
      proposal: standard
      ring_samples_per_m: 20.0
  - name: rbpf
    label: rbpf-sog         # rings of Gaussians, then Gaussians
    beacons_known: false
    range: {sigma_m: 0.1, scale: 1.0, offset: 0.0}
    motion: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
    rbpf:
      particles: 100
      representation: sog
      proposal: standard
output:
  video: false
  width: 1280
  height: 720
  fps: 10
  every_n_steps: 1
