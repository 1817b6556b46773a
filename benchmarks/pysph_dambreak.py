"""PySPH's own 2D dam break (pysph.examples.dam_break_2d, WCSPH scheme), timed: run it
with PySPH's Python (its own venv) and it prints one JSON line.

    PYSPH_PYTHON -m pip install pysph            # in a venv of its own
    PYSPH_PYTHON benchmarks/pysph_dambreak.py --dx 0.015 --tf 0.05 [--openmp]

PySPH compiles its generated code on the first call and caches it (~/.pysph): run the
script twice and take the second figure (`--warm` runs a short warm-up in a child
process first). Two runs of the application in one process crashed PySPH 1.0b2 here
(segmentation fault), hence the child process.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time


def run_once(dx, tf, openmp, out):
    from pysph.examples.dam_break_2d import DamBreak2D

    app = DamBreak2D(fname="db", output_dir=out)
    args = ["--dx", str(dx), "--tf", str(tf), "--disable-output", "-q"] + (["--openmp"] if openmp else [])
    t0 = time.perf_counter()
    app.run(args)
    wall = time.perf_counter() - t0
    n = sum(pa.get_number_of_particles() for pa in app.particles)
    n_fluid = sum(pa.get_number_of_particles() for pa in app.particles if pa.name == "fluid")
    return {"wall_s": wall, "steps": int(app.solver.count), "particles": int(n), "fluid_particles": int(n_fluid),
            "dt": float(app.solver.dt)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.015)
    ap.add_argument("--tf", type=float, default=0.05)
    ap.add_argument("--openmp", action="store_true")
    ap.add_argument("--warm", action="store_true", help="compile in a short child run first")
    a = ap.parse_args()
    if a.warm:
        import subprocess
        import sys

        t0 = time.perf_counter()
        subprocess.run([sys.executable, __file__, "--dx", str(a.dx), "--tf", "0.001"] + (["--openmp"] if a.openmp else []),
                       check=True, capture_output=True)
        warm_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as out:
        r = run_once(a.dx, a.tf, a.openmp, out)
    r["particle_steps_per_s"] = r["particles"] * r["steps"] / r["wall_s"]
    r["warmup_wall_s"] = warm_s if a.warm else None
    r["openmp"] = a.openmp
    import pysph

    r["pysph"] = pysph.__version__
    print(json.dumps(r))


if __name__ == "__main__":
    main()
