# vs_mrpt_20_outliers: scenarios/vs_mrpt_20.yaml (rolab's RBPF against MRPT's rbpf-slam: 20 beacons
# of unknown position, 300 steps on a 5 m circle, UWB at σ 0.1 m to 8 m) with the outliers of MRPT's
# own range-only simulator: 5 % of the ranges are replaced by a false range drawn uniformly from
# [0, 2) m, whatever the true distance (sensors.uwb.multipath.distribution: replace_uniform). Unlike a
# reflection these read short, and at the 3–8 m of most links they are 10 to 80 σ off.
# rbpf-slam has no outlier model (its beacons go from about 0.09 m to over 4 m of error on MRPT's
# data with them). The estimators do not state an outlier model: they run at their defaults (the
# robust likelihood of the RBPF), as on the clean scenario. Multi-seed comparison with it:
#
#   /usr/bin/python3 tools/experiments/rbpf_seeds.py scenarios/vs_mrpt_20.yaml \
#       scenarios/vs_mrpt_20_outliers.yaml --seeds 1-20 --jobs 2
version: 1
name: vs_mrpt_20_outliers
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
    multipath: {probability: 0.05, distribution: replace_uniform, min_m: 0.0, max_m: 2.0}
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
