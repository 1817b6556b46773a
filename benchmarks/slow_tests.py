"""Run the validation tests too long for CI (`pytest -m slow`) and record their outcome.

CI (`.ci/run`) deselects the tests marked `slow` (pyproject.toml's addopts) to stay within
its 20-minute budget; this script is where they run: every slow test, on pytest-xdist's
workers like CI, with each test's outcome and duration written to
benchmarks/results/slow_tests.json. `--quick` collects them only (that they import and
parametrise), in seconds. Exit status: pytest's (a failed slow test fails the suite).

    python benchmarks/slow_tests.py [--quick] [-- extra pytest arguments]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import write

ROOT = Path(__file__).resolve().parents[1]


def outcomes(report: Path) -> list[dict]:
    """One row per test from pytest's JUnit XML: id, outcome, seconds, message."""
    import xml.etree.ElementTree as ET

    rows = []
    for case in ET.parse(report).getroot().iter("testcase"):
        marks = [c for c in case if c.tag in ("failure", "error", "skipped")]
        message = marks[0].get("message", "") if marks else ""
        outcome = {"failure": "failed", "error": "error", "skipped": "skipped"}[marks[0].tag] if marks else "passed"
        if outcome == "skipped" and marks[0].get("type") == "pytest.xfail":
            outcome = "xfailed"
        rows.append({"test": f"{case.get('classname')}::{case.get('name')}", "outcome": outcome,
                     "seconds": float(case.get("time", 0.0)), "message": message[:300]})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="collect the slow tests only")
    ap.add_argument("pytest_args", nargs="*", help="passed on to pytest (after --)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "slow.xml"
        cmd = [sys.executable, "-m", "pytest", "-m", "slow", "-p", "no:cacheprovider", f"--junitxml={report}",
               *(["--collect-only", "-q"] if args.quick else []), *args.pytest_args]
        print("slow_tests: " + " ".join(cmd[1:]), flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call(cmd, cwd=ROOT)
        wall = time.perf_counter() - t0
        rows = outcomes(report) if report.exists() and not args.quick else []
    counts = {k: sum(r["outcome"] == k for r in rows) for k in ("passed", "failed", "error", "xfailed", "skipped")}
    path = write("slow_tests", {"command": " ".join(cmd[1:3] + cmd[3:5]), "quick": args.quick, "exit": rc,
                                "wall_s": wall, "counts": counts, "tests": rows})
    print(f"slow_tests: exit {rc} in {wall:.0f} s: {json.dumps(counts)}; wrote {path}")
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
