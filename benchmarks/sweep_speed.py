"""Sweep speed: a vmapped batch of 8 drop heights against 8 single runs, per solver.

For each solver (Case II, coarse, float32, --t-end of simulated time), one jitted rollout
is timed for a single member and for a vmapped batch of 8 (median of repeats, compile
apart, in the same process). Reported: t(batch of 8) / (8 t(one)) (below 1: vmap beats a
Python loop of single runs) and the compiled memory per member (XLA's temp + output
bytes of the batch over 8). Also the wall time of the coarse Table 1 sweep (--table1: 19
tests, 2 s, one vmapped sweep per depth; --table1-solvers rans,sph).

    python benchmarks/sweep_speed.py [--t-end 0.3] [--repeats 3] [--table1 [--table1-solvers rans,sph]]
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np
from _common import RESULTS, compile_and_time, earlier, memory_bytes, write

import plungerjax as pj
from plungerjax.simulate import rollout
from plungerjax.solver import get_solver
from plungerjax.sweep import envelope_scene, member_params, table1_sweep

STARTS = np.linspace(0.0, 0.03, 8)  # [m] drop heights of the batch


def measure(solver_name: str, t_end: float, repeats: int) -> dict:
    scene = pj.from_name("L10H10P3")
    env = envelope_scene(scene, {"start": STARTS})
    plan = pj.plan(env, solver_name, resolution="coarse", precision="float32", t_end=t_end)
    solver = get_solver(solver_name, env, plan)
    base = scene.params().astype(jnp.float32)
    batch = member_params(base, {"start": STARTS}, jnp.float32)

    def one(p):
        return rollout(solver, p, plan, checkpoint=False)[1].eta

    single = jax.jit(one)
    batched = jax.jit(jax.vmap(one))
    t1, _ = compile_and_time(single, base.replace(start=jnp.float32(STARTS[-1])), repeats=repeats)
    t8, _ = compile_and_time(batched, batch, repeats=repeats)
    mem, mem1 = memory_bytes(batched.lower(batch).compile()), memory_bytes(single.lower(base).compile())
    per_member = (mem["temp"] + mem["output"]) / len(STARTS)
    out = {"solver": solver_name, "t_end": t_end, "n_steps": plan.n_steps, "single": t1, "batch8": t8,
           "ratio_batch8_over_8_single": t8["median_s"] / (len(STARTS) * t1["median_s"]),
           "bytes_per_member": per_member, "bytes_single": mem1["temp"] + mem1["output"]}
    print(f"{solver_name}: one {t1['median_s']:.3f} s, batch of 8 {t8['median_s']:.3f} s "
          f"(ratio {out['ratio_batch8_over_8_single']:.3f}), {per_member / 2**20:.1f} MiB per member")
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=0.3)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--solvers", default="rans,sph", help="the solvers to rerun; the others' batch-of-8 figures are kept from the JSON ('' keeps all)")
    ap.add_argument("--table1", action="store_true", help="also time the coarse Table 1 sweep (2 s)")
    ap.add_argument("--table1-solvers", default="rans", help="solvers of the Table 1 sweep (default rans)")
    ap.add_argument("--strategy", default="vmap", choices=("vmap", "loop"), help="the Table 1 sweep's strategy")
    args = ap.parse_args()
    old_cases = earlier("sweep_speed").get("cases", [])  # none on a fresh checkout (results/quick/)
    rerun = args.solvers.split(",") if args.solvers else []
    cases = [measure(s, args.t_end, args.repeats) if s in rerun else c
             for s, c in ((c["solver"], c) for c in old_cases)]
    cases += [measure(s, args.t_end, args.repeats) for s in rerun if s not in {c["solver"] for c in old_cases}]
    data = {"cases": cases, "precision": "float32", "resolution": "coarse", "threads": "XLA default (all cores)"}
    path = RESULTS / "sweep_speed.json"
    old = json.loads(path.read_text()).get("table1", {}) if path.exists() else {}
    data["table1"] = {k: v for k, v in old.items() if k in ("rans", "sph")}  # kept unless rerun
    if args.table1:
        for name in args.table1_solvers.split(","):
            t0 = time.perf_counter()
            res = table1_sweep(name, resolution="coarse", progress=False, strategy=args.strategy,
                               out=RESULTS / "table1")
            data["table1"][name] = {"wall_s": time.perf_counter() - t0, "t_end": 2.0, "strategy": args.strategy,
                                    "members": sum(r.n for r in res.values()),
                                    "groups": {f"H{round(100 * k)}": v.n for k, v in res.items()},
                                    "failed": {f"H{round(100 * k)}": v.failed for k, v in res.items()},
                                    "failed_tests": [v.labels[i] for v in res.values() for i in sorted(v.failed)]}
            print(f"Table 1 sweep (coarse, 2 s, {name}): {data['table1'][name]['wall_s']:.0f} s")
    write("sweep_speed", data)


if __name__ == "__main__":
    main()
