"""Work-precision: wall time per simulated second against error, per solver, variant,
resolution and precision (issue: benchmarks, item 2).

Problems (the error each is scored by):
  (a) dam_break   Martin & Moyce (1952), n^2 = 1: RMS relative error of the front over
                  0.84 <= T <= 3.33 (best gate-release shift; the residual height's max
                  error is recorded beside it);
  (b) solitary    A/h = 0.3 over 5 depths (grid only: the SPH solver has no solitary-wave
                  start): |celerity / exact - 1| (the crest-height error recorded beside);
  (c) case_ii     Case II (L10H10P3) to 1.0 s (the leading crest past both gauges): the
                  gauges' RMS misfit over the reference's largest |eta| (worst gauge),
                  and the box trajectory's RMS misfit over its drop, both against the
                  grid solver's k-epsilon float64 run at the paper grid (the reference:
                  a finer one, 0.71 x, costs ~10 min a simulated second here, beyond
                  this budget; the grid's own convergence toward it is on the chart);
  (d) still       still water after 0.3 s: spurious speed over sqrt(g h) (grid: the
                  largest |u|; SPH: the mean speed, WCSPH never reaches round-off).
Variants: grid laminar and k-epsilon; SPH the paper scheme, the Wendland kernel and
delta-SPH (0.1). Resolutions: spacings of the paper's (grid dx 5 mm, dz 2.5 mm; SPH
dp 4 mm) times the factors below; factor 1 is the paper's setting (marked on the charts).

(c) runs SPH at the paper spacing too (since the pair lists, ~110 s per simulated second
in float32 here; it was ~370 before them and was left out).

Cost: (c) times the whole rollout, compile apart (`compile_and_time`, one run); (a), (b),
(d) time a window of steps from the initial state (compile apart, median of repeats) and
scale it by the steps per simulated second; the runs that score them are not timed.
Results are written after every point (a killed run keeps what it finished).

    python benchmarks/work_precision.py [--quick] [--problems a,b,c,d] [--precisions float32,float64]
        -> results/work_precision.json, results/work_precision.png
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np
from _common import RESULTS, compile_and_time, save_figure, write
from plungerjax.validation import REFERENCE_DATA
from jax import lax

import plungerjax as pj
from plungerjax import validation as v
from plungerjax.plan import PRESETS
from plungerjax.simulate import rollout
from plungerjax.solver import get_solver

VARIANTS = {"rans": {"laminar": {"turbulence": "laminar"}, "k-epsilon": {"turbulence": "k-epsilon"}},
            "sph": {"paper": {}, "wendland": {"sph_kernel": "wendland"}, "delta-SPH": {"density_diffusion": 0.1}}}
FACTORS = {"rans": [2.83, 2.0, 1.41, 1.0], "sph": [2.5, 2.0, 1.5, 1.0]}
# the grid's box front must fall on a cell face (L / dx whole: 5, 7, 10, 14, 20 cells); at
# x2.83 and x1.41 (7.07 and 14.1 cells) the gauge error was 0.51 and 0.56, against 0.22 and
# 0.17 at x4 and x2 (a sliver column in front of the box)
FACTORS_CASE_II = {"rans": [4.0, 20 / 7, 2.0, 20 / 14, 1.0], "sph": [3.0, 2.5, 2.0, 1.5, 1.0]}
REFERENCE_FACTOR = 1.0
LINE_COLOURS = [f"{'grid' if s == 'rans' else 'SPH'} {v}" for s, vs in VARIANTS.items() for v in vs]
CASE_T_END = 1.0
PAPER = PRESETS["paper"]
WINDOW = 20  # steps timed for the cost of (a), (b), (d)


def grid_spacing(f):
    return (PAPER["dx"] * f, PAPER["dz"] * f)


def window_cost(solver, plan, params, repeats) -> dict:
    """Wall seconds per simulated second from WINDOW steps at the initial state."""
    state = solver.init(params)

    @jax.jit
    def window(s, p):
        return lax.fori_loop(0, WINDOW, lambda _, q: solver.step(q, p), s)

    timing, _ = compile_and_time(window, state, params, repeats=repeats)
    return {"compile_s": timing["compile_s"], "wall_per_sim_s": timing["median_s"] / (WINDOW * plan.dt),
            "dt": plan.dt, "timing": "window"}


def dam_break(solver_name, f, precision, switches, repeats):
    scene = v.dam_break_scene(1)
    t_end = 3.4 / np.sqrt(pj.scene.G / 0.1)
    if solver_name == "rans":
        r = v.dam_break(1, REFERENCE_DATA, grid_spacing(f), precision=precision, **switches)
        cost = window_cost(*v.setup(scene, t_end, grid_spacing(f), precision, **switches), repeats)
    else:
        dp = PAPER["dp"] * f
        r = v.sph_dam_break(1, REFERENCE_DATA, dp, precision=precision, **switches)
        cost = window_cost(*v.sph_setup(scene, t_end, dp, precision, **switches), repeats)
    return {**cost, "error": r["front_rms"], "also": {"height_max_error": r["height_max_error"],
                                                      "shift_dT": r["shift_dT"]}}


def solitary(solver_name, f, precision, switches, repeats, depths=5.0):
    if solver_name != "rans":
        return None
    r = v.solitary(0.3, REFERENCE_DATA, grid_spacing(f), depths=depths, precision=precision, **switches)
    scene = v.solitary_scene(0.3, *v.solitary_flume(depths))
    solver, plan, params = v.setup(scene, 0.1, grid_spacing(f), precision, **switches)
    cost = window_cost(solver, plan, params, repeats)
    return {**cost, "error": abs(r["celerity_error"]), "also": {"crest_error": r["crest_error"],
                                                                "celerity_error": r["celerity_error"]}}


def still(solver_name, f, precision, switches, repeats, t_end=0.3):
    if solver_name == "rans":
        depth = 0.1037
        r = v.still_water(grid_spacing(f), precision, t_end=t_end, depth=depth, **switches)
        cost = window_cost(*v.setup(v.tank(0.5, depth), t_end, grid_spacing(f), precision, **switches), repeats)
        err = r["max_speed"] / np.sqrt(pj.scene.G * depth)
    else:
        dp = PAPER["dp"] * f
        r = v.sph_still_water(dp, precision, t_end=t_end, **switches)
        cost = window_cost(*v.sph_setup(v.tank(0.4, 0.1, height=0.2, gauges=(0.2,)), t_end, dp, precision,
                                        **switches), repeats)
        err = r["mean_speed"]
    return {**cost, "error": float(err), "also": {}}


def case_ii_run(solver_name, f, precision, switches) -> dict:
    scene = pj.from_name("L10H10P3")
    run = dataclasses.replace(scene.run, resolution="custom", dx=PAPER["dx"] * f, dz=PAPER["dz"] * f,
                              dp=PAPER["dp"] * f)
    scene = scene.replace(run=run)
    plan = pj.plan(scene, solver_name, precision=precision, t_end=CASE_T_END, **switches)
    plan = plan.replace(snapshot_outputs=())
    solver = get_solver(solver_name, scene, plan)
    params = scene.params().astype(plan.dtype)
    fn = jax.jit(lambda p: rollout(solver, p, plan, checkpoint=False)[1])
    timing, obs = compile_and_time(fn, params, repeats=1)
    return {"compile_s": timing["compile_s"], "wall_s": timing["median_s"],
            "wall_per_sim_s": timing["median_s"] / (plan.n_steps * plan.dt), "dt": plan.dt, "timing": "rollout",
            "eta": np.asarray(obs.eta, float), "z": np.asarray(obs.z, float)}


def case_ii_error(run, ref) -> dict:
    n = min(len(run["z"]), len(ref["z"]))
    eta, eta_r = run["eta"][:n], ref["eta"][:n]
    gauge = float(np.max(np.sqrt(np.mean((eta - eta_r) ** 2, axis=0))) / np.max(np.abs(eta_r)))
    z, z_r = run["z"][:n], ref["z"][:n]
    box = float(np.sqrt(np.mean((z - z_r) ** 2)) / (z_r[0] - z_r.min()))
    return {"error": gauge, "also": {"box_error": box}}


PROBLEMS = {"a": ("dam_break", dam_break), "b": ("solitary", solitary), "d": ("still", still)}


def save(out):
    write("work_precision", out)


def cheapest(out, problem, level) -> dict | None:
    """The cheapest (solver, variant, precision, factor) whose error is below `level`."""
    best = None
    for key, pts in out["problems"].get(problem, {}).items():
        for p in pts:
            if p["error"] < level and (best is None or p["wall_per_sim_s"] < best["wall_per_sim_s"]):
                best = {"line": key, "factor": p["factor"], "wall_per_sim_s": p["wall_per_sim_s"], "error": p["error"]}
    return best


def chart(out, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n in ("dam_break", "solitary", "case_ii", "still") if n in out["problems"]]
    fig, axes = plt.subplots(1, len(names), figsize=(4.6 * len(names), 4.2), squeeze=False)
    labels = {"dam_break": "(a) dam break: front RMS rel. error", "solitary": "(b) solitary: |celerity error|",
              "case_ii": "(c) Case II: gauge RMS / max |eta|", "still": "(d) still water: speed / sqrt(gh)"}
    for ax, name in zip(axes[0], names, strict=True):
        for key, pts in sorted(out["problems"][name].items()):
            colour = f"C{LINE_COLOURS.index(key.rsplit(' ', 1)[0]) % 10}"  # one colour per solver and variant
            pts = sorted(pts, key=lambda p: -p["factor"])
            err = [max(p["error"], 1e-16) for p in pts]
            ls = "-" if "float64" in key else "--"
            ax.loglog(err, [p["wall_per_sim_s"] for p in pts], ls, marker="o", ms=3, color=colour, label=key)
            for p, e in zip(pts, err, strict=True):
                if p["factor"] == 1.0:
                    ax.loglog(e, p["wall_per_sim_s"], "*", ms=12, color=colour, mec="k")
        ax.set_xlabel(labels[name])
        ax.set_ylabel("wall s per simulated s")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle("Work-precision (stars: the paper's spacing; solid float64, dashed float32)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="a,b,c,d")
    ap.add_argument("--precisions", default="float64,float32")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="two coarse resolutions, one variant each (minutes)")
    ap.add_argument("--chart-only", action="store_true")
    ap.add_argument("--case-ii-sph-variants", default=",".join(VARIANTS["sph"]),
                    help="SPH variants run on (c) (each ~8 min over its five spacings, float32 and float64)")
    ap.add_argument("--case-ii-skip", default="", help="lines of (c) not run, comma list like 'grid laminar float64'")
    a = ap.parse_args()
    path = RESULTS / "work_precision.json"
    if a.chart_only:
        chart(json.loads(path.read_text()), RESULTS / "work_precision.png")
        return
    precisions = a.precisions.split(",")
    variants = {s: dict(list(vs.items())[:1]) for s, vs in VARIANTS.items()} if a.quick else VARIANTS
    factors = {"rans": [2.83, 2.0], "sph": [2.5, 2.0]} if a.quick else FACTORS
    factors_c = {"rans": [4.0, 2.0], "sph": [3.0, 2.5]} if a.quick else FACTORS_CASE_II
    ref_factor = 20 / 14 if a.quick else REFERENCE_FACTOR
    out = {"factors": factors, "factors_case_ii": factors_c, "reference_factor": ref_factor,
           "case_ii_t_end": CASE_T_END, "paper_spacing": PAPER, "problems": {}}
    if path.exists():  # keep the problems not rerun
        old = json.loads(path.read_text())
        names = {PROBLEMS[x][0] if x in PROBLEMS else "case_ii" for x in a.problems.split(",")}
        out["problems"] = {k: v for k, v in old.get("problems", {}).items() if k not in names}
        if "case_ii" not in names and "case_ii_reference" in old:
            out["case_ii_reference"] = old["case_ii_reference"]
    t0 = time.perf_counter()
    for letter in a.problems.split(","):
        if letter == "c":
            ref = case_ii_run("rans", ref_factor, "float64", {"turbulence": "k-epsilon"})
            out["case_ii_reference"] = {k: ref[k] for k in ("wall_s", "dt", "compile_s")}
            res = out["problems"].setdefault("case_ii", {})
            for solver, vs in variants.items():
                for var, sw in vs.items():
                    if solver == "sph" and var not in a.case_ii_sph_variants.split(","):
                        continue
                    for prec in precisions:
                        key = f"{'grid' if solver == 'rans' else 'SPH'} {var} {prec}"
                        if key in a.case_ii_skip.split(","):
                            continue
                        for f in factors_c[solver]:
                            if (solver, var, prec, f) == ("rans", "k-epsilon", "float64", ref_factor):
                                continue  # the reference itself
                            r = case_ii_run(solver, f, prec, sw)
                            pt = {"factor": f, **{k: r[k] for k in ("wall_per_sim_s", "dt", "compile_s", "timing")},
                                  **case_ii_error(r, ref)}
                            res.setdefault(key, []).append(pt)
                            print(f"case_ii {key} x{f}: {pt['wall_per_sim_s']:.1f} s/s, error {pt['error']:.4f}",
                                  flush=True)
                            save(out)
            continue
        name, fn = PROBLEMS[letter]
        res = out["problems"].setdefault(name, {})
        for solver, vs in variants.items():
            for var, sw in vs.items():
                for prec in precisions:
                    key = f"{'grid' if solver == 'rans' else 'SPH'} {var} {prec}"
                    for f in factors[solver]:
                        pt = fn(solver, f, prec, sw, a.repeats)
                        if pt is None:
                            continue
                        res.setdefault(key, []).append({"factor": f, **pt})
                        print(f"{name} {key} x{f}: {pt['wall_per_sim_s']:.1f} s/s, error {pt['error']:.3g}",
                              flush=True)
                        save(out)
    out["cheapest_case_ii"] = {f"{int(100 * lv)}%": cheapest(out, "case_ii", lv) for lv in (0.05, 0.01)}
    out["wall_s"] = time.perf_counter() - t0  # of this invocation (its problems)
    save(out)
    chart(out, RESULTS / "work_precision.png")


if __name__ == "__main__":
    main()
