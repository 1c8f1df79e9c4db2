#!/usr/bin/python3
"""Plots of one run folder (rolab run / rolab replay), written as PNGs into RUN_DIR/plots/.

    /usr/bin/python3 tools/plot_run.py RUN_DIR

Per estimator label found in RUN_DIR/estimates/:
  <label>_beacon_errors.png  from <label>_beacon_errors.csv: the unaligned error of every beacon
                             over time (a line per beacon, starting when it enters the map, as in
                             Blanco et al., ICRA 2008, fig. 5) and their RMS;
  <label>_pose.png           from <label>_pose_errors.csv, when the run has it: position error,
                             pose NEES with the two-sided 95 % χ² bounds of one run (n = 3:
                             [χ²(0.025, 3), χ²(0.975, 3)] = [0.216, 9.348]) and milliseconds per step
                             (the title's mean is metrics.json's ms_per_step_mean, "-" when null,
                             and its finish_ms when 1 ms or more: a batch method's offline pass).
Time axes count from the run's start: the first stamp of estimates/<label>.tum (the estimator's
start pose; a replay of Plaza starts at 3856.857 s), said in the axis label when it is not 0.
A log axis is used only when the series has a positive value (matplotlib warns otherwise).
`rolab run` and `rolab replay` call this script on every run folder (before it is renamed into
place) unless output.plots is false or --no-plots is given; a copy sits beside the rolab binary.
Exit status 3 means matplotlib is missing (one line on stderr; the run itself does not fail).
Needs numpy and matplotlib (Debian python3-numpy, python3-matplotlib). The output is deterministic:
fixed size and dpi, the Agg backend, no creation date or software version in the files.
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
    # Exit status 3 tells rolab run "no matplotlib": this line is the one warning the user sees.
    sys.stderr.write("plot_run.py: plots skipped: matplotlib is not installed for " + sys.executable +
                     " (apt-get install python3-matplotlib)\n")
    sys.exit(3)

# Same bytes for the same data: no timestamps or version strings, fixed hash salt for SVG ids.
matplotlib.rcParams["svg.hashsalt"] = "rolab"
matplotlib.rcParams["path.simplify"] = False
PNG_METADATA = {"Software": None}
FIGSIZE = (8.0, 4.5)  # inches
DPI = 120
# Two-sided 95 % bounds of the NEES of one 3-D state (x, y, θ): chi2.ppf([0.025, 0.975], 3).
NEES3_BOUNDS = (0.2158, 9.3484)


def read_csv(path):
    """Columns of a CSV file as lists of floats (empty cells -> NaN); returns (header, columns)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}:1:1: empty file, expected a header line")
    header = rows[0]
    cols = {h: [] for h in header}
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ValueError(f"{path}:{line_no}:1: {len(row)} fields, expected {len(header)} as in the header")
        for h, cell in zip(header, row):
            try:
                cols[h].append(float(cell) if cell != "" else math.nan)
            except ValueError:
                raise ValueError(f"{path}:{line_no}: column {h!r}: expected a number, got {cell!r}") from None
    return header, cols


def run_start(run_dir, label, times):
    """The run's start time: the first stamp of estimates/<label>.tum, else the first of `times`, else 0."""
    try:
        with open(os.path.join(run_dir, "estimates", f"{label}.tum")) as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    return float(line.split()[0])
    except (OSError, ValueError, IndexError):
        pass
    finite = [v for v in times if not math.isnan(v)]
    return finite[0] if finite else 0.0


def time_axis(times, start):
    """(times since the start, axis label)."""
    label = "time since the start [s]"
    if start != 0.0:
        label += f" (start at {start:.3f} s)"
    return [v - start for v in times], label


def log_scale_if_positive(ax, *series):
    """A log y axis when some value is positive and finite; linear otherwise (nothing to log-scale)."""
    if any(v > 0 and math.isfinite(v) for s in series for v in s):
        ax.set_yscale("log")


def metric(run_dir, label, key):
    """metrics.json's `key` of `label`: a number, None when null, NaN when missing or unreadable."""
    try:
        with open(os.path.join(run_dir, "metrics.json")) as f:
            m = json.load(f)["estimators"][label]
    except (OSError, ValueError, KeyError, TypeError):
        return math.nan
    v = m.get(key, math.nan) if isinstance(m, dict) else math.nan
    return v if v is None or isinstance(v, (int, float)) else math.nan


def save(fig, path):
    fig.savefig(path, dpi=DPI, metadata=PNG_METADATA)
    plt.close(fig)


def plot_beacon_errors(path, label, out_path, run_dir):
    header, cols = read_csv(path)
    for needed in ("time_s", "rmse_m"):
        if needed not in cols:
            raise ValueError(f"{path}:1:1: no column {needed!r} in the header")
    t, xlabel = time_axis(cols["time_s"], run_start(run_dir, label, cols["time_s"]))
    beacons = [h for h in header if h.startswith("e_")]
    fig, ax = plt.subplots(figsize=FIGSIZE)
    cmap = plt.get_cmap("tab20")
    for k, h in enumerate(beacons):
        if all(math.isnan(v) for v in cols[h]):
            continue
        ax.plot(t, cols[h], lw=0.9, color=cmap(k % 20), label=f"#{h[2:]}")
    ax.plot(t, cols["rmse_m"], lw=2.2, color="black", label="RMS")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("beacon error, unaligned [m]")
    finals = [v for v in cols["rmse_m"] if not math.isnan(v)]
    final = f", final RMS {finals[-1]:.3f} m" if finals else ""
    ax.set_title(f"{label}: beacon errors over time{final}")
    log_scale_if_positive(ax, cols["rmse_m"], *(cols[h] for h in beacons))
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7, ncol=2, loc="upper right", frameon=False)
    fig.tight_layout()
    save(fig, out_path)


def plot_pose(path, label, out_path, run_dir):
    _, cols = read_csv(path)
    for needed in ("time_s", "pos_error_m", "nees_pose", "ms_step"):
        if needed not in cols:
            raise ValueError(f"{path}:1:1: no column {needed!r} in the header")
    t, xlabel = time_axis(cols["time_s"], run_start(run_dir, label, cols["time_s"]))
    fig, axes = plt.subplots(3, 1, figsize=(FIGSIZE[0], 1.6 * FIGSIZE[1]), sharex=True)
    axes[0].plot(t, cols["pos_error_m"], lw=0.9, color="tab:blue")
    axes[0].set_ylabel("position error [m]")
    axes[0].set_title(f"{label}: pose errors")
    nees = cols["nees_pose"]
    axes[1].plot(t, nees, lw=0.7, color="tab:red", label="NEES (x, y, θ)")
    for b in NEES3_BOUNDS:
        axes[1].axhline(b, color="black", lw=0.8, ls="--")
    finite = [v for v in nees if not math.isnan(v)]
    inside = sum(NEES3_BOUNDS[0] <= v <= NEES3_BOUNDS[1] for v in finite)
    if finite:
        axes[1].set_title(f"NEES inside the 95 % bounds [{NEES3_BOUNDS[0]:.3f}, {NEES3_BOUNDS[1]:.3f}] "
                          f"at {100.0 * inside / len(finite):.1f} % of the steps", fontsize=9)
    else:
        axes[1].set_title("no pose NEES (the estimator gives no pose covariance)", fontsize=9)
    log_scale_if_positive(axes[1], nees)
    axes[1].set_ylabel("pose NEES")
    axes[2].plot(t, cols["ms_step"], lw=0.6, color="tab:green")
    # The mean of every step as rolab measured it (metrics.json), not of the CSV's rounded column;
    # significant digits: a batch method's steps only record (microseconds; "%.3f" printed 0.000)
    # and its work is the offline pass in finish(), said beside it when it took 1 ms or more.
    mean = metric(run_dir, label, "ms_per_step_mean")
    finish = metric(run_dir, label, "finish_ms")
    extra = ""
    if isinstance(finish, (int, float)) and finish >= 1.0:
        extra = f", finish() {finish / 1000.0:.3g} s" if finish >= 1000.0 else f", finish() {finish:.3g} ms"
    if mean is None:
        axes[2].set_title(f"mean - ms per step (no steps){extra}", fontsize=9)
    elif not math.isnan(mean):
        axes[2].set_title(f"mean {mean:.3g} ms per step{extra}", fontsize=9)
    axes[2].set_ylabel("ms per step")
    axes[2].set_xlabel(xlabel)
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.5)
    fig.tight_layout()
    save(fig, out_path)


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(argv) == 2 else 2
    run_dir = argv[1]
    est_dir = os.path.join(run_dir, "estimates")
    if not os.path.isdir(est_dir):
        print(f"{run_dir}: not a run folder (no estimates/)", file=sys.stderr)
        return 1
    names = sorted(os.listdir(est_dir))
    labels = sorted({n[: -len(".tum")] for n in names if n.endswith(".tum")} |
                    {n[: -len("_beacon_errors.csv")] for n in names if n.endswith("_beacon_errors.csv")})
    out_dir = os.path.join(run_dir, "plots")
    os.makedirs(out_dir, exist_ok=True)
    written = []
    try:
        for label in labels:
            be = os.path.join(est_dir, f"{label}_beacon_errors.csv")
            if os.path.exists(be):
                out = os.path.join(out_dir, f"{label}_beacon_errors.png")
                plot_beacon_errors(be, label, out, run_dir)
                written.append(out)
            pe = os.path.join(est_dir, f"{label}_pose_errors.csv")
            if os.path.exists(pe):
                out = os.path.join(out_dir, f"{label}_pose.png")
                plot_pose(pe, label, out, run_dir)
                written.append(out)
    except ValueError as e:
        print(e, file=sys.stderr)
        return 1
    for w in written:
        print(w)
    if not written:
        print(f"{run_dir}: nothing to plot (no <label>_beacon_errors.csv or <label>_pose_errors.csv)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
