#!/usr/bin/env bash
# Study throughput: the shipped example study (100 runs of 20 s EKF localization) with 1 and 2
# workers, in runs per minute, and the speed-up. Not part of the tests (it measures wall time).
#
#   bash tools/bench_study.sh [build/bin/rolab] [STUDY.yaml]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
rolab="${1:-$here/build/bin/rolab}"
study="${2:-$here/scenarios/studies/ekf_loc_consistency.yaml}"
tmp="$(mktemp -d /tmp/rolab_bench_study_XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
declare -A rate
for jobs in 1 2; do
  line="$("$rolab" study "$study" --out "$tmp/j$jobs" --jobs "$jobs" --no-plots 2>&1 >/dev/null | grep 'runs/min')"
  echo "jobs=$jobs: ${line#rolab study: }"
  rate[$jobs]="$(sed -E 's/.*\(([0-9.]+) runs\/min.*/\1/' <<<"$line")"
done
cmp -s "$tmp/j1/summary.json" "$tmp/j2/summary.json" && echo "summaries identical for 1 and 2 workers"
awk -v a="${rate[1]}" -v b="${rate[2]}" 'BEGIN { printf "speed-up 2 workers / 1 worker: %.2f\n", b / a }'
