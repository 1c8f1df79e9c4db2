#!/usr/bin/python3
"""Scaling of rolab's estimators, from the Google Benchmark suites.

Runs bench_ekf, bench_rbpf and bench_smoother (Release builds give meaningful numbers) with
--benchmark_format=json, keeps the series below, fits the exponent k of t = c·N^k by least squares on
log t against log N, and prints a Markdown table of the times and the fitted exponents:

  EKF-SLAM step against beacons in the state (10..200)   expected: k <= 2 (O(n^2) Joseph update)
  RBPF step against particles (10..1000), 20 beacons     expected: k ~ 1
  RBPF step against beacons (5..200), 100 particles      (an O(N·M) estimate pass and map copies)
  systematic resampling against particles (100..10000)   expected: k ~ 1
  smoother batch solve (finish()) against poses (1000..100000)   expected: k ~ 1 (sparse solver)
  fixed-lag smoother step against the window (5..60 s)   (listed as skipped while the estimator
                                                          smoother-fixed-lag is not in the build)

Times are CPU times of the benchmarking thread (every series runs on one thread), which a shared,
loaded machine disturbs less than wall time; with --repetitions R > 1 the median of R runs.
The slope is fitted over every point and over the upper half of N (where the leading term dominates).

  /usr/bin/python3 tools/bench/scaling.py --bin build/bin
  /usr/bin/python3 tools/bench/scaling.py --bin build/bin --json-in saved.json   # no run, parse only
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys

import numpy as np

# (benchmark binary, family, label, name of N, expected exponent text, check on the full-range slope)
SERIES = [
    ("bench_ekf", "BM_EkfSlamStep", "EKF-SLAM step", "beacons", "<= 2", lambda k: k <= 2.0 + 0.1),
    ("bench_rbpf", "BM_RbpfStepParticles", "RBPF step, 20 beacons", "particles", "~ 1", lambda k: 0.85 <= k <= 1.15),
    ("bench_rbpf", "BM_RbpfStepBeacons", "RBPF step, 100 particles", "beacons", "", None),
    ("bench_rbpf", "BM_SystematicResample", "systematic resampling", "particles", "~ 1", lambda k: 0.85 <= k <= 1.15),
    ("bench_smoother", "BM_SmootherBatchPoses", "smoother batch solve", "poses", "~ 1", lambda k: 0.8 <= k <= 1.3),
    ("bench_smoother", "BM_SmootherFixedLagStep", "fixed-lag smoother step", "window_s", "", None),
]
# Families whose benchmark skips itself (SkipWithError) when what it measures is not in the build:
# reported as skipped, not as a failure.
SKIPPABLE = {"BM_SmootherFixedLagStep"}
UNIT_US = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
NAME = re.compile(r"^(BM_\w+?)/(\w+):(\d+)(?:/|$)")


def run_binary(path, families, min_time, repetitions):
    cmd = [path, "--benchmark_format=json", "--benchmark_filter=^(" + "|".join(families) + ")(/|_)"]
    if min_time is not None:
        cmd.append(f"--benchmark_min_time={min_time}")
    if repetitions > 1:
        cmd += [f"--benchmark_repetitions={repetitions}", "--benchmark_report_aggregates_only=true"]
    print("running: " + " ".join(cmd), file=sys.stderr)
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, text=True).stdout
    return json.loads(out)


def points(report, family, repetitions):
    """{N: (cpu time per step [us], per-range time [us] or None)} for one family."""
    want = "median" if repetitions > 1 else None
    result = {}
    for b in report.get("benchmarks", []):
        m = NAME.match(b.get("run_name", b["name"]))
        if not m or m.group(1) != family or b.get("error_occurred"):
            continue
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != want:
            continue
        if b.get("run_type") == "iteration" and want is not None:
            continue
        scale = UNIT_US[b.get("time_unit", "ns")]
        per_range = b.get("per_range")  # a rate inverted: seconds per range
        result[int(m.group(3))] = (b["cpu_time"] * scale, per_range * 1e6 if per_range is not None else None)
    return result


def skip_message(report, family):
    """The message of a family whose benchmarks all skipped themselves, else None."""
    for b in report.get("benchmarks", []):
        m = NAME.match(b.get("run_name", b["name"]))
        if m and m.group(1) == family and b.get("error_occurred"):
            return b.get("error_message", "")
    return None


def big_o(report, family):
    for b in report.get("benchmarks", []):
        if b["name"] == family + "_BigO":
            return b.get("big_o", "")
    return ""


def slope(ns, ts):
    if len(ns) < 2:
        return float("nan")
    k, _ = np.polyfit(np.log(np.asarray(ns, float)), np.log(np.asarray(ts, float)), 1)
    return float(k)


def fmt_us(t):
    if t is None or not math.isfinite(t):
        return "–"
    if t >= 1e6:
        return f"{t / 1e6:.2f} s"
    if t >= 1000.0:
        return f"{t / 1000.0:.2f} ms"
    if t >= 1.0:
        return f"{t:.1f} µs"
    return f"{t * 1000.0:.0f} ns"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="build/bin", help="folder with bench_ekf, bench_rbpf and bench_smoother (default build/bin)")
    ap.add_argument("--min-time", type=float, default=None, help="--benchmark_min_time per benchmark [s]")
    ap.add_argument("--repetitions", type=int, default=1, help="runs per benchmark; the median is used")
    ap.add_argument("--json-in", action="append", default=[],
                    help="parse this saved JSON (a binary's --benchmark_out or --json-out) instead of running")
    ap.add_argument("--json-out", help="write the combined JSON output here")
    args = ap.parse_args()

    reports = {}
    if args.json_in:
        merged = {"benchmarks": []}
        for path in args.json_in:
            with open(path) as f:
                data = json.load(f)
            # A benchmark binary's JSON output, or this script's --json-out (one per binary).
            for report in [data] if "benchmarks" in data else data.values():
                merged["benchmarks"] += report.get("benchmarks", [])
                merged.setdefault("context", report.get("context", {}))
        for binary, *_ in SERIES:
            reports[binary] = merged
    else:
        for binary in dict.fromkeys(s[0] for s in SERIES):
            path = os.path.join(args.bin, binary)
            if not os.access(path, os.X_OK):
                sys.exit(f"scaling.py: {path}: not found or not executable (build it: ninja -C BUILD {binary})")
            families = [s[1] for s in SERIES if s[0] == binary]
            reports[binary] = run_binary(path, families, args.min_time, args.repetitions)
    if args.json_out:
        with open(args.json_out, "w") as f:
            json.dump({b: r for b, r in reports.items()}, f, indent=1)

    ctx = next(iter(reports.values())).get("context", {})
    if ctx:
        print(f"Machine: {ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, load average "
              f"{', '.join(f'{x:.2f}' for x in ctx.get('load_avg', []))}; times are CPU times per step (per solve for the batch smoother)"
              + (f", median of {args.repetitions} runs" if args.repetitions > 1 else "") + ".\n")
    print("| series | N | time per step | per range | fitted exponent k (all N) | k (upper half) | benchmark's fit | expected |")
    print("|---|---|---:|---:|---:|---:|---|---|")
    failures = []
    for binary, family, label, nname, expected, check in SERIES:
        pts = points(reports[binary], family, args.repetitions)
        if not pts:
            skipped = skip_message(reports[binary], family) if family in SKIPPABLE else None
            if skipped is not None:
                print(f"| {label} | skipped: {skipped} | | | | | | {expected} |")
            else:
                failures.append(f"{family}: no results")
            continue
        ns = sorted(pts)
        ts = [pts[n][0] for n in ns]
        k_all = slope(ns, ts)
        upper = [n for n in ns if n >= math.sqrt(ns[0] * ns[-1])]
        k_up = slope(upper, [pts[n][0] for n in upper])
        for i, n in enumerate(ns):
            first = i == 0
            print(f"| {label if first else ''} | {nname} = {n} | {fmt_us(pts[n][0])} | {fmt_us(pts[n][1])} | "
                  f"{f'{k_all:.2f}' if first else ''} | {f'{k_up:.2f}' if first else ''} | "
                  f"{big_o(reports[binary], family) if first else ''} | {expected if first else ''} |")
        if check is not None and not check(k_all):
            failures.append(f"{label}: fitted exponent {k_all:.2f}, expected {expected}")
    if failures:
        print("\nNOT AS EXPECTED:\n" + "\n".join("- " + f for f in failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
