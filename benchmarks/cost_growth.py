"""Cost growth: how wall time and memory grow with the cells / particles, with the number of
steps a gradient spans (checkpointed), and with the batch size of a vmapped sweep (issue:
benchmarks, item 5).

1. Size. Case II (L10H10P3), float32, the grid and SPH at spacings of the paper's times
   2, 1.43 (20/14: the box front on a cell face, rans/plan.box_on_faces) and 1 (coarse to
   paper; `--fine` adds 0.71, 20/28), a fixed window
   of steps from t = 0 timed (median of repeats, compile apart): seconds per step, per
   cell-step or particle-step, and XLA's memory for the compiled window (arguments, outputs
   and temporaries, `compiled.memory_analysis()`). Fitted: time per step ~ N^p
   (least squares in log-log).
2. Gradient length. d(gauge misfit)/d(mu) through the checkpointed rollout
   (`simulate.rollout`, its default scheme: one saved state per output, each output's
   steps recomputed in the backward pass) at the coarse grid, float64, over windows of
   n_out records; wall time of the gradient over the forward rollout (same process) and
   XLA's memory for each; fitted exponents of both in the window length.
3. Batch. A vmapped sweep over the drop height of B members (B = 1, 2, 4, 8), coarse grid
   and SPH, float32, a fixed window: wall time per member and memory per member.

    python benchmarks/cost_growth.py [--repeats 3] [--quick] [--parts size,gradient,batch]
    # -> results/cost_growth.json, cost_growth.png; parts not rerun are kept from the last
    # results file, each part with the date it was measured (the quick suite runs
    # --parts size: the gradient's compiles, ~75 s a length, were a third of its time, and
    # gradient_cost.py's quick run compiles and times the same gradient; sweep_speed.py's
    # quick run times a vmapped batch against one member)
"""

from __future__ import annotations

import argparse

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp
import numpy as np
from _common import RESULTS, comma_list, compile_and_time, earlier, now, save_figure, write
from jax import lax

import plungerjax as pj
from plungerjax.plan import PRESETS
from plungerjax.simulate import rollout
from plungerjax.solver import get_solver
from plungerjax.sweep import envelope_scene, member_params

CASE = "L10H10P3"


def fit_exponent(n, y) -> float:
    """p of y ~ n^p by least squares in log-log."""
    return float(np.polyfit(np.log(np.asarray(n, float)), np.log(np.asarray(y, float)), 1)[0])


def scaled(factor):
    scene = pj.from_name(CASE)
    p = PRESETS["paper"]
    run = scene.run.__class__(resolution="custom", dx=p["dx"] * factor, dz=p["dz"] * factor, dp=p["dp"] * factor)
    return scene.replace(run=run)


def size_point(solver_name, factor, steps, repeats):
    scene = scaled(factor)
    plan = pj.plan(scene, solver_name, precision="float32", t_end=0.1)
    solver = get_solver(solver_name, scene, plan)
    params = scene.params().astype(plan.dtype)
    state = solver.init(params)

    @jax.jit
    def window(s, p):
        return lax.fori_loop(0, steps, lambda _, q: solver.step(q, p), s)

    timing, _ = compile_and_time(window, state, params, repeats=repeats)  # with XLA's memory
    n = plan.nx * plan.nz if solver_name == "rans" else solver.n_particles
    per_step = timing["median_s"] / steps
    return {"factor": factor, "size": n, "unit": "cells" if solver_name == "rans" else "particles",
            "steps": steps, "dt": plan.dt, **timing, "s_per_step": per_step, "s_per_item_step": per_step / n}


def gradient_point(n_out, repeats):
    scene = pj.from_name(CASE)
    plan = pj.plan(scene, "rans", resolution="coarse", precision="float64", t_end=0.2)
    plan = plan.replace(n_outputs=n_out, n_steps=n_out * plan.steps_per_output, snapshot_outputs=())
    solver = get_solver("rans", scene, plan)
    params = scene.params().astype(jnp.float64)

    def loss(mu):
        _, obs, _ = rollout(solver, params.replace(friction=mu), plan)
        return jnp.mean(obs.eta**2)

    fwd, grad = jax.jit(loss), jax.jit(jax.grad(loss))
    mu = jnp.asarray(0.66)
    t_fwd, _ = compile_and_time(fwd, mu, repeats=repeats)
    t_grad, g = compile_and_time(grad, mu, repeats=repeats)
    return {"n_outputs": n_out, "steps": plan.n_steps, "simulated_s": plan.n_steps * plan.dt,
            "forward": t_fwd, "gradient": t_grad,  # each with XLA's memory for its compiled program
            "gradient_over_forward": t_grad["median_s"] / t_fwd["median_s"], "d_loss_d_mu": float(g)}


def batch_points(solver_name, batches, t_end, repeats):
    """One vmapped rollout per batch size B over B drop heights in [0, 3 cm] (above the
    water: one particle layout), sharing the envelope plan (as benchmarks/sweep_speed.py)."""
    scene = pj.from_name(CASE)
    starts = np.linspace(0.0, 0.03, max(batches))
    env = envelope_scene(scene, {"start": starts})
    plan = pj.plan(env, solver_name, resolution="coarse", precision="float32", t_end=t_end)
    solver = get_solver(solver_name, env, plan)
    base = scene.params().astype(jnp.float32)
    batched = jax.jit(jax.vmap(lambda p: rollout(solver, p, plan, checkpoint=False)[1].eta))
    pts = []
    for B in batches:
        batch = member_params(base, {"start": starts[:B]}, jnp.float32)
        timing, _ = compile_and_time(batched, batch, repeats=repeats)
        mem = timing["memory"]
        pts.append({"batch": B, **timing, "s_per_member": timing["median_s"] / B,
                    "bytes_per_member": (mem["temp"] + mem["output"]) / B})
    return pts


def chart(out, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    for name, c in (("rans", "C0"), ("sph", "C3")):
        if name not in out["size"]:
            continue
        pts = out["size"][name]["points"]
        n = [p["size"] for p in pts]
        ax[0].loglog(n, [p["s_per_step"] for p in pts], "o-", color=c,
                     label=f"{name}: time ~ N^{out['size'][name]['time_exponent']:.2f}")
        ax[0].loglog(n, [p["memory"]["total"] / 2**20 / 1e3 for p in pts], "s--", color=c, alpha=0.6,
                     label=f"{name}: memory/1000 [MiB] ~ N^{out['size'][name]['memory_exponent']:.2f}")
    ax[0].set_xlabel("cells / particles")
    ax[0].set_ylabel("seconds per step")
    g = out["gradient"].get("points", [])
    s = [p["steps"] for p in g]
    if g:
        ax[1].loglog(s, [p["forward"]["median_s"] for p in g], "o-", label="forward")
        ax[1].loglog(s, [p["gradient"]["median_s"] for p in g], "s-", label="gradient (checkpointed)")
        ax[1].loglog(s, [p["gradient"]["memory"]["total"] / 2**20 for p in g], "^--", label="gradient memory [MiB]")
    ax[1].set_xlabel("steps")
    ax[1].set_ylabel("seconds")
    ax[1].set_title("grid, coarse, float64: d(misfit)/d(mu)")
    for name, c in (("rans", "C0"), ("sph", "C3")):
        if name not in out["batch"]:
            continue
        b = out["batch"][name]["points"]
        ax[2].plot([p["batch"] for p in b], [p["s_per_member"] for p in b], "o-", color=c, label=name)
    ax[2].set_xlabel("batch size (vmap)")
    ax[2].set_ylabel("seconds per member")
    ax[2].set_xscale("log", base=2)
    for a in ax:
        if a.lines:
            a.legend(fontsize=7)
        else:  # a part neither this run nor the last results file measured (--parts)
            a.text(0.5, 0.5, "not measured\n(cost_growth.py --parts)", ha="center", va="center",
                   transform=a.transAxes, color="0.4")
    fig.tight_layout()
    save_figure(fig, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="fewer, smaller points (a smoke test)")
    ap.add_argument("--fine", action="store_true", help="add the 0.71 x paper spacing point")
    ap.add_argument("--parts", default="size,gradient,batch", help="comma list of the parts to rerun")
    a = ap.parse_args()
    parts = set(comma_list(ap, "--parts", a.parts, ("size", "gradient", "batch")))
    factors = [2.0, 20 / 14] if a.quick else [2.0, 20 / 14, 1.0] + ([20 / 28] if a.fine else [])
    steps = 10 if a.quick else 40
    outs = [4, 8] if a.quick else [5, 10, 20, 40]
    batches = [1, 2] if a.quick else [1, 2, 4, 8]
    out = _earlier(parts)
    today = now()
    for name in ("rans", "sph") if "size" in parts else ():
        pts = []
        for f in factors:
            pts.append(size_point(name, f, steps, a.repeats))
            print(name, {k: pts[-1][k] for k in ("size", "s_per_step")}, pts[-1]["memory"]["total"], flush=True)
        n = [p["size"] for p in pts]
        out["size"][name] = {"points": pts, "time_exponent": fit_exponent(n, [p["s_per_step"] for p in pts]),
                             "memory_exponent": fit_exponent(n, [p["memory"]["total"] for p in pts])}
        print(name, "time ~ N^{:.2f}, memory ~ N^{:.2f}".format(out["size"][name]["time_exponent"],
                                                        out["size"][name]["memory_exponent"]), flush=True)
        out["size"][name]["date"] = today
    if "gradient" in parts:
        out["gradient"] = gradient_part(outs, a.repeats)
        out["gradient"]["date"] = today
    for name in ("rans", "sph") if "batch" in parts else ():
        b = batch_points(name, batches, 0.02 if a.quick else 0.05, a.repeats)
        out["batch"][name] = {"points": b, "per_member_ratio_largest_over_single":
                              b[-1]["s_per_member"] / b[0]["s_per_member"], "date": today}
        print("batch", name, [round(p["s_per_member"], 3) for p in b], flush=True)
    write("cost_growth", out)
    chart(out, RESULTS / "cost_growth.png")


def _earlier(parts) -> dict:
    """The last results file's parts that this run does not measure again."""
    out = {"case": CASE, "size": {}, "gradient": {}, "batch": {}}
    old = earlier("cost_growth")
    if old:
        for part in {"size", "gradient", "batch"} - parts:
            out[part] = old.get(part, {})
            for entry in (out[part].values() if part != "gradient" else [out[part]]):
                entry.setdefault("date", old["machine"]["date"])
    return out


def gradient_part(outs, repeats) -> dict:
    g = []
    for n_out in outs:
        g.append(gradient_point(n_out, repeats))
        print("gradient", n_out, g[-1]["gradient_over_forward"], g[-1]["gradient"]["memory"]["total"], flush=True)
    steps_g = [p["steps"] for p in g]
    return {"points": g, "time_exponent": fit_exponent(steps_g, [p["gradient"]["median_s"] for p in g]),
            "memory_exponent": fit_exponent(steps_g, [p["gradient"]["memory"]["total"] for p in g]),
            "forward_memory_exponent": fit_exponent(steps_g, [p["forward"]["memory"]["total"] for p in g])}


if __name__ == "__main__":
    main()
