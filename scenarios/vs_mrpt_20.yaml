# vs_mrpt_20: the side-by-side scenario of rolab's RBPF against MRPT's rbpf-slam
# (tools/bench/vs_mrpt). 20 beacons of unknown position, 300 odometry steps, a range to every beacon
# within 8 m at every step.
#
# Path: the Blanco replica's circle (radius 5 m around the origin, 16 waypoints, counter-clockwise
# from (5, 0) heading north) at 0.4 m/s; 300 steps of 0.25 s = 75 s, about one lap (30 m).
# Sensing: UWB at 4 Hz = one ranging cycle per step, σ = 0.1 m, no outliers (rbpf-slam has no outlier
# model: the comparison is on data both filters' models fit). Odometry: the usual α-model.
# The 20 beacons: the replica's 15 plus 5 more inside and around the circle.
#
#   build/bin/rolab run scenarios/vs_mrpt_20.yaml --no-video        # -> runs/vs_mrpt_20-seed1/dataset
#   build-mrpt/bin/rolab-rawlog export runs/vs_mrpt_20-seed1/dataset vs_mrpt_20.rawlog
#   tools/bench/vs_mrpt --dataset runs/vs_mrpt_20-seed1/dataset      # both filters, side by side
# The estimator below is rolab's RBPF at its defaults; tools/bench/vs_mrpt replays the dataset with
# the settings matched to rbpf-slam's.
version: 1
name: vs_mrpt_20
seed: 1
duration_s: 75.0          # [s] 300 steps
dt_s: 0.25                # [s] simulation / odometry step = one (action, sensory frame) pair in the rawlog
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
  - {id: 15, position: [0.0, 0.5]}
  - {id: 16, position: [-6.5, 0.5]}
  - {id: 17, position: [6.5, 1.0]}
  - {id: 18, position: [-1.0, -6.5]}
  - {id: 19, position: [3.0, -5.5]}
sensors:
  uwb:
    rate_hz: 4.0
    sigma_m: 0.1
    max_range_m: 8.0
odometry:                 # alpha model: std_d = a_dd|d| + a_dt|dth|, std_th = a_tt|dth| + a_td|d|
  alpha_dd: 0.02
  alpha_dt: 0.0
  alpha_tt: 0.02
  alpha_td: 0.01
estimators:
  - name: rbpf
    beacons_known: false
    range: {sigma_m: 0.1, scale: 1.0, offset: 0.0}
    motion: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
    rbpf:
      particles: 100
      representation: mc
      proposal: standard
output:
  video: false
  width: 1280
  height: 720
  fps: 10
  every_n_steps: 1
