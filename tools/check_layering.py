#!/usr/bin/env python3
"""The module layering of rolab, checked on every #include of the tree (a CTest test runs it).

    /usr/bin/python3 tools/check_layering.py [--root DIR]     # exit 1 and one line per violation

Two rules:
1. A module includes only the modules below it (LAYERS). Shared vocabulary lives in core/; the
   algorithm modules (sim, hw, estimator, eval, render) know core only; scenarios/ binds YAML to
   the option structs each algorithm module declares beside itself, so it may include their
   option headers; interop/ converts datasets; tools/ (the command line) wires everything.
2. A header under `<module>/detail/` is that module's own: only files of the module and of its
   tests (tests/<module>/) may include it.
tests/ and bench/ may include any public header.
"""
import argparse
import os
import re
import sys

LAYERS = {
    "core": set(),
    "sim": {"core"},
    "hw": {"core"},
    "estimator": {"core"},
    "eval": {"core"},
    "render": {"core"},
    "scenarios": {"core", "sim", "estimator", "render"},
    "interop": {"core", "hw", "estimator"},
    "tools": {"core", "sim", "hw", "estimator", "eval", "render", "scenarios"},
}
FREE = {"tests", "bench"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def owner(rel):
    """(module, test module) of a file path relative to the root."""
    parts = rel.split("/")
    if parts[0] == "tests" and len(parts) > 2:
        return "tests", parts[1]
    return parts[0], None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    args = ap.parse_args()
    problems = []
    checked = 0
    for top in sorted(set(LAYERS) | FREE):
        base = os.path.join(args.root, top)
        for dirpath, dirs, files in os.walk(base):
            dirs[:] = sorted(d for d in dirs if d != "data")
            for name in sorted(files):
                if not name.endswith((".h", ".cpp")):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, args.root)
                module, test_module = owner(rel)
                with open(path, encoding="utf-8", errors="replace") as f:
                    for lineno, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m or "/" not in m.group(1):
                            continue
                        target = m.group(1)
                        target_module = target.split("/")[0]
                        if target_module not in LAYERS:
                            continue  # a test's own helper ("tests/support/...") or a local folder
                        checked += 1
                        if "/detail/" in target and target_module not in (module, test_module):
                            problems.append(f"{rel}:{lineno}: includes {target}, internal to {target_module}/")
                        elif module in LAYERS and target_module != module and target_module not in LAYERS[module]:
                            allowed = ", ".join(sorted(LAYERS[module])) or "nothing but itself"
                            problems.append(f"{rel}:{lineno}: {module}/ includes {target}; {module}/ may use {allowed}")
    for p in problems:
        print(p)
    print(f"check_layering: {checked} includes checked, {len(problems)} violations", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
