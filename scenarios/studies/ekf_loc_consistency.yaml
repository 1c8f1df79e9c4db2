# Monte-Carlo consistency of EKF localization with known beacons (rolab study, keys in
# scenarios/study.h). On benign_loc.yaml the filter's noise model matches the simulator's, so the
# pose ANEES should stay inside the two-sided 95 % chi-square bounds at about 95 % of the steps;
# "overconfident" divides every sigma of the filter by 3 (variances by 9) and must fail that.
#
#   build/bin/rolab study scenarios/studies/ekf_loc_consistency.yaml --out studies/ekf_loc
version: 1
name: ekf_loc_consistency
scenario: benign_loc.yaml
runs: 50
seed: 2026
divergence_threshold_m: 1.0
time_limit_s: 120
# The truth starts exactly at the filter's initial mean while the filter allows 1 mm / 1 mrad of
# initial error (EstimatorInit::initial_cov), so for the first seconds the filter is slightly
# underconfident (ANEES ~2.1 below the 2.36 bound); the checks start after that transient.
burn_in_s: 5
variations:
  - name: nominal
    set: []
  - name: overconfident
    set: [range.sigma_m=0.0333333, motion.alpha_dd=0.00666667, motion.alpha_tt=0.00666667,
          motion.alpha_td=0.00333333, motion.floor_m=0.000333333, motion.floor_rad=0.000166667]
