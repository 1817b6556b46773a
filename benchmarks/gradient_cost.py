"""Cost and memory of one gradient against one forward run (issue: calibration, item 3).

For each solver, Case II (L10H10P3) from release over a window that includes the impact
(grid: d(misfit)/d(mu), SPH with the dynamic box: d(misfit)/d(alpha)): wall time of the
forward rollout and of its gradient under each checkpointing scheme of
`simulate.checkpoint_scheme` ("outputs": the state at every output saved, each output's
steps recomputed once; "nested": segments of sqrt(n) outputs, one more forward pass;
"planned": the interval `simulate.checkpoint_interval` plans from the measured per-step
residuals), median of repeats with compile apart, in one process; XLA's memory for each
compiled program (`memory_analysis`) beside the plan's estimate; the schemes' gradients
side by side (they must agree to round-off). With `--paper-memory`, also XLA's memory for
the compiled gradient of a 2 s Case II run at the paper preset (float32, planned interval;
compiled, not run: scans make the program independent of the length, so this is the peak
the 2 s gradient would need).

With `--paper-ratio T` instead: the planned gradient's wall time over the forward run's at
the paper preset (float32), from release over T s (one run each, compile apart), written to
results/gradient_cost_paper.json.

    python benchmarks/gradient_cost.py [--t-end 0.12] [--repeats 3] [--solvers rans,sph]
        [--schemes outputs,nested,planned] [--paper-memory]
    python benchmarks/gradient_cost.py --paper-ratio 0.4
"""

from __future__ import annotations

import argparse

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
from _common import comma_list, compile_and_time, earlier, memory_bytes, now, write  # noqa: E402

import plungerjax as pj  # noqa: E402
from plungerjax.simulate import (  # noqa: E402
    checkpoint_interval,
    checkpoint_scheme,
    gradient_memory,
    rollout,
    state_bytes,
    step_residual_bytes,
)
from plungerjax.solver import get_solver  # noqa: E402

CASE = "L10H10P3"
PARAM = {"rans": "friction", "sph": "alpha"}
SCHEMES = ("outputs", "nested", "planned")


def _problem(solver_name, resolution, precision, t_end):
    scene = pj.from_name(CASE)
    plan = pj.plan(scene, solver_name, resolution=resolution, precision=precision, t_end=t_end)
    plan = plan.replace(snapshot_outputs=())
    solver = get_solver(solver_name, scene, plan)
    params = scene.params().astype(plan.dtype)
    name = PARAM[solver_name]

    def loss(value, scheme):
        _, obs, _ = rollout(solver, params.replace(**{name: value}), plan, checkpoint=scheme)
        return jnp.mean(obs.eta**2) * 1e4  # [cm^2]

    return solver, plan, params, name, loss


def one_solver(solver_name, resolution, precision, t_end, repeats, schemes=SCHEMES) -> dict:
    solver, plan, params, name, loss = _problem(solver_name, resolution, precision, t_end)
    x = jnp.asarray(getattr(params, name))
    state = solver.init(params)
    S, R = state_bytes(state), step_residual_bytes(solver, params, state)
    planned = checkpoint_interval(solver, params, plan, residual_bytes=R)
    fwd = jax.jit(lambda v: loss(v, "none"))
    t_fwd, _ = compile_and_time(fwd, x, repeats=repeats)
    out = {"solver": solver_name, "date": now(), "param": name, "resolution": resolution, "precision": precision,
           "t_end": plan.n_steps * plan.dt, "steps": plan.n_steps, "outputs": plan.n_outputs,
           "steps_per_output": plan.steps_per_output, "state_bytes": S, "step_residual_bytes": R,
           "planned_interval": planned, "default_scheme": checkpoint_scheme(state, plan.n_outputs, True,
                                                                            plan.steps_per_output),
           "forward": t_fwd, "schemes": {}}
    for scheme in schemes:
        c = planned if scheme == "planned" else scheme
        grad = jax.jit(jax.grad(lambda v, c=c: loss(v, c)))
        t_grad, g = compile_and_time(grad, x, repeats=repeats)
        mem = t_grad["memory"]
        out["schemes"][scheme] = {**t_grad, "gradient": float(g), "checkpoint": c,
                                  "over_forward": t_grad["median_s"] / t_fwd["median_s"]}
        if isinstance(c, int) or c == "outputs":
            b = plan.steps_per_output if c == "outputs" else c
            out["schemes"][scheme]["estimated_bytes"] = gradient_memory(plan.n_steps, b, S, R)
        print(f"{solver_name} {scheme} ({c}): gradient {t_grad['median_s']:.2f} s = "
              f"{out['schemes'][scheme]['over_forward']:.2f} x forward ({t_fwd['median_s']:.2f} s), "
              f"d/d{name} {float(g):.6g}, temp {mem['temp'] / 2**20:.0f} MiB", flush=True)
    g = [out["schemes"][s]["gradient"] for s in schemes]
    out["schemes_largest_relative_difference"] = (max(g) - min(g)) / max(abs(g[0]), 1e-300)
    return out


def paper_memory(solver_name) -> dict:
    """XLA's memory for the compiled gradient of a 2 s Case II run at the paper preset,
    checkpointed at the planned interval, beside the plan's estimate."""
    solver, plan, params, name, loss = _problem(solver_name, "paper", "float32", 2.0)
    x = jnp.asarray(getattr(params, name))
    state = solver.init(params)
    S, R = state_bytes(state), step_residual_bytes(solver, params, state)
    b = checkpoint_interval(solver, params, plan)
    out = {"solver": solver_name, "date": now(), "planned_interval": b, "steps": plan.n_steps,
           "outputs": plan.n_outputs,
           "steps_per_output": plan.steps_per_output, "state_bytes": S, "step_residual_bytes": R,
           "estimated_bytes": gradient_memory(plan.n_steps, b, S, R) if isinstance(b, int) else None}
    compiled = jax.jit(jax.grad(lambda v: loss(v, b))).lower(x).compile()
    out["memory"] = memory_bytes(compiled)
    print(f"{solver_name} paper 2 s gradient (every {b} steps): {out['memory']['total'] / 2**30:.2f} GiB "
          f"(estimate {(out['estimated_bytes'] or 0) / 2**30:.2f})", flush=True)
    return out


def paper_ratio(solver_name, t_end, repeats) -> dict:
    """The planned gradient against the forward run at the paper preset (float32), Case
    II from release over t_end, wall time (compile apart) in the same process."""
    solver, plan, params, name, loss = _problem(solver_name, "paper", "float32", t_end)
    x = jnp.asarray(getattr(params, name))
    b = checkpoint_interval(solver, params, plan)
    fwd = jax.jit(lambda v: loss(v, "none"))
    t_fwd, _ = compile_and_time(fwd, x, repeats=repeats)
    grad = jax.jit(jax.grad(lambda v: loss(v, b)))
    t_grad, g = compile_and_time(grad, x, repeats=repeats)
    out = {"solver": solver_name, "date": now(), "param": name, "t_end": plan.n_steps * plan.dt, "steps": plan.n_steps,
           "planned_interval": b, "forward": t_fwd, "gradient": {**t_grad, "value": float(g)},
           "over_forward": t_grad["median_s"] / t_fwd["median_s"], "memory": t_grad["memory"]}
    print(f"{solver_name} paper float32 {out['t_end']:.2f} s: gradient {t_grad['median_s']:.1f} s = "
          f"{out['over_forward']:.2f} x forward ({t_fwd['median_s']:.1f} s), every {b} steps, "
          f"{out['memory']['total'] / 2**30:.2f} GiB", flush=True)
    return out


def _earlier(name: str, key: str) -> dict:
    """The other solvers' entries of an earlier results file (a run of some solvers
    replaces theirs only; each entry carries its own date)."""
    return earlier(name).get(key, {})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=0.12, help="window from release [s] (the impact is at 0.078 s)")
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--precision", default="float64")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--solvers", default="rans,sph")
    ap.add_argument("--schemes", default=",".join(SCHEMES), help=f"comma list of: {', '.join(SCHEMES)}")
    ap.add_argument("--paper-memory", action="store_true", help="also compile the 2 s paper-preset gradients")
    ap.add_argument("--paper-ratio", type=float, default=0.0, metavar="T",
                    help="only: time the planned gradient against the forward run at the paper preset over T s")
    a = ap.parse_args()
    solvers = comma_list(ap, "--solvers", a.solvers, PARAM)
    schemes = tuple(comma_list(ap, "--schemes", a.schemes, SCHEMES))
    if a.paper_ratio:  # its own file: the coarse study is not rerun
        entries = {s: paper_ratio(s, a.paper_ratio, 1) for s in solvers}
        write("gradient_cost_paper", {"case": CASE, "paper_ratio": {**_earlier("gradient_cost_paper", "paper_ratio"),
                                                                     **entries}})
        return
    entries = {s: one_solver(s, a.resolution, a.precision, a.t_end, a.repeats, schemes) for s in solvers}
    out = {"case": CASE, "solvers": {**_earlier("gradient_cost", "solvers"), **entries}}
    if a.paper_memory:
        out["paper_2s"] = {**_earlier("gradient_cost", "paper_2s"), **{s: paper_memory(s) for s in solvers}}
    write("gradient_cost", out)


if __name__ == "__main__":
    main()
