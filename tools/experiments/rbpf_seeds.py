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
  mean of the per-seed values for comparison, and ms_per_step_mean;
  al.ANEES    the beacon NEES after removing the map's frame error: per run, the rigid 2-D fit of all
              estimated beacons onto the truth (Umeyama without scale, as eval/beacon_metrics.h and
              tools/bench/vs_mrpt), then each beacon's NEES of its aligned residual R·m + t − b with its
              own covariance rotated by the fit, R·P·Rᵀ; averaged over every (seed, beacon) pair.
              If the filter's covariances were right apart from a frame error common to the whole
              map, the aligned residual of M beacons keeps 2M − 3 of the 2M degrees of freedom and
              the expected mean is 2·(2M − 3)/(2M) (1.80 for M = 15), exactly so for equal isotropic
              covariances; "lin.exp" is the expectation for the runs' own covariances (the fit
              linearized: E = tr(P_j⁻¹ (A P Aᵀ)_jj) with A the residual projector of the fit).
              Its 95 % bounds are [χ²(0.025, D)/N, χ²(0.975, D)/N] with D = Σ(2M − 3) over the runs;
  gls.ANEES   the same with the rigid fit weighted by the beacons' covariances (minimizing
              Σ rᵀ(R·P·Rᵀ)⁻¹r, Gauss-Newton from the Umeyama fit): under the same hypothesis the
              NEES sum of a run is χ²(2M − 3) (linearized) whatever the covariances, so its expected
              mean is 2·(2M − 3)/(2M) and the bounds above apply to it without approximation;
  per run (--per-run): the map's rigid offset (its centroid shift |c_est − c_true| and rotation)
              and |mean over beacons of the path's position error at the step each beacon entered
              the map| (from the run's beacon_errors.csv and pose_errors.csv: the frame error the
              map could have inherited then).
When several scenarios are given, the beacon RMS of each later scenario is also given as a ratio to
the first one's, label by label. A summary is written to OUT/summary.json.

Runs go to OUT/<scenario>-seed<N> (OUT defaults to /tmp/rolab-seeds); an existing run folder
with a metrics.json is reused unless --fresh is given, so an interrupted sweep resumes.
"""
import argparse
import csv
import json
import math
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np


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


def align_rigid2(a, b):
    """R, t with R a + t ≈ b in least squares (Umeyama without scale; reflection excluded), as
    eval/beacon_metrics.h alignRigid2 and tools/bench/vs_mrpt align_rigid2."""
    ma, mb = a.mean(0), b.mean(0)
    if len(a) == 1:
        return np.eye(2), mb - ma
    h = (a - ma).T @ (b - mb)
    ang = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    r = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    return r, mb - r @ ma


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def frame_diagnostic(run_dir, label, metrics):
    """Aligned beacon NEES and the map's rigid offset of one run (see the module doc)."""
    truth = {}
    with open(os.path.join(run_dir, "dataset", "TL.txt")) as f:
        for line in f:
            v = line.split()
            if v and v[0][0] not in "#%":
                truth[int(v[0])] = (float(v[1]), float(v[2]))
    rows = [r for r in read_csv(os.path.join(run_dir, "estimates", f"{label}_beacons.csv")) if int(r["id"]) in truth]
    m_count = len(rows)
    if m_count < 2:
        return None
    est = np.array([[float(r["x"]), float(r["y"])] for r in rows])
    ref = np.array([truth[int(r["id"])] for r in rows])
    covs = [np.array([[float(r["cov_xx"]), float(r["cov_xy"])], [float(r["cov_xy"]), float(r["cov_yy"])]]) for r in rows]
    # The unaligned NEES from the same files must be rolab's own beacon_nees_mean: both read alike.
    e = est - ref
    nees_un = float(np.mean([e[j] @ np.linalg.solve(covs[j], e[j]) for j in range(m_count)]))
    if abs(nees_un - metrics["beacon_nees_mean"]) > 1e-4 * max(1.0, metrics["beacon_nees_mean"]):
        sys.exit(f"{run_dir}: {label} beacon NEES from the files {nees_un} != metrics.json {metrics['beacon_nees_mean']}")
    r, t = align_rigid2(est, ref)
    res = est @ r.T + t - ref
    nees_al = [float(res[j] @ np.linalg.solve(r @ covs[j] @ r.T, res[j])) for j in range(m_count)]
    # Covariance-weighted fit, from the Umeyama one: a few Gauss-Newton steps on (tx, ty, φ).
    ang, tw = math.atan2(r[1, 0], r[0, 0]), t.copy()
    for _ in range(20):
        rw = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
        jtj, jtr = np.zeros((3, 3)), np.zeros(3)
        for j in range(m_count):
            w = np.linalg.inv(rw @ covs[j] @ rw.T)
            rj = rw @ est[j] + tw - ref[j]
            jac = np.column_stack([np.eye(2), [-(rw @ est[j])[1], (rw @ est[j])[0]]])
            jtj += jac.T @ w @ jac
            jtr += jac.T @ w @ rj
        step = np.linalg.solve(jtj, -jtr)
        tw, ang = tw + step[:2], ang + step[2]
        if np.abs(step).max() < 1e-12:
            break
    rw = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    resw = est @ rw.T + tw - ref
    nees_gls = [float(resw[j] @ np.linalg.solve(rw @ covs[j] @ rw.T, resw[j])) for j in range(m_count)]
    # Linearized fit: residual = A e, A = I − H (HᵀH)⁻¹ Hᵀ, H_j = [I₂, J m_j] (translation, small rotation).
    h = np.zeros((2 * m_count, 3))
    for j in range(m_count):
        h[2 * j:2 * j + 2, 0:2] = np.eye(2)
        h[2 * j:2 * j + 2, 2] = [-est[j, 1], est[j, 0]]
    a = np.eye(2 * m_count) - h @ np.linalg.solve(h.T @ h, h.T)
    p = np.zeros((2 * m_count, 2 * m_count))
    for j in range(m_count):
        p[2 * j:2 * j + 2, 2 * j:2 * j + 2] = covs[j]
    c = a @ p @ a.T
    lin_exp = float(np.mean([np.trace(np.linalg.solve(covs[j], c[2 * j:2 * j + 2, 2 * j:2 * j + 2]))
                             for j in range(m_count)]))
    out = {"beacons": m_count, "nees_mean": nees_un, "nees_aligned_mean": float(np.mean(nees_al)),
           "nees_aligned_sum": float(np.sum(nees_al)), "nees_gls_mean": float(np.mean(nees_gls)),
           "nees_gls_sum": float(np.sum(nees_gls)), "expected_iso": 2.0 * (2 * m_count - 3) / (2 * m_count),
           "expected_linearized": lin_exp, "offset_m": float(np.linalg.norm(est.mean(0) - ref.mean(0))),
           "rotation_deg": math.degrees(math.atan2(r[1, 0], r[0, 0])), "path_error_at_entry_m": float("nan")}
    # Path error when each beacon entered the map (its first non-empty e_<id> in beacon_errors.csv).
    be = os.path.join(run_dir, "estimates", f"{label}_beacon_errors.csv")
    pe = os.path.join(run_dir, "estimates", f"{label}_pose_errors.csv")
    if os.path.exists(be) and os.path.exists(pe):
        pose = {int(x["step"]): (float(x["err_x_m"]), float(x["err_y_m"])) for x in read_csv(pe)}
        entry = {}
        for x in read_csv(be):
            for j in (int(r["id"]) for r in rows):
                if j not in entry and x.get(f"e_{j}", "") != "":
                    entry[j] = int(x["step"])
        errs = [pose[k] for k in entry.values() if k in pose]
        if errs:
            out["path_error_at_entry_m"] = float(np.linalg.norm(np.mean(np.array(errs), axis=0)))
    return out


def summarize(runs, diags):
    """runs: list of metrics.json dicts (one per seed), diags: the runs' {label: frame_diagnostic}
    -> {label: summary}."""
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
        dl = [d[label] for d in diags if d.get(label)]
        al_pairs = sum(d["beacons"] for d in dl)
        al_dof = sum(2 * d["beacons"] - 3 for d in dl)
        al_anees = sum(d["nees_aligned_sum"] for d in dl) / al_pairs if al_pairs else float("nan")
        gls_anees = sum(d["nees_gls_sum"] for d in dl) / al_pairs if al_pairs else float("nan")
        out[label] = {
            "seeds": len(ms),
            "beacon_rms_m": math.sqrt(sum(v * v for v in rmse) / len(rmse)),
            "beacon_rms_aligned_m": math.sqrt(sum(v * v for v in aligned) / len(aligned)),
            "beacon_rmse_worst_m": max(rmse),
            "ate_mean_m": sum(m["ate_rmse_m"] for m in ms) / len(ms),
            "beacon_anees": anees,
            "beacon_anees_bounds95": [lo, hi],
            "beacon_anees_aligned": al_anees,
            "beacon_anees_gls": gls_anees,
            "beacon_anees_aligned_expected_iso": al_dof / al_pairs if al_pairs else float("nan"),
            "beacon_anees_aligned_expected_linearized":
                sum(d["expected_linearized"] * d["beacons"] for d in dl) / al_pairs if al_pairs else float("nan"),
            "beacon_anees_aligned_bounds95": [chi2_ppf(0.025, al_dof) / al_pairs, chi2_ppf(0.975, al_dof) / al_pairs]
                if al_pairs else [float("nan"), float("nan")],
            "map_offset_mean_m": sum(d["offset_m"] for d in dl) / len(dl) if dl else float("nan"),
            "map_rotation_abs_mean_deg": sum(abs(d["rotation_deg"]) for d in dl) / len(dl) if dl else float("nan"),
            "runs": dl,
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
    ap.add_argument("--per-run", action="store_true", help="also print the frame diagnostic of every run")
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
        diags = [{label: frame_diagnostic(os.path.join(args.out, f"{stem}-seed{s}"), label, run["estimators"][label])
                  for label in run["estimators"]} for s, run in zip(seeds, runs)]
        for s, d in zip(seeds, diags):
            for v in d.values():
                if v:
                    v["seed"] = s
        summary["scenarios"][scenario] = summarize(runs, diags)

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
    print("\naligned beacon ANEES: NEES of R·m + t − b with R·P·Rᵀ after the rigid fit of each run's map; "
          "a filter consistent apart from a common frame error gives 2·(2M − 3)/(2M) per beacon "
          "(exact for equal isotropic covariances; lin.exp: for the runs' own covariances)")
    print(f"{'scenario':<28} {'label':<12} {'ANEES':>7} {'al.ANEES':>8} {'expect':>7} {'lin.exp':>7} {'gls.ANEES':>9} "
          f"{'95% bounds':>15} {'offset m':>8} {'|rot| deg':>9}")
    for scenario, labels in summary["scenarios"].items():
        stem = os.path.splitext(os.path.basename(scenario))[0]
        for label, s in labels.items():
            lo, hi = s["beacon_anees_aligned_bounds95"]
            print(f"{stem:<28} {label:<12} {s['beacon_anees']:>7.3f} {s['beacon_anees_aligned']:>8.3f} "
                  f"{s['beacon_anees_aligned_expected_iso']:>7.3f} {s['beacon_anees_aligned_expected_linearized']:>7.3f} "
                  f"{s['beacon_anees_gls']:>9.3f} [{lo:5.3f}, {hi:5.3f}] {s['map_offset_mean_m']:>8.4f} {s['map_rotation_abs_mean_deg']:>9.3f}")
    if args.per_run:
        print(f"\n{'scenario':<28} {'label':<12} {'seed':>4} {'M':>3} {'NEES':>7} {'al.NEES':>7} {'lin.exp':>7} "
              f"{'gls.NEES':>8} {'offset m':>8} {'rot deg':>8} {'path err at entry m':>19}")
        for scenario, labels in summary["scenarios"].items():
            stem = os.path.splitext(os.path.basename(scenario))[0]
            for label, s in labels.items():
                for d in s["runs"]:
                    print(f"{stem:<28} {label:<12} {d['seed']:>4} {d['beacons']:>3} {d['nees_mean']:>7.3f} "
                          f"{d['nees_aligned_mean']:>7.3f} {d['expected_linearized']:>7.3f} {d['nees_gls_mean']:>8.3f} {d['offset_m']:>8.4f} "
                          f"{d['rotation_deg']:>8.3f} {d['path_error_at_entry_m']:>19.4f}")
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
