# Sonar world: a robot sweeping a room, ranging by sonar to transponders on the walls.
#
# What it exercises:
# - a forward-looking sonar (SensorKind sonar): only transponders inside its 0.8 rad cone answer,
#   walls stop sound, nothing beyond 6 m;
# - range-proportional noise σ(d) = 0.01 + 0.01·d, missed echoes (10 %) and late echoes (5 %, Exp 0.4 m);
# - a slow ping rate (2 Hz), no UWB;
# - a lawnmower sweep (lanes 1 m apart along x), so the cone looks at one end wall, then the other.
#
# Range model: r = max(0, d + (0.01 + 0.01·d)·N(0,1) + late-echo excess).
version: 1
name: sonar
seed: 9
duration_s: 90.0
dt_s: 0.1
world:
  bounds: {min: [-6.0, -5.0], max: [6.0, 5.0]}
  walls:
    - {from: [-5.0, -4.0], to: [5.0, -4.0], thickness_m: 0.2}
    - {from: [5.0, -4.0], to: [5.0, 4.0], thickness_m: 0.2}
    - {from: [5.0, 4.0], to: [-5.0, 4.0], thickness_m: 0.2}
    - {from: [-5.0, 4.0], to: [-5.0, -4.0], thickness_m: 0.2}
    - {from: [0.0, 3.0], to: [0.0, 4.0], thickness_m: 0.1}     # a pillar by the north wall
robot:
  radio_id: 100
  start: {x: -3.0, y: -2.0, theta: 0.0}
  path:
    type: lawnmower
    min: [-3.0, -2.0]
    max: [3.0, 2.0]
    spacing_m: 1.0
    lanes: x
    loop: true
  speed_mps: 0.4
  max_turn_rate_radps: 0.8
beacons:
  - {id: 1, position: [4.7, -3.0]}
  - {id: 2, position: [4.7, 0.0]}
  - {id: 3, position: [4.7, 3.0]}
  - {id: 4, position: [-4.7, -3.0]}
  - {id: 5, position: [-4.7, 0.0]}
  - {id: 6, position: [-4.7, 3.0]}
sensors:
  uwb:
    enabled: false
  sonar:
    enabled: true
    rate_hz: 2.0
    sigma_m: 0.01
    sigma_per_m: 0.01
    max_range_m: 6.0
    beam_width_rad: 0.8
    heading_rad: 0.0
    missed_probability: 0.1
    late: {probability: 0.05, distribution: exponential, mean_m: 0.4}
odometry: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
estimators:
  - name: ekf-loc
    beacons_known: true
    range: {sigma_m: 0.06}
output:
  width: 1280
  height: 720
  fps: 10
  every_n_steps: 2
