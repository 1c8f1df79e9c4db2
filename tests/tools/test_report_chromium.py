#!/usr/bin/python3
"""report.html in a browser: headless Chromium (Debian's chromium package) opens the reports of a
run, of a compare folder, of a run whose video is linked and of a study, and this script checks
what a user would see:
  - no console message, script error or failed load (the page's own hooks record them in
    <pre id="selftest"> when opened with #selftest; Chromium's stderr has every console message);
  - the metrics table holds every number of metrics.json (summary.json for the study; data-value
    exact, the shown text to its 6 significant digits, "-" for null);
  - every <video> loads and decodes (readyState >= 2) with a positive duration and a frame size,
    embedded or, over the embed limit, linked beside the report.
Then it breaks a copy of the run report four ways (a script error, a wrong number, a corrupt video,
an external image) and requires each to be caught: a check that cannot fail proves nothing.

    /usr/bin/python3 tests/tools/test_report_chromium.py BUILD/bin/rolab SOURCE_DIR

Exit status 0 when every check holds, 1 otherwise (each problem on stderr). Needs /usr/bin/chromium
(tools/dev.sh installs it); without it the test fails rather than skips.
"""
import html.parser
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

CHROMIUM = os.environ.get("ROLAB_CHROMIUM", "/usr/bin/chromium")


class Page(html.parser.HTMLParser):
    """The cells (td with data-key) and the selftest output of a dumped DOM."""

    def __init__(self):
        super().__init__()
        self.cells = {}
        self.selftest = None
        self.selftest_done = None
        self._cell = None
        self._in_selftest = False
        self._text = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "td" and "data-key" in a:
            self._cell = (a.get("data-run", ""), a.get("data-col", ""), a["data-key"], a.get("data-value"))
            self._text = []
        elif tag == "pre" and a.get("id") == "selftest":
            self._in_selftest = True
            self.selftest_done = a.get("data-done")
            self._text = []

    def handle_data(self, data):
        if self._cell is not None or self._in_selftest:
            self._text.append(data)

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            run, col, key, value = self._cell
            self.cells[(run, col, key)] = (value, "".join(self._text))
            self._cell = None
        elif tag == "pre" and self._in_selftest:
            self.selftest = "".join(self._text)
            self._in_selftest = False


def open_in_chromium(report, profile):
    """(dumped DOM, console lines) of `report` opened with #selftest."""
    url = "file://" + os.path.abspath(report) + "#selftest"
    cmd = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-extensions", "--user-data-dir=" + profile, "--enable-logging=stderr", "--v=0",
           "--virtual-time-budget=10000", "--dump-dom", url]
    env = dict(os.environ, HOME=profile)
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=180, env=env)
    console = [line for line in proc.stderr.splitlines() if ":CONSOLE" in line]
    if proc.returncode != 0:
        console.append(f"chromium exited with status {proc.returncode}: {proc.stderr[-500:]}")
    return proc.stdout, console


def run_cells(run, metrics):
    """(data-run, data-col, data-key, value) of every scalar metric of a metrics.json's estimators."""
    return [(run, label, key, value) for label, m in metrics["estimators"].items() for key, value in m.items()]


def flat(prefix, value, out):
    if isinstance(value, dict):
        for k, v in value.items():
            flat(f"{prefix}.{k}" if prefix else k, v, out)
    elif not isinstance(value, list):
        out.append((prefix, value))


def study_cells(summary):
    """The same for a summary.json: a column per group ("variation / estimator"), dotted keys."""
    cells = []
    for g in summary["groups"]:
        pairs = []
        for k, v in g.items():
            if k not in ("variation", "estimator", "per_run", "failed_runs"):
                flat(k, v, pairs)
        cells += [("", f"{g['variation']} / {g['estimator']}", k, v) for k, v in pairs]
    return cells


def check_report(report, expected, videos, profile):
    """Problems of `report`; `expected` = [(data-run, data-col, data-key, value)], `videos` = how many."""
    problems = []
    dom, console = open_in_chromium(report, profile)
    problems += ["console: " + c for c in console]
    page = Page()
    page.feed(dom)
    if page.selftest is None:
        return problems + ["no <pre id=selftest> in the loaded page (did the report's script run?)"]
    if page.selftest_done != "yes":
        problems.append(f"the videos did not finish loading (data-done={page.selftest_done!r})")
    try:
        st = json.loads(page.selftest)
    except ValueError:
        return problems + [f"selftest output is not JSON: {page.selftest[:200]!r}"]
    problems += ["page error: " + e for e in st.get("errors", [])]
    if len(st.get("videos", [])) != videos:
        problems.append(f"{len(st.get('videos', []))} video elements, expected {videos}")
    for v in st.get("videos", []):
        d = v.get("duration")
        if v.get("state") != "loaded" or not isinstance(d, (int, float)) or not d > 0 or not math.isfinite(d):
            problems.append(f"video {v.get('id')}: state {v.get('state')}, duration {d}, error {v.get('error')}")
        elif (v.get("readyState") or 0) < 2 or not (v.get("width") or 0) > 0:
            problems.append(f"video {v.get('id')}: no decoded frame (readyState {v.get('readyState')}, width {v.get('width')})")
    checked = 0
    for run, label, key, value in expected:
        if isinstance(value, bool) or not (value is None or isinstance(value, (int, float))):
            continue
        cell = page.cells.get((run, label, key))
        if cell is None:
            problems.append(f"no table cell for {run or 'the run'} / {label} / {key}")
            continue
        checked += 1
        exact, shown = cell
        if value is None:
            if exact != "null" or shown.strip() != "-":
                problems.append(f"{label} {key}: null in the JSON, cell {exact!r} shown {shown!r}")
            continue
        try:
            ok = float(exact) == float(value) and abs(float(shown) - value) <= 5e-6 * abs(value)
        except ValueError:
            ok = False
        if not ok:
            problems.append(f"{label} {key}: the JSON has {value!r}, cell {exact!r} shown {shown!r}")
    if checked < 12:
        problems.append(f"only {checked} metric cells checked")
    return problems


def rolab(binary, *args, cwd, env=None):
    proc = subprocess.run([binary, *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          env=env)
    if proc.returncode != 0:
        raise SystemExit(f"rolab {' '.join(args)}: exit {proc.returncode}\n{proc.stderr}")
    return proc.stdout


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    binary, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    if not os.access(CHROMIUM, os.X_OK):
        print(f"{CHROMIUM} not found: install Debian's chromium (tools/dev.sh does)", file=sys.stderr)
        return 1
    tmp = tempfile.mkdtemp(prefix="rolab_report_chromium_")
    failures = []
    try:
        short = os.path.join(source, "tests", "tools", "short.yaml")
        a, b, cmp_dir = (os.path.join(tmp, n) for n in ("a", "b", "cmp"))
        rolab(binary, "run", short, "--quiet", "--set", "output.frames=false", "--out", a, cwd=tmp)
        rolab(binary, "run", short, "--quiet", "--set", "output.frames=false", "--seed", "4", "--out", b, cwd=tmp)
        rolab(binary, "compare", a, b, "--quiet", "--out", cmp_dir, cwd=tmp)
        # A video over the embed limit (1000 bytes standing in for 50 MB) is linked: it must play too.
        linked = os.path.join(tmp, "linked")
        rolab(binary, "run", short, "--quiet", "--no-plots", "--set", "output.frames=false", "--out", linked, cwd=tmp,
              env=dict(os.environ, ROLAB_REPORT_EMBED_LIMIT_BYTES="1000"))
        with open(os.path.join(a, "metrics.json")) as f:
            ma = json.load(f)
        with open(os.path.join(b, "metrics.json")) as f:
            mb = json.load(f)
        with open(os.path.join(linked, "metrics.json")) as f:
            ml = json.load(f)
        # A study folder's report: the shipped example (100 short runs), its summary.json numbers.
        study = os.path.join(tmp, "study")
        rolab(binary, "study", os.path.join(source, "scenarios", "studies", "ekf_loc_consistency.yaml"), "--out", study,
              "--jobs", "2", "--quiet", cwd=tmp)
        with open(os.path.join(study, "summary.json")) as f:
            summary = json.load(f)
        profile = os.path.join(tmp, "profile")

        for name, report, expected, videos in (
                ("run", os.path.join(a, "report.html"), run_cells("", ma), 1),
                ("compare", os.path.join(cmp_dir, "report.html"), run_cells("a", ma) + run_cells("b", mb), 2),
                ("linked-video run", os.path.join(linked, "report.html"), run_cells("", ml), 1),
                ("study", os.path.join(study, "report.html"), study_cells(summary), 0)):
            problems = check_report(report, expected, videos, profile)
            print(f"{name} report: {'ok' if not problems else str(len(problems)) + ' problems'}")
            failures += [f"{name} report: {p}" for p in problems]

        # The checks must be able to fail: four broken copies of the run report, each caught.
        with open(os.path.join(a, "report.html")) as f:
            good = f.read()
        ate = re.search(r'data-col="ekf-loc" data-key="ate_rmse_m" data-value="[^"]*">([^<]*)<', good)
        video = re.search(r'src="data:video/mp4;base64,([^"]*)"', good)
        if ate is None or video is None:
            failures.append("run report: no ate_rmse_m cell or no embedded video to break")
        else:
            payload = video.group(1)
            broken = {
                "script error": good.replace("</body>", "<script>notDefinedAnywhere();</script></body>"),
                "wrong number": good[:ate.start(1)] + "9.99999" + good[ate.end(1):],
                "corrupt video": good.replace(payload, payload[:len(payload) // 3 // 4 * 4]),
                "external image": good.replace("</body>", '<img src="https://example.invalid/x.png" alt="x"></body>'),
            }
            for what, text in broken.items():
                path = os.path.join(a, "broken.html")
                with open(path, "w") as f:
                    f.write(text)
                problems = check_report(path, run_cells("", ma), 1, profile)
                print(f"broken ({what}): {'caught: ' + problems[0] if problems else 'NOT CAUGHT'}")
                if not problems:
                    failures.append(f"a report with a {what} passed the checks")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for f in failures:
        print("FAIL " + f, file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
