# Consistency of ekf-slam-b2b on the noise-matched benign_loc scenario (beacons unknown, with beacon-to-beacon ranges at 1 Hz): "nominal" keeps the
# simulator's noise, "overconfident" divides every σ by 3 and must fail its bounds. One of the
# consistency suite's studies (tools/consistency.sh runs them all and writes the README's table).
#
#   build/bin/rolab study scenarios/studies/consistency/ekf_slam_b2b.yaml --out studies/ekf_slam_b2b --jobs 2
version: 1
name: consistency_ekf_slam_b2b
scenario: ../benign_loc.yaml
runs: 50
seed: 2026
divergence_threshold_m: 1.0
time_limit_s: 300
burn_in_s: 5
set: [estimators.0.name=ekf-slam-b2b, estimators.0.label=ekf-slam-b2b, estimators.0.beacons_known=false, sensors.uwb.beacon_to_beacon.enabled=true]
variations:
  - name: nominal
    set: []
  - name: overconfident
    set: [range.sigma_m=0.0333333, motion.alpha_dd=0.00666667, motion.alpha_tt=0.00666667, motion.alpha_td=0.00333333, motion.floor_m=0.000333333, motion.floor_rad=0.000166667]
