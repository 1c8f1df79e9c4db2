#!/usr/bin/env bash
# The consistency suite (issue 18): every estimator family's Monte-Carlo study on a noise-matched
# scenario, then one table of pose ANEES, beacon ANEES, the share of steps inside their two-sided
# 95 % chi-square bounds and the NIS, with bounds, per study and variation ("nominal" must pass,
# "overconfident", every sigma / 3, must fail).
#
#   bash tools/consistency.sh [OUT_DIR] [--jobs N]      # default OUT_DIR studies/consistency
#
# Writes OUT_DIR/<study>/ (each a rolab study folder, resumed when run again) and
# OUT_DIR/consistency.md (the README's table); prints the table.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
B=${ROLAB:-$ROOT/build/bin/rolab}
OUT=${1:-studies/consistency}
shift || true
JOBS=$(nproc 2>/dev/null || echo 2)
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) JOBS=$2; shift 2 ;;
    *) echo "consistency.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
S=$ROOT/scenarios/studies
STUDIES=("ekf_loc:$S/ekf_loc_consistency.yaml" "default_loc:$S/default_loc.yaml"
         "ekf_slam:$S/consistency/ekf_slam.yaml" "ekf_slam_b2b:$S/consistency/ekf_slam_b2b.yaml"
         "rbpf_mc:$S/consistency/rbpf_mc.yaml" "rbpf_sog:$S/consistency/rbpf_sog.yaml"
         "smoother:$S/smoother_consistency.yaml")
mkdir -p "$OUT"
for entry in "${STUDIES[@]}"; do
  name=${entry%%:*}; file=${entry#*:}
  echo "consistency.sh: $name ($file)" >&2
  "$B" study "$file" --out "$OUT/$name" --jobs "$JOBS" --no-plots --quiet >/dev/null
done
/usr/bin/python3 - "$OUT" "${STUDIES[@]}" <<'PY'
import json, os, sys
out = sys.argv[1]
def cell(block, digits=2):
    if not block or block.get("mean") is None:
        return "–", "–"
    m = block["mean"]
    shown = f"{m:.{digits}f}" if abs(m) < 1e4 else f"{m:.2g}"
    mean = f"{shown} [{block['lower']:.2f}, {block['upper']:.2f}]"
    inside = block.get("inside_fraction")
    return mean, ("–" if inside is None else f"{100 * inside:.0f} %")
rows = ["| study | variation | estimator | runs | pose ANEES [95 % bounds] | steps inside | beacon ANEES [bounds] | steps inside | NIS [bounds] |",
        "|---|---|---|---:|---|---:|---|---:|---|"]
for entry in sys.argv[2:]:
    name = entry.split(":", 1)[0]
    s = json.load(open(os.path.join(out, name, "summary.json")))
    for g in s["groups"]:
        pose, pin = cell(g.get("anees_pose"))
        bea, bin_ = cell(g.get("anees_beacon"))
        nis = g.get("nis") or {}
        nis_txt = "–" if nis.get("mean") is None else f"{nis['mean']:.2f} [{nis['lower']:.2f}, {nis['upper']:.2f}]"
        rows.append(f"| {name} | {g['variation']} | {g['estimator']} | {g['finished']} | {pose} | {pin} | {bea} | {bin_} | {nis_txt} |")
text = "\n".join(rows) + "\n"
open(os.path.join(out, "consistency.md"), "w").write(text)
print(text, end="")
PY
