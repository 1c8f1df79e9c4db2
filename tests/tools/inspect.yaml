# A 150 s drive around a 16 m square with stops at the corners, four surveyed beacons, UWB at 5 Hz:
# the clean dataset the `rolab inspect` tests spoil with one quirk at a time (tests/tools/test_inspect.cpp).
version: 1
name: inspect
seed: 5
duration_s: 150.0
dt_s: 0.1
world:
  bounds: {min: [-15.0, -15.0], max: [15.0, 15.0]}
robot:
  radio_id: 100
  start: {x: -8.0, y: -8.0, theta: 0.0}
  path:
    type: polygon           # stop at every corner, turn in place, wait dwell_s
    waypoints: [[8.0, -8.0], [8.0, 8.0], [-8.0, 8.0], [-8.0, -8.0]]
    loop: true
    dwell_s: 3.0
  speed_mps: 1.0
  max_turn_rate_radps: 1.0
beacons:
  - {id: 1, position: [-12.0, -12.0]}
  - {id: 2, position: [12.0, -12.0]}
  - {id: 3, position: [12.0, 12.0]}
  - {id: 4, position: [-12.0, 12.0]}
sensors:
  uwb: {rate_hz: 5.0, sigma_m: 0.1, max_range_m: 60.0}
odometry: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
estimators:
  - name: ekf-loc
    beacons_known: true
    range: {sigma_m: 0.1}
output:
  video: false
  plots: false
