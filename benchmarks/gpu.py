"""One prepared run for a lent accelerator (issue: speed, item 4): what the GPU buys, in
absolute times, with compile apart.

For each solver (Case II, float32, from release over --window s): one forward rollout, a
vmapped sweep of drop heights for each size in --members (the box bottom from -3 to +3 cm
about the still water: one static shape, `sweep.envelope_scene`), and one reverse-mode
gradient (grid: d(misfit)/d(mu); SPH: d(misfit)/d(alpha); the planned checkpointing),
each compiled apart and timed as the median of --repeats calls. Also the device, the
jax/jaxlib versions and XLA's memory of each program. Writes benchmarks/results/gpu.json
(or gpu_<backend>_<resolution>.json when not the GPU at the paper preset, so a CPU check
never replaces the GPU's numbers). No downloads: jax's CUDA plugin must already be there.

    python benchmarks/gpu.py [--resolution paper] [--window 0.5] [--members 8,64] [--repeats 3] [--solvers rans,sph]
    python -m benchmarks --only gpu
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import jaxlib
import numpy as np
from _common import compile_and_time, comma_list, write

import plungerjax as pj
from plungerjax.simulate import rollout
from plungerjax.solver import get_solver
from plungerjax.sweep import envelope_scene, member_params

CASE = "L10H10P3"
PARAM = {"rans": "friction", "sph": "alpha"}  # the gradient's parameter per solver
DROPS = (-0.03, 0.03)  # [m] the sweep's range of box-bottom starts about the still water


def one_solver(name: str, resolution: str, window: float, members: list[int], repeats: int) -> dict:
    scene = pj.from_name(CASE)
    out = {"solver": name}
    plan = pj.plan(scene, name, resolution=resolution, precision="float32", t_end=window).replace(snapshot_outputs=())
    solver = get_solver(name, scene, plan)
    base = scene.params().astype(jnp.float32)
    out["n_steps"], out["plan"] = plan.n_steps, plan.describe()

    def eta(p, checkpoint=False):
        return rollout(solver, p, plan, checkpoint=checkpoint)[1].eta

    timing, _ = compile_and_time(jax.jit(eta), base, repeats=repeats)
    out["forward"] = {**timing, "wall_s_per_simulated_s": timing["median_s"] / window}
    print(f"{name} forward: {timing['median_s']:.3f} s ({timing['compile_s']:.1f} s compile)", flush=True)

    def misfit(value):
        return jnp.mean(eta(base.replace(**{PARAM[name]: value}), checkpoint=True) ** 2) * 1e4  # [cm^2]

    timing, g = compile_and_time(jax.jit(jax.grad(misfit)), getattr(base, PARAM[name]), repeats=repeats)
    out["gradient"] = {**timing, "param": PARAM[name], "value": float(g),
                       "over_forward": timing["median_s"] / out["forward"]["median_s"]}
    print(f"{name} gradient: {timing['median_s']:.3f} s ({out['gradient']['over_forward']:.2f} x forward)", flush=True)

    out["sweeps"] = {}
    for n in members:
        starts = list(np.linspace(*DROPS, n))
        env = envelope_scene(scene, {"start": starts})
        env_plan = pj.plan(env, name, resolution=resolution, precision="float32", t_end=window)
        env_solver = get_solver(name, env, env_plan.replace(snapshot_outputs=()))
        batch = member_params(base, {"start": starts}, jnp.float32)
        run_batch = jax.jit(jax.vmap(lambda p, s=env_solver, pl=env_plan.replace(snapshot_outputs=()):
                                     rollout(s, p, pl, checkpoint=False)[1].eta))
        timing, _ = compile_and_time(run_batch, batch, repeats=repeats)
        out["sweeps"][str(n)] = {**timing, "per_member_s": timing["median_s"] / n, "n_steps": env_plan.n_steps}
        print(f"{name} sweep of {n}: {timing['median_s']:.3f} s ({timing['median_s'] / n:.4f} s a member)", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", default="paper")
    ap.add_argument("--window", type=float, default=0.5, help="simulated seconds from release [s]")
    ap.add_argument("--members", default="8,64")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--solvers", default="rans,sph")
    a = ap.parse_args()
    solvers = comma_list(ap, "--solvers", a.solvers, ("rans", "sph"))
    members = [int(m) for m in a.members.split(",") if m]
    if not members or min(members) < 1:
        ap.error(f"--members: {a.members!r}: positive counts, e.g. 8,64")
    t0 = time.perf_counter()
    backend = jax.default_backend()
    results = {"case": CASE, "resolution": a.resolution, "window_s": a.window, "precision": "float32",
               "devices": [str(d) for d in jax.devices()], "jaxlib": jaxlib.__version__, "solvers": {s: one_solver(s, a.resolution, a.window, members, a.repeats) for s in solvers}}
    results["total_wall_s"] = time.perf_counter() - t0
    name = "gpu" if backend == "gpu" and a.resolution == "paper" else f"gpu_{backend}_{a.resolution}"
    write(name, results)


if __name__ == "__main__":
    main()
