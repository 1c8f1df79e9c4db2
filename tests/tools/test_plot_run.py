#!/usr/bin/python3
"""tools/plot_run.py as a user meets it (issue 19, item 1): time axes from the run's start, the mean
ms per step from metrics.json with significant digits, and no matplotlib warning — also for an
estimator without a pose covariance (an empty NEES column) and for beacon errors of 0 (a log axis
over no positive value warned "Data has no positive values, and therefore cannot be log-scaled").

    /usr/bin/python3 tests/tools/test_plot_run.py BUILD/bin/rolab SOURCE_DIR

Runs a Plaza1 replay and a short simulated run with --no-plots, then plot_run.py's main() in this
process with every warning an error and the figures captured instead of saved. Exit status 0 when
every check holds, 1 otherwise.
"""
import csv
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import warnings


def load_plot_run(source):
    spec = importlib.util.spec_from_file_location("plot_run", os.path.join(source, "tools", "plot_run.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def figures_of(plot_run, run_dir):
    """{file name: figure} that plot_run.main draws for run_dir, with every warning an error."""
    captured = {}

    def save(fig, path):
        fig.canvas.draw()  # what savefig does: autoscaling (and its warnings) happen here
        captured[os.path.basename(path)] = fig

    plot_run.save = save
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        status = plot_run.main(["plot_run.py", run_dir])
    if status != 0:
        raise AssertionError(f"plot_run.py {run_dir}: exit status {status}")
    return captured


def main():
    binary, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    plot_run = load_plot_run(source)
    tmp = tempfile.mkdtemp(prefix="rolab_plot_run_")
    failures = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            failures.append(what)

    try:
        plaza = os.path.join(tmp, "plaza")
        subprocess.run([binary, "replay", os.path.join(source, "tests", "data", "plaza1"), "--estimator", "ekf-loc",
                        "--beacons-known", "--no-plots", "--quiet", "--out", plaza], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(os.path.join(plaza, "metrics.json")) as f:
            loc = json.load(f)["estimators"]["ekf-loc"]
            ms, fin = loc["ms_per_step_mean"], loc.get("finish_ms")
        figs = figures_of(plot_run, plaza)
        pose = figs.get("ekf-loc_pose.png")
        check(pose is not None, "Plaza1: a pose plot")
        if pose is not None:
            axes = pose.get_axes()
            # ekf-loc smooths its trajectory in finish() (its default): the title names that time too.
            title = axes[2].get_title()
            check(title.startswith(f"mean {ms:.3g} ms per step"),
                  f"Plaza1: the title's mean is metrics.json's {ms:.3g} ms (got {title!r})")
            check(("finish()" in title) == (fin is not None and fin >= 1.0),
                  f"Plaza1: the title names finish() when metrics.json's finish_ms {fin} is 1 ms or more (got {title!r})")
            check("(start at 3856.857 s)" in axes[2].get_xlabel(), f"Plaza1: the x label names the start ({axes[2].get_xlabel()!r})")
            # The first frame is 0.196 s after the start pose (3857.053 - 3856.857).
            x0 = axes[0].get_lines()[0].get_xdata()[0]
            check(0.0 <= x0 < 1.0, f"Plaza1: the time axis starts at the run's start (first point at {x0:.3f} s)")

        # A short simulated run whose estimator had no pose covariance: empty NEES cells.
        short = os.path.join(tmp, "short")
        subprocess.run([binary, "run", os.path.join(source, "tests", "tools", "short.yaml"), "--no-plots", "--no-video",
                        "--quiet", "--out", short], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        path = os.path.join(short, "estimates", "ekf-loc_pose_errors.csv")
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        nees = rows[0].index("nees_pose")
        for r in rows[1:]:
            r[nees] = ""
        with open(path, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows(rows)
        # And a map exactly right from the first step: beacon errors of 0 (a log axis over zeros warned).
        with open(os.path.join(short, "estimates", "ekf-loc_beacon_errors.csv"), "w") as f:
            f.write("step,time_s,mapped,rmse_m,rmse_aligned_m,nees_mean,e_1\n1,0.1,1,0,0,,0\n2,0.2,1,0,0,,0\n")
        try:
            figs = figures_of(plot_run, short)
            check("ekf-loc_pose.png" in figs, "no pose covariance: a pose plot, and no warning")
            if "ekf-loc_pose.png" in figs:
                check(figs["ekf-loc_pose.png"].get_axes()[1].get_yscale() == "linear",
                      "no pose covariance: the empty NEES axis is not log-scaled")
                check(figs["ekf-loc_pose.png"].get_axes()[2].get_xlabel() == "time since the start [s]",
                      "a simulated run starts at 0 s: the label says no more")
            check("ekf-loc_beacon_errors.png" in figs and
                  figs["ekf-loc_beacon_errors.png"].get_axes()[0].get_yscale() == "linear",
                  "beacon errors of 0: plotted on a linear axis, and no warning")
        except Exception as e:  # a warning turned error, or any failure of the script
            check(False, f"no pose covariance, beacon errors of 0: plot_run.py raised {type(e).__name__}: {e}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
