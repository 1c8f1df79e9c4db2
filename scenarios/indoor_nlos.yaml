# Indoor NLOS: a floor of two rooms and a hall, walls of concrete, drywall and glass, UWB through them.
#
# What it exercises:
# - line of sight from Box2D ray casts: a link whose segment crosses walls reads long by the sum of
#   their materials' bias, plus heavy-tailed (Student-t, 3 dof) noise; range_truth.txt marks it los = 0;
# - multipath reflections indoors (5 % of ranges, exponential excess of mean 0.7 m);
# - a tag that polls one anchor per slot (round robin, 10 Hz, timestamps jittered by up to 5 ms),
#   an antenna delay (offset 2 cm) and dropouts that grow with range;
# - a robot driving through a door between the rooms.
#
# Range model: r = max(0, d + 0.02 + 0.05·N(0,1) + Σ_walls bias + σ_nlos·T_3 + excess).
version: 1
name: indoor_nlos
seed: 5
duration_s: 120.0
dt_s: 0.1
world:
  bounds: {min: [-11.0, -7.0], max: [11.0, 7.0]}
  materials:
    - {name: concrete, nlos_bias_m: 0.8, nlos_sigma_m: 0.4}
    - {name: drywall, nlos_bias_m: 0.2, nlos_sigma_m: 0.1}
    - {name: glass, nlos_bias_m: 0.1, nlos_sigma_m: 0.05}
  walls:
    # outer walls
    - {from: [-10.0, -6.0], to: [10.0, -6.0], thickness_m: 0.3, material: concrete}
    - {from: [10.0, -6.0], to: [10.0, 6.0], thickness_m: 0.3, material: concrete}
    - {from: [10.0, 6.0], to: [-10.0, 6.0], thickness_m: 0.3, material: concrete}
    - {from: [-10.0, 6.0], to: [-10.0, -6.0], thickness_m: 0.3, material: concrete}
    # the partition between the rooms, with a 2 m door at y in (-1, 1)
    - {from: [0.0, -6.0], to: [0.0, -1.0], thickness_m: 0.12, material: drywall}
    - {from: [0.0, 1.0], to: [0.0, 6.0], thickness_m: 0.12, material: drywall}
    # a concrete wall closing the left room's north side, a glass partition in the right room
    - {from: [-10.0, 2.0], to: [-4.0, 2.0], thickness_m: 0.25, material: concrete}
    - {from: [5.0, -6.0], to: [5.0, -2.0], thickness_m: 0.05, material: glass}
robot:
  radio_id: 100
  start: {x: -7.0, y: -3.0, theta: 0.0}
  path:
    waypoints: [[-2.0, -3.0], [-2.0, 0.0], [7.0, 0.0], [7.0, 3.0], [2.0, 3.0], [2.0, 0.0], [-7.0, 0.0], [-7.0, -3.0]]
    loop: true
  speed_mps: 0.7
  max_turn_rate_radps: 1.0
  max_accel_mps2: 0.6
beacons:
  - {id: 1, position: [-9.5, -5.5]}
  - {id: 2, position: [-9.5, 5.5]}
  - {id: 3, position: [-0.5, 5.5]}
  - {id: 4, position: [0.5, -5.5]}
  - {id: 5, position: [9.5, -5.5]}
  - {id: 6, position: [9.5, 5.5]}
sensors:
  uwb:
    rate_hz: 10.0
    polling: round_robin
    jitter_s: 0.005
    sigma_m: 0.05
    offset_m: 0.02
    max_range_m: 25.0
    nlos: {enabled: true, bias_m: 0.3, sigma_m: 0.15, dof: 3}   # bias/sigma: walls without a material
    multipath: {probability: 0.05, distribution: exponential, mean_m: 0.7}
    dropout: {probability_near: 0.0, probability_far: 0.3, exponent: 2.0}
odometry: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
estimators:
  - name: ekf-loc
    beacons_known: true
    range: {sigma_m: 0.1, scale: 1.0, offset: -0.02}
    gate: {probability: 0.99}
output:
  width: 1280
  height: 720
  fps: 10
  every_n_steps: 2
