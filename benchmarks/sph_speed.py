"""Speed of the SPH solver on Case II (L10H10P3) at the paper spacing (dp = 4 mm),
float32 and float64 (issue: SPH solver item 6).

Per precision: the particle count (the default 2 s run's domain); compile time apart;
particle-steps per second (median of repeats of a fixed window of steps from the state
at t = 0.25 s, the box in the water);
and the split of a step among the neighbour-list build (sort, candidate windows, lists;
run on the steps where a particle has moved half the skin: `build_fraction` of them),
the water-water momentum pass, the boundary-water pass and the continuity pass, each
jitted alone on the same state (median of repeats). Per CPU-second figures divide by the cores
JAX uses here. Ratios: float64 over float32 (same process); the reference points of the
issue (PySPH 2.0e5, jax-sph 1e5, DualSPHysics 5.4 CPU 1.3e6 particle-steps per CPU-second)
over ours; and ours on the reference's own kind of case, a dam break of 20k water particles
(PySPH's column at dp = 1 cm, float32, from the state at 0.2 s, per CPU-second of this process); `pysph_dambreak.py` measures PySPH itself on this machine. jax-sph is not
measured: its PyPI releases (0.0.2-0.1.0) declare Requires-Python <= 3.11, which pip
reads as <= 3.11.0 (this machine has 3.11.7), pin jax 0.4.29, and ship no cases (its dam
break lives in its repository's cases/, not in the wheel); forced past the Python check
it tried to build numpy from source (2026-12-16).

    python benchmarks/sph_speed.py [--window 200] [--repeats 3] [--resolution paper]   # -> results/sph_speed.json
"""

from __future__ import annotations

import argparse
import os
import time

import jax

jax.config.update("jax_enable_x64", True)

from _common import comma_list, compile_and_time, median_call, stage_times, write
from jax import lax

import plungerjax as pj
from plungerjax.simulate import run
from plungerjax.solver import get_solver

REFERENCE = {"pysph": 2.0e5, "jax_sph": 1.0e5, "dualsphysics_cpu": 1.3e6}  # per CPU-second (the issue)
DAM_BREAK_20K_DP = 0.01  # [m] PySPH's 1 m x 2 m column at 1 cm: 20,000 water particles, the reference size
DAM_BREAK_20K_FROM = 0.2  # [s] timed from the collapsing column, the lists rebuilt at their running rate


def stage_split(solver, s, params):
    """The solver's own stages (`SphSolver.stages`: neighbours, pair_sums, body, integrate),
    each jitted alone on the work the stages before it hand on from the state at 0.25 s
    (`_common.stage_times`), and a forced list build (the neighbours stage rebuilds on the
    share of steps `build_fraction`, filled in by the caller: list_build x fraction + the
    stages estimates a step)."""
    return {"list_build": median_call(jax.jit(solver.rebuild), s), **stage_times(solver, s, params)}


def one_precision(precision, window, repeats, resolution="paper"):
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "sph", resolution=resolution, precision=precision)  # the 2 s run's domain
    solver = get_solver("sph", scene, plan)
    params = scene.params().astype(plan.dtype)
    warm = plan.replace(n_outputs=25, n_steps=25 * plan.steps_per_output, snapshot_outputs=())
    t0 = time.perf_counter()
    state, _, _ = run(solver, params, warm, progress=False)
    warmup_s = time.perf_counter() - t0

    @jax.jit
    def advance(s, p):
        return lax.fori_loop(0, window, lambda _, q: solver.step(q, p), s)

    timing, _ = compile_and_time(advance, state, params, repeats=repeats)
    after = advance(state, params)
    builds = int(after.builds) - int(state.builds)
    n = solver.n_particles
    rate = n * window / timing["median_s"]
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"particles": n, "water_particles": int(state.x.shape[0]), "window_steps": window, "dt": plan.dt,
            "candidate_width": solver.grid.width, "pair_list_width": [solver.list_width, solver.list_width_b],
            "longest_lists": [int(v) for v in after.listed], "build_fraction": builds / window,
            "warmup_to_0.25s_s": warmup_s, **timing,
            "ms_per_step": 1e3 * timing["median_s"] / window, "particle_steps_per_s": rate,
            "cores": cores, "particle_steps_per_cpu_s": rate / cores,
            "wall_s_per_sim_s": timing["median_s"] / (window * plan.dt),
            "split_s": stage_split(solver, state, params)}


def dam_break_like_pysph(window, repeats, dp=0.02, warm_s=0.0):
    """Ours on PySPH's dam_break_2d geometry (a 1 m x 2 m column in a 4 m x 4 m tank) at
    its spacing, float32, from the release or, with warm_s, from the state at warm_s [s]
    (the column collapsing: the neighbour lists rebuilt at their running rate)."""
    from plungerjax import validation as v
    from plungerjax.scene import Column

    scene = v.tank(4.0, 0.0, height=4.0, gauges=(3.5,), column=Column(1.0, 2.0))
    scene = scene.replace(run=scene.run.__class__(resolution="custom", dp=dp))
    solver, plan, params = v.sph_setup(scene, max(warm_s, 0.05), "custom", "float32")
    state = run(solver, params, plan, progress=False)[0] if warm_s > 0 else solver.init(params)

    @jax.jit
    def advance(s, p):
        return lax.fori_loop(0, window, lambda _, q: solver.step(q, p), s)

    timing, _ = compile_and_time(advance, state, params, repeats=repeats)
    builds = int(advance(state, params).builds) - int(state.builds)
    n = solver.n_particles
    return {"particles": n, "water_particles": int(state.x.shape[0]), "dp": dp, "dt": plan.dt, "from_s": warm_s,
            "window_steps": window,
            "build_fraction": builds / window, **timing,
            "particle_steps_per_s": n * window / timing["median_s"],
            "particle_steps_per_cpu_s": n * window / timing["cpu_median_s"]}  # this process's CPU time


def pysph(python, dx=0.02, tf=0.05, openmp=True):
    """PySPH's dam break in its own interpreter (benchmarks/pysph_dambreak.py)."""
    import json
    import subprocess
    from pathlib import Path

    script = Path(__file__).with_name("pysph_dambreak.py")
    args = [python, str(script), "--dx", str(dx), "--tf", str(tf)] + (["--openmp"] if openmp else [])
    subprocess.run(args + ["--tf", "0.001"], check=True, capture_output=True)  # compiles, cached
    done = subprocess.run(args, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--window", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pysph", metavar="PYTHON", help="PySPH's interpreter (its own venv): measure it too")
    ap.add_argument("--resolution", default="paper", help="Case II's preset (the quick suite: coarse)")
    ap.add_argument("--precisions", default="float32,float64", help="comma list (the ratio needs both; float32 first)")
    ap.add_argument("--no-dam-break-20k", action="store_true",
                    help="skip the 20k-particle dam break (the DualSPHysics point's case; ~60 s with its warm-up)")
    a = ap.parse_args()
    precisions = comma_list(ap, "--precisions", a.precisions, ("float32", "float64"))
    if "float32" not in precisions:  # the per-CPU-second ratios are float32's
        ap.error(f"--precisions: {a.precisions!r}: float32 is needed (the ratios against the peers are its)")
    out = {p: one_precision(p, a.window, a.repeats, a.resolution) for p in precisions}
    out["resolution"] = a.resolution
    out["dam_break_like_pysph"] = ours_db = dam_break_like_pysph(a.window, a.repeats)
    if a.pysph:
        out["pysph_dam_break"] = {mode: pysph(a.pysph, openmp=(mode == "openmp")) for mode in ("serial", "openmp")}
        out["ratios_measured"] = {f"ours_over_pysph_{m}": ours_db["particle_steps_per_s"] / r["particle_steps_per_s"]
                                  for m, r in out["pysph_dam_break"].items()}
    # the DualSPHysics point's own kind of case: a dam break of 20k water particles (PySPH's geometry, dp = 1 cm)
    ours = out["float32"]["particle_steps_per_cpu_s"]
    out["ratios"] = {f"ours_over_{k}": ours / v for k, v in REFERENCE.items()}
    if not a.no_dam_break_20k:
        out["dam_break_20k"] = db20 = dam_break_like_pysph(a.window, a.repeats, DAM_BREAK_20K_DP, DAM_BREAK_20K_FROM)
        out["ratios"]["ours_dam_break_20k_over_dualsphysics_cpu"] = (db20["particle_steps_per_cpu_s"]
                                                                     / REFERENCE["dualsphysics_cpu"])
    if "float64" in out:
        out["ratios"]["float64_over_float32_time"] = out["float64"]["median_s"] / out["float32"]["median_s"]
    out["reference_per_cpu_s"] = REFERENCE
    print(out)
    write("sph_speed", out)


if __name__ == "__main__":
    main()
