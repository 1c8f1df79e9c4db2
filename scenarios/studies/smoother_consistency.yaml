# Monte-Carlo consistency of the batch smoother (rolab study, keys: rolab keys study). On
# benign_loc.yaml the noise model the smoother starts from equals the simulator's (range σ 0.1 m, the
# same α's); it still fits the range σ and the odometry's variance factors to each run, as it does
# on real data. Pose NEES comes from the revised trajectory and its marginals; the map's NEES is the
# final map's (metrics.json beacon_nees_mean of each run). The range scale and offset states are
# the defaults' (smoother.select_range_calibration drops them here: the simulator has no range bias;
# kept, with every run's true scale at the states' prior mean, the marginals carried the prior's
# spread along the directions only odometry fixes, and the map's ANEES was 1.30 against
# [1.59, 2.46] with a beacon RMS of 0.119 m, against 1.87 and 0.084 m now; 2026-12-24).
#
#   build/bin/rolab study scenarios/studies/smoother_consistency.yaml --out studies/smoother
version: 1
name: smoother_consistency
scenario: benign_loc.yaml
runs: 20
seed: 2026
divergence_threshold_m: 1.0
time_limit_s: 120
burn_in_s: 0
variations:
  - name: known-beacons
    set: [estimators.0.name=smoother, estimators.0.label=smoother]
  - name: slam
    set: [estimators.0.name=smoother, estimators.0.label=smoother, estimators.0.beacons_known=false]
  # Every σ divided by 3 with the noise fits off (the smoother would otherwise fit the range σ and,
  # against known beacons, the odometry's factors back): must fail its bounds.
  - name: overconfident
    set: [estimators.0.name=smoother, estimators.0.label=smoother, estimators.0.beacons_known=false, estimators.0.smoother.estimate_range_scale=false, estimators.0.smoother.estimate_range_offset=false, estimators.0.smoother.estimate_range_noise=false, estimators.0.smoother.estimate_odometry_noise=false, range.sigma_m=0.0333333, motion.alpha_dd=0.00666667, motion.alpha_tt=0.00666667, motion.alpha_td=0.00333333, motion.floor_m=0.000333333, motion.floor_rad=0.000166667]
