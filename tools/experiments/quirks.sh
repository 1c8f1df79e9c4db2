#!/bin/bash
# Simulated datasets in the Plaza layout with the quirks real recordings have, one at a time and
# all together, replayed with no flag (issue 17's "simulated datasets" check, not yet a test):
#   bash tools/experiments/quirks.sh [OUT_DIR] [ESTIMATOR] [--beacons-known]
# OUT_DIR (default /tmp/rolab-quirks) gets ds/<quirk>/ datasets; prints path ATE and beacon RMS.
# The base drive is tests/tools/inspect.yaml stretched to 400 s (a 16 m square, four beacons, σ 0.1).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
B=${ROLAB:-$ROOT/build/bin/rolab}
OUT=${1:-/tmp/rolab-quirks}; EST=${2:-ekf-loc}; KNOWN=${3:-}
mkdir -p "$OUT"; cd "$OUT"
if [ ! -d ds/all ]; then
  sed -e 's/duration_s: 150.0/duration_s: 400.0/' -e 's/^name: inspect/name: quirks/' "$ROOT/tests/tools/inspect.yaml" > base.yaml
  rm -rf ds; mkdir ds
  mk() { local n=$1; shift; "$B" run base.yaml --quiet --no-video --out "ds/run-$n" "$@" >/dev/null 2>&1; cp -r "ds/run-$n/dataset" "ds/$n"; }
  OUTL=(--set sensors.uwb.multipath.probability=0.1 --set sensors.uwb.multipath.distribution=uniform --set sensors.uwb.multipath.max_m=10)
  mk clean
  mk drift --set odometry.heading_drift_radps=0.005
  mk scale --set sensors.uwb.scale=1.07 --set sensors.uwb.offset_m=0.2
  mk outliers "${OUTL[@]}"
  mk all --set odometry.heading_drift_radps=0.005 --set sensors.uwb.scale=1.07 --set sensors.uwb.offset_m=0.2 "${OUTL[@]}"
  python3 - <<'PY'
import math, shutil
def rows(path):
    return open(path).read().split('\n')
def flip(d):  # ground-truth heading off by π
    out = []
    for l in rows(d + '/GT.txt'):
        f = l.split()
        if len(f) >= 4 and not l.startswith('#'):
            h = float(f[3]) + math.pi
            f[3] = repr(math.atan2(math.sin(h), math.cos(h)))
            l = ' '.join(f)
        out.append(l)
    open(d + '/GT.txt', 'w').write('\n'.join(out))
def outage(d, t0=150.0, t1=210.0):  # no range for 60 s
    out, first = [], None
    for l in rows(d + '/TD.txt'):
        f = l.split()
        if f and not l.startswith('#'):
            t = float(f[0]); first = t if first is None else first
            if t0 <= t - first < t1:
                continue
        out.append(l)
    open(d + '/TD.txt', 'w').write('\n'.join(out))
shutil.copytree('ds/clean', 'ds/flip'); flip('ds/flip')
shutil.copytree('ds/clean', 'ds/outage'); outage('ds/outage')
flip('ds/all'); outage('ds/all')
PY
fi
for n in clean drift scale outliers flip outage all; do
  "$B" replay "ds/$n" --estimator "$EST" $KNOWN --quiet --out "o-$n" >/dev/null 2>"err-$n" || { echo "$n: failed ($(tail -1 "err-$n"))"; continue; }
  python3 -c "
import json; m = json.load(open('o-$n/metrics.json'))['estimators']['$EST']
b = m.get('beacon_rmse_m')
print('%-9s ATE %.3f m  beacons %s' % ('$n', m['ate_rmse_m'], '-' if b is None else '%.3f m' % b))"
  rm -rf "o-$n"
done
