# Blanco replica with multipath outliers: scenarios/blanco_replica.yaml unchanged except that 5 % of
# the UWB ranges read long by an excess drawn uniformly from [0.5, 5] m (5σ to 50σ at σ = 0.1 m), as
# a reflected path would. MRPT's rbpf-slam, which has no outlier model, goes from about 0.1 m to
# over 4 m of beacon error with 5 % outliers; rolab's filter weighs every range with the robust
# likelihood (rbpf.outlier_weight = 0.05, uniform over rbpf.outlier_range_m = 100 m), so its beacon
# RMS should stay within twice the outlier-free figure. Multi-seed comparison with the replica:
#
#   /usr/bin/python3 tools/experiments/rbpf_seeds.py scenarios/blanco_replica.yaml \
#       scenarios/blanco_outliers.yaml --seeds 1-20
version: 1
name: blanco_outliers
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
    multipath: {probability: 0.05, distribution: uniform, min_m: 0.5, max_m: 5.0}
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
