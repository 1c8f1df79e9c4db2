#!/usr/bin/python3
"""Plots of a rolab Monte-Carlo study folder (rolab study / rolab merge).

    /usr/bin/python3 tools/plot_study.py STUDY_DIR

Reads STUDY_DIR/summary.json and STUDY_DIR/anees.csv and writes into STUDY_DIR/plots/:
  nees_pose.png     pose ANEES per time step (n = 3) with the two-sided 95 % chi-square bounds
                    [chi2_{3N}(0.025), chi2_{3N}(0.975)] / N for the N runs averaged at that step
                    (Bar-Shalom, Li, Kirubarajan 2001, sec. 5.4), one panel per variation and estimator
  nees_beacons.png  the same for beacons (n = 2), when an estimator maps beacons with covariances
  errors.png        distributions over runs of the path error (RMS position error of a run) and of
                    the final position error, one box per variation and estimator
Exit status 3 when matplotlib is missing (this script prints how to install it).
"""
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.stderr.write("plot_study.py: matplotlib is not installed (apt-get install python3-matplotlib)\n")
    sys.exit(3)


def number(text):
    return float(text) if text not in ("", None) else math.nan


def read_series(path):
    """(variation, estimator) -> columns of anees.csv as lists."""
    series = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["variation"], row["estimator"])
            s = series.setdefault(key, {k: [] for k in row if k not in ("variation", "estimator")})
            for k in s:
                s[k].append(number(row[k]))
    return series


def panel_grid(n):
    cols = 1 if n == 1 else 2
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.4 * cols, 3.2 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    return fig, list(axes.flat[:n])


def plot_nees(series, groups, prefix, dim, title, out, burn_in_s):
    checked = {(g["variation"], g["estimator"]): g["anees_" + prefix] for g in groups if g.get("anees_" + prefix)}
    keys = list(checked)
    keys = [k for k in keys if k in series and any(not math.isnan(v) for v in series[k]["anees_" + prefix])]
    if not keys:
        return False
    fig, axes = panel_grid(len(keys))
    for ax, key in zip(axes, keys):
        s = series[key]
        t = s["time_s"]
        lo, hi = s[prefix + "_lower"], s[prefix + "_upper"]
        values = s["anees_" + prefix]
        ax.fill_between(t, lo, hi, color="tab:green", alpha=0.2, step="mid", label="95 % bounds")
        ax.plot(t, values, color="tab:blue", lw=1.0, label="ANEES")
        ax.axhline(dim, color="k", lw=0.6, ls="--", label=f"n = {dim}")
        if any(v > 0 and math.isfinite(v) for v in values):
            ax.set_yscale("log")  # matplotlib warns when there is nothing positive to log-scale
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"ANEES (n = {dim})")
        if burn_in_s > 0:
            ax.axvspan(t[0], burn_in_s, color="0.85", label="burn-in (not checked)")
        frac = 100.0 * (checked[key]["inside_fraction"] or 0.0)
        ax.set_title(f"{key[0]} / {key[1]}: ANEES {checked[key]['mean']:.2f}, {frac:.0f} % of checked steps inside",
                     fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return True


def plot_errors(groups, out):
    labels, path, final = [], [], []
    for g in groups:
        runs = g.get("per_run") or []
        if not runs:
            continue
        labels.append(f"{g['variation']}\n{g['estimator']}")
        path.append([r["path_error_m"] for r in runs if r["path_error_m"] is not None])
        final.append([r["final_error_m"] for r in runs if r["final_error_m"] is not None])
    if not labels:
        return False
    fig, axes = plt.subplots(1, 2, figsize=(max(6.4, 1.6 * len(labels) * 2), 3.6), squeeze=False)
    for ax, data, name in zip(axes[0], (path, final), ("path error (RMS over steps) [m]", "final position error [m]")):
        ax.boxplot(data, labels=labels, showmeans=True)
        ax.set_ylabel(name)
        ax.grid(True, axis="y", alpha=0.3)
        ax.tick_params(axis="x", labelsize=8)
    fig.suptitle("error distributions over runs", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return True


def main():
    if len(sys.argv) != 2:
        sys.stderr.write("usage: plot_study.py STUDY_DIR\n")
        return 2
    root = sys.argv[1]
    with open(os.path.join(root, "summary.json")) as f:
        summary = json.load(f)
    groups = summary["groups"]
    series = read_series(os.path.join(root, "anees.csv"))
    plots = os.path.join(root, "plots")
    os.makedirs(plots, exist_ok=True)
    name = summary["study"]["name"]
    burn_in_s = summary["study"].get("burn_in_s") or 0.0
    runs = summary["study"]["runs"]
    written = []
    if plot_nees(series, groups, "pose", 3, f"{name}: pose NEES over {runs} runs", os.path.join(plots, "nees_pose.png"),
                 burn_in_s):
        written.append("nees_pose.png")
    if plot_nees(series, groups, "beacon", 2, f"{name}: beacon NEES over {runs} runs",
                 os.path.join(plots, "nees_beacons.png"), burn_in_s):
        written.append("nees_beacons.png")
    if plot_errors(groups, os.path.join(plots, "errors.png")):
        written.append("errors.png")
    sys.stderr.write("plot_study.py: wrote " + ", ".join(os.path.join(plots, w) for w in written) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
