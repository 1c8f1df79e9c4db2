# rolab default scenario: a robot drives a loop through a 20 m x 14 m yard with one interior wall,
# ranging (UWB, 5 Hz, sigma 0.1 m) to four surveyed beacons; EKF localization with known beacons.
#
# Range model: r = ||b - p|| + noise; the estimator corrects measured ranges as
# corrected = range.scale * measured + range.offset (identity here: the simulated radio is unbiased).
version: 1
name: default
seed: 1                   # the default run is one draw: seeds 1-12 give 89-98 % of steps inside (README "Monte-Carlo studies")
duration_s: 90.0          # [s]
dt_s: 0.1                 # [s] simulation / odometry step
world:
  bounds: {min: [-12.0, -9.0], max: [12.0, 9.0]}   # [m]
  walls:
    - {from: [-2.0, -1.5], to: [2.0, -1.5], thickness_m: 0.2}
robot:
  radio_id: 100
  start: {x: -8.0, y: -5.0, theta: 0.0}            # [m, m, rad]
  path:
    waypoints: [[8.0, -5.0], [8.0, 5.0], [-8.0, 5.0], [-8.0, -5.0]]
    loop: true
  speed_mps: 1.0
  max_turn_rate_radps: 1.2
beacons:
  - {id: 1, position: [-10.0, -7.0]}
  - {id: 2, position: [10.0, -7.0]}
  - {id: 3, position: [10.0, 7.0]}
  - {id: 4, position: [-10.0, 7.0]}
sensors:
  uwb:
    rate_hz: 5.0
    sigma_m: 0.1
    max_range_m: 40.0
odometry:                 # alpha model: std_d = a_dd|d| + a_dt|dth|, std_th = a_tt|dth| + a_td|d|
  alpha_dd: 0.02
  alpha_dt: 0.0
  alpha_tt: 0.02
  alpha_td: 0.01
estimators:
  - name: ekf-loc
    beacons_known: true
    range: {sigma_m: 0.1, scale: 1.0, offset: 0.0}
    gate: {probability: 0.99}
    motion: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
output:
  video: true
  frames: false       # true also keeps frames/frame_NNNNN.png (about 60 MB here); video.mp4 has them
  width: 1280
  height: 720
  fps: 10
  every_n_steps: 4   # a frame every 0.4 s of the 90 s: 225 frames, a 22.5 s video
