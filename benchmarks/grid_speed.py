"""Speed of the grid solver on Case II (L10H10P3) at the paper preset (280 x 160 cells
before cropping), float32 and float64 (issues: grid solver item 6, box item 6).

Reports, per precision: compile time apart; wall seconds per simulated second (median of
repeats of a fixed window of steps, started from the state at t = 0.2 s, box falling);
CG iterations per step (three solves: phi0, phi1 and the exact-volume solve); and the
split of a step among the solver's own stages (`RansSolver.stages`: geometry, turbulence,
connectivity (the flood fill that finds enclosed air), the momentum predictor, the
pressure solve with the box coupling, VOF), each jitted alone on the work the stages
before it hand on from the same state (`_common.stage_times`, median of repeats). Ratios: float64 over float32 (same process).
The host's speed (`_common.host_reference`) at the start and at the end (in `machine`).

    python benchmarks/grid_speed.py [--window 0.05] [--repeats 3] [--resolution paper]
        [--precisions float32,float64] [--no-split]   # -> results/grid_speed.json
"""

from __future__ import annotations

import argparse
import time

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
from _common import comma_list, compile_and_time, host_reference, stage_times, write  # noqa: E402
from jax import lax  # noqa: E402

import plungerjax as pj  # noqa: E402
from plungerjax.simulate import run  # noqa: E402
from plungerjax.solver import get_solver  # noqa: E402


def one_precision(precision, window, repeats, resolution="paper", split=True):
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "rans", resolution=resolution, precision=precision, t_end=0.2)
    solver = get_solver("rans", scene, plan)
    params = scene.params().astype(plan.dtype)
    t0 = time.perf_counter()
    state, _, _ = run(solver, params, plan, progress=False)  # to t = 0.2 s (includes its compile)
    warmup_s = time.perf_counter() - t0
    n = int(round(window / plan.dt))

    @jax.jit
    def advance(s, p):
        def body(c, _):
            c = solver.step(c, p)
            return c, c.cg_iterations
        return lax.scan(body, s, None, length=n)

    timing, (_, its) = compile_and_time(advance, state, params, repeats=repeats)
    its = jnp.asarray(its)
    return {
        "grid": [plan.nx, plan.nz], "dt": plan.dt, "steps_in_window": n, "window_s": n * plan.dt,
        "compile_s": timing["compile_s"], "window_wall_s": timing["runs_s"],
        "wall_s_per_simulated_s": timing["median_s"] / (n * plan.dt),
        "wall_s_per_step": timing["median_s"] / n,
        "cg_iterations_per_step": {"mean": float(its.mean()), "max": int(its.max())},
        "warmup_run_to_0.2s_wall_s": warmup_s,
        **({"stage_split_s": stage_times(solver, state, params)} if split else {}),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--window", type=float, default=0.05, help="simulated seconds timed per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--resolution", default="paper", help="preset (the quick suite: coarse)")
    ap.add_argument("--precisions", default="float32,float64", help="comma list (the ratio needs both)")
    ap.add_argument("--no-split", action="store_true", help="skip the parts of the step jitted alone (7 compiles)")
    a = ap.parse_args()
    out = {"case": "L10H10P3", "resolution": a.resolution, "host_reference_start": host_reference(), "precisions": {}}
    for p in comma_list(ap, "--precisions", a.precisions, ("float32", "float64")):
        out["precisions"][p] = one_precision(p, a.window, a.repeats, a.resolution, not a.no_split)
        print(p, out["precisions"][p], flush=True)
    if {"float32", "float64"} <= set(out["precisions"]):
        f32, f64 = out["precisions"]["float32"], out["precisions"]["float64"]
        out["ratio_float64_over_float32"] = f64["wall_s_per_simulated_s"] / f32["wall_s_per_simulated_s"]
    write("grid_speed", out)


if __name__ == "__main__":
    main()
