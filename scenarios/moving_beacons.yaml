# Moving beacons: a robot circling among beacons that do not all stay put or stay on.
#
# What it exercises:
# - a beacon carried along a line and back (waypoint motion at 0.3 m/s, looping);
# - a beacon drifting in a random walk (Brownian, 0.05 m/√s, kept within 1.5 m of its start);
# - a beacon carried by a second robot driving a 4 m square at 0.4 m/s (it collides with walls like
#   the main robot, not with it);
# - a beacon switched off for 30 s and again for 10 s;
# - beacon-to-beacon ranges between the beacons in reach (1 Hz, every pair);
# - a circular robot path (centre (0, 0), radius 8 m).
# Their true positions over time are written to dataset/beacon_truth.txt; TL.txt and the surveyed
# positions an estimator may use are the start positions, so a localizer that trusts them is misled
# by the movers (which is what this world is for).
version: 1
name: moving_beacons
seed: 3
duration_s: 120.0
dt_s: 0.1
world:
  bounds: {min: [-15.0, -15.0], max: [15.0, 15.0]}
robot:
  radio_id: 100
  start: {x: 8.0, y: 0.0, theta: 1.5707963267948966}   # on the circle, facing along it
  path:
    type: circle
    center: [0.0, 0.0]
    radius_m: 8.0
    clockwise: false
  speed_mps: 0.6
  max_turn_rate_radps: 1.0
beacons:
  - {id: 1, position: [-12.0, -12.0]}
  - {id: 2, position: [12.0, -12.0]}
  - {id: 3, position: [12.0, 12.0]}
  - {id: 4, position: [-12.0, 12.0]}
  - id: 5
    position: [-10.0, 0.0]
    motion: {type: waypoints, waypoints: [[10.0, 0.0]], speed_mps: 0.3, loop: true}
  - id: 6
    position: [0.0, 10.0]
    motion: {type: random_walk, sigma_m_per_sqrt_s: 0.05, radius_m: 1.5}
  - id: 8
    position: [-2.0, -2.0]
    motion:
      type: carried
      heading_rad: 0.0
      carrier:
        path: {type: polygon, waypoints: [[2.0, -2.0], [2.0, 2.0], [-2.0, 2.0], [-2.0, -2.0]], loop: true}
        speed_mps: 0.4
        max_turn_rate_radps: 1.0
  - id: 7
    position: [0.0, -11.0]
    off_intervals: [[30.0, 60.0], [90.0, 100.0]]    # [s] [from, to)
sensors:
  uwb:
    rate_hz: 5.0
    sigma_m: 0.1
    max_range_m: 30.0
    beacon_to_beacon: {enabled: true, rate_hz: 1.0, polling: all}
odometry: {alpha_dd: 0.02, alpha_dt: 0.0, alpha_tt: 0.02, alpha_td: 0.01}
estimators:
  - name: ekf-loc
    beacons_known: true
    range: {sigma_m: 0.1}
output:
  width: 1280
  height: 720
  fps: 10
  every_n_steps: 2
