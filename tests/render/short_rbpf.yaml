# tests/tools/short.yaml plus a particle filter with unknown beacons, so frames have particles, beacon
# samples and modes (float32 in the belief log): the scenario of the rolab render tests.
version: 1
name: short_rbpf
seed: 3
duration_s: 12.0
dt_s: 0.1
world:
  bounds: {min: [-6.0, -6.0], max: [6.0, 6.0]}
  walls:
    - {from: [-1.0, 4.0], to: [1.0, 4.0], thickness_m: 0.2}
robot:
  radio_id: 50
  start: {x: -3.0, y: -3.0, theta: 0.0}
  path:
    waypoints: [[3.0, -3.0], [3.0, 3.0], [-3.0, 3.0]]
    loop: false
  speed_mps: 1.0
  max_turn_rate_radps: 1.5
beacons:
  - {id: 1, position: [-5.0, -5.0]}
  - {id: 2, position: [5.0, -5.0]}
  - {id: 3, position: [0.0, 5.0]}
sensors:
  uwb: {rate_hz: 5.0, sigma_m: 0.1, max_range_m: 30.0}
odometry: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
estimators:
  - name: ekf-loc
    beacons_known: true
    range: {sigma_m: 0.1}
  - name: rbpf
    label: rbpf-mc
    beacons_known: false
    range: {sigma_m: 0.1}
    rbpf: {particles: 50, representation: mc, ring_samples_per_m: 10.0}
output:
  video: true
  frames: true
  width: 320
  height: 240
  fps: 10
  every_n_steps: 4
