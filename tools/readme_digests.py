#!/usr/bin/env python3
"""Digests of what the README's commands write, to show a change kept behaviour byte for byte.

    /usr/bin/python3 tools/readme_digests.py --bin build/bin                   # print digests
    /usr/bin/python3 tools/readme_digests.py --bin build/bin --check FILE      # compare, exit 1 on a difference
    /usr/bin/python3 tools/readme_digests.py --bin build/bin --write FILE      # (re)write the reference
    --set quick|full   quick (default): the commands that take seconds; full: every README command

Each command runs into a scratch folder; the digest covers every file whose bytes the same seed
must reproduce: dataset/, truth.tum, estimates/ (with the ms_step timing column of the pose-error
CSVs removed), table.csv, and metrics.json with its timing keys removed. Plots, frames, videos and
report.html are left out: they are drawn from those same numbers but carry timings (ms per step) in
their text.
A reference written on one machine holds on another of the same build (ROLAB_STRICT_FP=ON).
"""
import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile

PLAZA = "tests/data/plaza1"
LAB = "tests/data/labyrinth-uwb"
PLAZA_NOISE = ["--set", "range.sigma_m=0.6", "--set", "motion.alpha_dd=0.15",
               "--set", "motion.alpha_tt=0.0001", "--set", "motion.alpha_td=0.0001"]
PLAZA_CAL = ["--set", "range.scale=0.934", "--set", "range.offset=0.02"]
ONLINE = ["--set", "slam.estimate_range_scale=true", "--set", "slam.estimate_range_offset=true"]
GRID = ["--set", "slam.grid_resolution_m=0.5"]
# The README's ekf-loc recipe rows are the filter's trajectory (smoothed by default since 2026-12-25).
FILTER = ["--set", "smooth_trajectory=false"]


def replay(dataset, estimator, *extra, profile=False):
    # The README's recipe rows are without the dataset's shipped profile (rolab.yaml), as they say.
    return ["replay", dataset, *([] if profile else ["--no-profile"]), "--estimator", estimator, "--no-plots", "--quiet",
            *extra]


def run(scenario, *extra):
    return ["run", scenario, "--no-plots", "--quiet", *extra]


# (label, argv after the rolab binary, set). Labels name the README row each command reproduces.
COMMANDS = [
    ("default", run("scenarios/default.yaml", "--no-video"), "quick"),
    ("default_seed8_sigma03", run("scenarios/default.yaml", "--seed", "8", "--no-video",
                                  "--set", "sensors.uwb.sigma_m=0.3"), "quick"),
    ("plaza_loc_calibrated", replay(PLAZA, "ekf-loc", "--beacons-known", *FILTER, *PLAZA_CAL, *PLAZA_NOISE), "quick"),
    ("plaza_loc_uncalibrated", replay(PLAZA, "ekf-loc", "--beacons-known"), "quick"),
    ("plaza_loc_online_pair", replay(PLAZA, "ekf-loc", "--beacons-known", *FILTER, *PLAZA_NOISE, *ONLINE), "quick"),
    ("plaza_loc_online_per_beacon", replay(PLAZA, "ekf-loc", "--beacons-known", *FILTER, *PLAZA_NOISE, *ONLINE,
                                           "--set", "slam.range_calibration_per=beacon"), "quick"),
    ("plaza_loc_drift", replay(PLAZA, "ekf-loc", "--beacons-known", *FILTER, *PLAZA_CAL, *PLAZA_NOISE,
                               "--set", "slam.estimate_heading_drift=true"), "quick"),
    ("labyrinth_loc_offset", replay(LAB, "ekf-loc", "--beacons-known", *FILTER, "--set", "range.sigma_m=0.15",
                                    "--set", "range.offset=-0.12"), "quick"),
    ("labyrinth_loc_raw", replay(LAB, "ekf-loc", "--beacons-known", *FILTER, "--set", "range.sigma_m=0.15"), "quick"),
    ("plaza_slam_calibrated", replay(PLAZA, "ekf-slam", *PLAZA_NOISE, *GRID, *PLAZA_CAL,
                                     "--set", "slam.passes=1"), "quick"),
    ("plaza_slam_calibrated_2pass", replay(PLAZA, "ekf-slam", *PLAZA_NOISE, *GRID, *PLAZA_CAL,
                                           "--set", "slam.second_pass_prior=beacons"), "full"),
    ("plaza_slam_calibrated_map", replay(PLAZA, "ekf-slam", *PLAZA_NOISE, *GRID, *PLAZA_CAL), "full"),
    ("plaza_slam_online", replay(PLAZA, "ekf-slam", *PLAZA_NOISE, *GRID, *ONLINE, "--set", "slam.passes=1"), "full"),
    ("plaza_slam_online_2pass", replay(PLAZA, "ekf-slam", *PLAZA_NOISE, *GRID, *ONLINE,
                                       "--set", "slam.second_pass_prior=beacons"), "full"),
    ("plaza_slam_online_map", replay(PLAZA, "ekf-slam", *PLAZA_NOISE, *GRID, *ONLINE), "full"),
    ("plaza_slam_per_beacon_2pass", replay(PLAZA, "ekf-slam", *PLAZA_NOISE, *GRID, *ONLINE,
                                           "--set", "slam.range_calibration_per=beacon",
                                           "--set", "slam.second_pass_prior=beacons"), "full"),
    ("plaza_rbpf_mc_seed1", replay(PLAZA, "rbpf", "--seed", "1", *PLAZA_CAL, *PLAZA_NOISE,
                                   "--set", "rbpf.representation=mc"), "quick"),
    ("plaza_rbpf_sog_improved_seed1", replay(PLAZA, "rbpf", "--seed", "1", *PLAZA_CAL, *PLAZA_NOISE,
                                             "--set", "rbpf.representation=sog",
                                             "--set", "rbpf.proposal=improved"), "full"),
    ("plaza_rbpf_sog_seed2", replay(PLAZA, "rbpf", "--seed", "2", *PLAZA_CAL, *PLAZA_NOISE,
                                    "--set", "rbpf.representation=sog"), "full"),
    ("plaza_profile_loc", replay(PLAZA, "ekf-loc", "--beacons-known", profile=True), "quick"),
    ("plaza_profile_slam", replay(PLAZA, "ekf-slam", profile=True), "full"),
    ("labyrinth_profile_loc", replay(LAB, "ekf-loc", "--beacons-known", profile=True), "quick"),
    ("djugash_table_2", ["table", "scenarios/djugash_replica.yaml", "--seeds", "2"], "quick"),
    ("djugash_table_20", ["table", "scenarios/djugash_replica.yaml", "--seeds", "20"], "full"),
    ("blanco_replica", run("scenarios/blanco_replica.yaml", "--no-video"), "quick"),
    ("blanco_outliers", run("scenarios/blanco_outliers.yaml", "--no-video"), "full"),
    ("vs_mrpt_20", run("scenarios/vs_mrpt_20.yaml", "--no-video"), "full"),
    ("indoor_nlos", run("scenarios/indoor_nlos.yaml", "--no-video"), "quick"),
    ("moving_beacons", run("scenarios/moving_beacons.yaml", "--no-video"), "quick"),
    ("sonar", run("scenarios/sonar.yaml", "--no-video"), "quick"),
    ("study_ekf_loc", ["study", "scenarios/studies/ekf_loc_consistency.yaml", "--jobs", "2", "--quiet",
                       "--no-plots"], "full"),
]

TIMING_KEYS = {"ms_per_step_mean", "finish_ms", "wall_s", "elapsed_s", "seconds", "runs_per_min", "duration_wall_s"}


def strip_timings(value):
    if isinstance(value, dict):
        return {k: strip_timings(v) for k, v in value.items()
                if k not in TIMING_KEYS and not k.endswith("_ms") and not k.startswith("ms_")}
    if isinstance(value, list):
        return [strip_timings(v) for v in value]
    return value


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def normalized(path, folder):
    with open(path, "rb") as f:
        data = f.read().replace(os.path.abspath(folder).encode(), b"OUT").replace(ROOT.encode(), b"ROOT")
    name = os.path.basename(path)
    if name.endswith(".json"):
        return json.dumps(strip_timings(json.loads(data)), sort_keys=True).encode()
    if name.endswith("_pose_errors.csv") or name == "runs.csv":
        lines = data.decode().splitlines()
        if not lines:
            return data
        header = lines[0].split(",")
        drop = [i for i, h in enumerate(header) if h in ("ms_step", "ms_per_step_mean", "wall_s")]
        out = [",".join(c for i, c in enumerate(line.split(",")) if i not in drop) for line in lines]
        return "\n".join(out).encode()
    return data


def wanted(rel):
    parts = rel.split(os.sep)
    if parts[-1].endswith((".png", ".mp4", ".gif", ".bin", ".log", ".py", ".html")):
        return False
    if "plots" in parts or "frames" in parts or "render" in parts:
        return False
    if parts[-1] in ("scenario.yaml", "replay.json", "study.json", "table.md", "summary.md"):
        return False  # carry paths and option dumps whose layout may change; the numbers are elsewhere
    return True


def digest_folder(folder):
    h = hashlib.sha256()
    count = 0
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        for name in sorted(files):
            full = os.path.join(root, name)
            rel = os.path.relpath(full, folder)
            if not wanted(rel):
                continue
            h.update(rel.encode() + b"\0")
            h.update(hashlib.sha256(normalized(full, folder)).digest())
            count += 1
    return h.hexdigest(), count


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--set", choices=["quick", "full"], default="quick")
    ap.add_argument("--check")
    ap.add_argument("--write")
    ap.add_argument("--only", help="comma-separated labels")
    ap.add_argument("--keep", help="keep the run folders under this folder")
    args = ap.parse_args()
    rolab = os.path.abspath(os.path.join(args.bin, "rolab"))
    root = ROOT
    chosen = [c for c in COMMANDS if args.set == "full" or c[2] == "quick"]
    if args.only:
        labels = set(args.only.split(","))
        chosen = [c for c in chosen if c[0] in labels]
    reference = {}
    if args.check:
        with open(args.check) as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    digest, label = line.split()[:2]
                    reference[label] = digest
    scratch = tempfile.mkdtemp(prefix="rolab-digests-")
    results = {}
    failures = 0
    try:
        for label, argv, _ in chosen:
            out = os.path.join(args.keep or scratch, label)
            if os.path.exists(out):
                shutil.rmtree(out)
            cmd = [rolab, *argv, "--out", out]
            proc = subprocess.run(cmd, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            if proc.returncode != 0:
                print(f"FAILED {label}: exit {proc.returncode}\n{proc.stderr}", file=sys.stderr)
                failures += 1
                continue
            digest, count = digest_folder(out)
            results[label] = digest
            status = ""
            if args.check:
                if label not in reference:
                    status = "  (no reference)"
                elif reference[label] != digest:
                    status = "  DIFFERS"
                    failures += 1
                else:
                    status = "  same"
            print(f"{digest}  {label}  ({count} files){status}", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(scratch, ignore_errors=True)
    if args.write:
        with open(args.write, "w") as f:
            f.write("# sha256 of what each README command writes (tools/readme_digests.py); label; set\n")
            for label, argv, which in COMMANDS:
                if label in results:
                    f.write(f"{results[label]}  {label}  {which}\n")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
