# Monte-Carlo consistency of the default scenario (scenarios/default.yaml) as it ships: ekf-loc with
# its stated noise (the simulator's) and its default bias states, 50 runs. Its pose ANEES should lie
# inside the 95 % bounds at about 95 % of the steps (issue 18; README "Monte-Carlo studies"): the
# filter's ("filter", the online estimate); the smoothed trajectory, ekf-loc's default since
# 2026-12-25 ("nominal"), has its ANEES inside the bounds at fewer steps (87 %, a little above the
# upper bound from 16 to 28 s).
#
#   build/bin/rolab study scenarios/studies/default_loc.yaml --out studies/default_loc --jobs 2
version: 1
name: default_loc
scenario: ../default.yaml
runs: 50
seed: 2026
divergence_threshold_m: 1.0
time_limit_s: 120
burn_in_s: 5
variations:
  - name: nominal
    set: []
  - name: filter
    set: [estimators.0.smooth_trajectory=false]
