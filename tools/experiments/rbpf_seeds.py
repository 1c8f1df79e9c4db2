#!/usr/bin/python3
"""Multi-seed driver for the particle filter's experiments (issue 9): runs `rolab run` on one or more
scenarios for a range of seeds, reads each run's metrics.json and prints, per scenario and
estimator label, the beacon and path errors and the beacon NEES over all seeds.

    /usr/bin/python3 tools/experiments/rbpf_seeds.py scenarios/blanco_replica.yaml \
        scenarios/blanco_outliers.yaml --seeds 1-20

Numbers printed (per label, over the seeds):
  beacon RMS  sqrt(mean over seeds of beacon_rmse_m²): the RMS over every (seed, beacon) pair,
              since every run maps the same number of beacons; also the aligned one and the worst seed;
  ATE         mean of ate_rmse_m;
  ANEES       sum over seeds of beacon_nees_mean·beacons_matched / sum of beacons_matched: the beacon
              2-D NEES averaged over every (seed, beacon) pair, with the two-sided 95 % bounds
              [χ²(0.025, 2N)/N, χ²(0.975, 2N)/N] for N such pairs. The beacons of one run share
              the path's error, so they are not independent: the bounds are a reference, not a test;
  mean of the per-seed values for comparison, and ms_per_step_mean.
When several scenarios are given, the beacon RMS of each later scenario is also given as a ratio to
the first one's, label by label. A summary is written to OUT/summary.json.

Runs go to OUT/<scenario>-seed<N> (OUT defaults to /tmp/rolab-seeds); an existing run folder
with a metrics.json is reused unless --fresh is given, so an interrupted sweep resumes.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor


def chi2_ppf(p, dof):
    """χ² quantile; scipy when present, else the Wilson–Hilferty approximation (error < 1e-3
    relative for the dof ≥ 40 used here)."""
    try:
        from scipy.stats import chi2  # noqa: PLC0415
        return float(chi2.ppf(p, dof))
    except ImportError:
        # Acklam-free normal quantile by bisection on erf: slow but exact enough.
        lo, hi = -10.0, 10.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if 0.5 * (1.0 + math.erf(mid / math.sqrt(2.0))) < p:
                lo = mid
            else:
                hi = mid
        z = 0.5 * (lo + hi)
        k = float(dof)
        return k * (1.0 - 2.0 / (9.0 * k) + z * math.sqrt(2.0 / (9.0 * k))) ** 3


def parse_seeds(text):
    seeds = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-", 1)
            seeds.extend(range(int(a), int(b) + 1))
        else:
            seeds.append(int(part))
    return seeds


def run_one(rolab, scenario, seed, out_dir, sets, fresh):
    metrics = os.path.join(out_dir, "metrics.json")
    if os.path.exists(metrics) and not fresh:
        with open(metrics) as f:
            return json.load(f)
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)
    cmd = [rolab, "run", scenario, "--seed", str(seed), "--out", out_dir, "--no-video", "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    with open(metrics) as f:
        return json.load(f)


def summarize(runs):
    """runs: list of metrics.json dicts (one per seed) -> {label: summary}."""
    labels = sorted(runs[0]["estimators"].keys())
    out = {}
    for label in labels:
        ms = [r["estimators"][label] for r in runs]
        rmse = [m["beacon_rmse_m"] for m in ms]
        aligned = [m["beacon_rmse_aligned_m"] for m in ms]
        counts = [m["beacons_matched"] for m in ms]
        nees = [m["beacon_nees_mean"] for m in ms]
        n_pairs = sum(c for c, v in zip(counts, nees) if v is not None and math.isfinite(v))
        nees_sum = sum(c * v for c, v in zip(counts, nees) if v is not None and math.isfinite(v))
        anees = nees_sum / n_pairs if n_pairs else float("nan")
        lo = chi2_ppf(0.025, 2 * n_pairs) / n_pairs if n_pairs else float("nan")
        hi = chi2_ppf(0.975, 2 * n_pairs) / n_pairs if n_pairs else float("nan")
        nees_sorted = sorted(v for v in nees if v is not None)
        out[label] = {
            "seeds": len(ms),
            "beacon_rms_m": math.sqrt(sum(v * v for v in rmse) / len(rmse)),
            "beacon_rms_aligned_m": math.sqrt(sum(v * v for v in aligned) / len(aligned)),
            "beacon_rmse_worst_m": max(rmse),
            "ate_mean_m": sum(m["ate_rmse_m"] for m in ms) / len(ms),
            "beacon_anees": anees,
            "beacon_anees_bounds95": [lo, hi],
            "beacon_pairs": n_pairs,
            "beacon_nees_median_seed": nees_sorted[len(nees_sorted) // 2] if nees_sorted else float("nan"),
            "ms_per_step_mean": sum(m["ms_per_step_mean"] for m in ms) / len(ms),
            "beacons_matched_min": min(counts),
            "degenerate_steps": sum(m.get("degenerate_steps", 0) for m in ms),
        }
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenarios", nargs="+", help="scenario YAML files; the first is the reference for ratios")
    ap.add_argument("--seeds", default="1-20", help="e.g. 1-20 or 1,3,5 (default 1-20)")
    ap.add_argument("--rolab", default="build/bin/rolab", help="the rolab binary (default build/bin/rolab)")
    ap.add_argument("--out", default="/tmp/rolab-seeds", help="folder for the run folders")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="passed to every run")
    ap.add_argument("--jobs", type=int, default=1, help="runs in parallel (default 1)")
    ap.add_argument("--fresh", action="store_true", help="rerun even where a run folder exists")
    args = ap.parse_args()

    if not os.access(args.rolab, os.X_OK):
        sys.exit(f"{args.rolab}: not an executable (build first, or pass --rolab)")
    seeds = parse_seeds(args.seeds)
    os.makedirs(args.out, exist_ok=True)
    summary = {"seeds": seeds, "set": args.set, "scenarios": {}}
    for scenario in args.scenarios:
        stem = os.path.splitext(os.path.basename(scenario))[0]
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            runs = list(pool.map(lambda s: run_one(args.rolab, scenario, s,
                                                   os.path.join(args.out, f"{stem}-seed{s}"), args.set, args.fresh),
                                 seeds))
        summary["scenarios"][scenario] = summarize(runs)

    ref = summary["scenarios"][args.scenarios[0]]
    print(f"seeds {args.seeds} ({len(seeds)}), rolab {args.rolab}" + (f", --set {' '.join(args.set)}" if args.set else ""))
    print(f"{'scenario':<28} {'label':<12} {'beacon RMS':>10} {'aligned':>8} {'worst':>7} {'ATE':>7} "
          f"{'ANEES':>7} {'95% bounds':>15} {'med.seed':>8} {'ms/step':>8} {'vs first':>8}")
    for scenario, labels in summary["scenarios"].items():
        stem = os.path.splitext(os.path.basename(scenario))[0]
        for label, s in labels.items():
            ratio = s["beacon_rms_m"] / ref[label]["beacon_rms_m"] if label in ref else float("nan")
            s["beacon_rms_ratio_to_first"] = ratio
            lo, hi = s["beacon_anees_bounds95"]
            print(f"{stem:<28} {label:<12} {s['beacon_rms_m']:>10.4f} {s['beacon_rms_aligned_m']:>8.4f} "
                  f"{s['beacon_rmse_worst_m']:>7.3f} {s['ate_mean_m']:>7.4f} {s['beacon_anees']:>7.3f} "
                  f"[{lo:5.3f}, {hi:5.3f}] {s['beacon_nees_median_seed']:>8.3f} {s['ms_per_step_mean']:>8.3f} "
                  f"{ratio:>8.3f}")
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
