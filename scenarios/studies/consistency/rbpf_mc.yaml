# Consistency of rbpf on the noise-matched benign_loc scenario (beacons unknown, Monte-Carlo rings, 100 particles): "nominal" keeps the
# simulator's noise, "overconfident" divides every σ by 3 and must fail its bounds. One of the
# consistency suite's studies (tools/consistency.sh runs them all and writes the README's table).
#
#   build/bin/rolab study scenarios/studies/consistency/rbpf_mc.yaml --out studies/rbpf_mc --jobs 2
version: 1
name: consistency_rbpf_mc
scenario: ../benign_loc.yaml
runs: 20
seed: 2026
divergence_threshold_m: 1.0
time_limit_s: 300
burn_in_s: 5
set: [estimators.0.name=rbpf, estimators.0.label=rbpf, estimators.0.beacons_known=false, rbpf.representation=mc]
variations:
  - name: nominal
    set: []
  - name: overconfident
    set: [range.sigma_m=0.0333333, motion.alpha_dd=0.00666667, motion.alpha_tt=0.00666667, motion.alpha_td=0.00333333, motion.floor_m=0.000333333, motion.floor_rad=0.000166667]
