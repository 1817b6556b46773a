"""The paper's three cases with the SPH solver: leading-wave H/h and arrival at both
gauges, stop time, run time, water volume, for a dynamic box (and optionally the box
prescribed from the grid solver's trajectory). Writes benchmarks/results/sph_cases_<res>.json.

    python benchmarks/sph_cases.py --resolution paper [--cases II] [--t-end 2.0] [--precision float32]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
from _common import leading_waves, write

import plungerjax as pj
from plungerjax.scene import CASES
from plungerjax.simulate import simulate
from plungerjax.solver import get_solver

PAPER = {"II": {"0.40": (0.40, 0.08), "0.85": (0.30, 0.07)}}  # the bounds on Case II


def one(case, resolution, t_end, precision, out):
    scene = pj.from_name(CASES[case])
    plan = pj.plan(scene, "sph", resolution=resolution, precision=precision, t_end=t_end)
    t0 = time.perf_counter()
    result = simulate(scene, "sph", plan=plan, progress=False, out=out)
    wall = time.perf_counter() - t0
    gauges = leading_waves(scene, result)
    vol = np.asarray(result.diagnostics.water_volume)
    extra = result.diagnostics.extra
    solver = get_solver("sph", scene, plan)
    lists = {"longest_water_list": float(np.max(extra["neighbour_list"])), "water_list_width": solver.list_width,
             "builds_per_step": float(np.max(extra["neighbour_builds"])) / plan.n_steps}
    rec = {"case": CASES[case], "resolution": resolution, "precision": precision, "t_end": t_end,
           "particles": solver.n_particles, "steps": plan.n_steps, "pair_lists": lists,
           "dt": plan.dt, "wall_s": wall, "gauges": gauges,
           "t_stop_s": float(result.body.t_stop), "volume_change": float(vol[-1] / vol[0] - 1)}
    if case in PAPER and resolution == "paper":
        rec["claims"] = {g: {"value": gauges[g]["H_over_h"], "target": v[0], "tolerance": v[1],
                             "holds": abs(gauges[g]["H_over_h"] - v[0]) <= v[1]} for g, v in PAPER[case].items()}
    print(rec, flush=True)
    return rec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", default="paper")
    ap.add_argument("--cases", default="I,II,III")
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--precision", default="float32")
    ap.add_argument("--out", default=None, help="also keep the results files there")
    a = ap.parse_args()
    results = {}
    for case in a.cases.split(","):
        with tempfile.TemporaryDirectory() as tmp:
            results[case] = one(case, a.resolution, a.t_end, a.precision, a.out or tmp)
        write(f"sph_cases_{a.resolution}", {"cases": results})


if __name__ == "__main__":
    main()
