"""The pressure solve against its baselines (issues: grid solver item 2, benchmarks item 4).

The systems the grid solver solves: Case II (L10H10P3) at the paper grid (dx = 5 mm,
dz = 2.5 mm; 280 x 128 cells after the plan's crop of the paper's 0.4 m height), float64,
the operator and right-hand side of each step's first solve (phi0: free surface, the box's
cut cells, enclosed air) at several times of a run; and the full tank (constant
coefficients, 280 x 160, a random right-hand side). Per preconditioner, the multigrid
V-cycle the solver uses and three baselines on the same stencil (the full tank's operator
inverted by cosine transforms, Jacobi, none; `plungerjax/rans/pressure.py`):

- CG iterations to a relative residual of 1e-8 from zero, and from the previous step's
  phi as the solver warm-starts (mean and max over the times);
- seconds per solve (median of repeats, compile apart) and per iteration;
- float32: the same systems cast, solved to 1e-6 (the solver's float32 tolerance), with
  the solution's relative error against a float64 solve to 1e-12.

    python benchmarks/pressure_solve.py [--resolution paper] [--times 0.1,0.2,0.32,0.4,0.6,0.8]
                                        [--repeats 5]        # -> results/pressure_solve.json
"""

from __future__ import annotations

import argparse
from functools import partial

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from _common import compile_and_time, write  # noqa: E402
from grid_speed import predictor  # noqa: E402
from jax import lax  # noqa: E402

import plungerjax as pj  # noqa: E402
from plungerjax.rans import freesurface as fs  # noqa: E402
from plungerjax.rans.pressure import Stencil, solve  # noqa: E402
from plungerjax.solver import get_solver  # noqa: E402

PRECONDITIONERS = ("multigrid", "transform", "jacobi", "none")
TOL, TOL32, MAXITER = 1e-8, 1e-6, 20000


def case_ii_systems(resolution, times):
    """(plan, {t: system}) of Case II's phi0 solve at times t; a system: its stencil,
    right-hand side, warm start (the state's phi), unknown and enclosed-air cell counts and
    the box bottom."""
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "rans", resolution=resolution, precision="float64", t_end=max(times))
    solver = get_solver("rans", scene, plan)
    params = scene.params().astype(plan.dtype)
    advance = jax.jit(lambda s, n: lax.fori_loop(0, n, lambda i, c: solver.step(c, params), s))

    @jax.jit
    def system(s):
        geom, (geometry, cells), *_, u, w = predictor(solver, s, params)
        _, Ax, Az = geometry
        u, w = solver.walls(u, w, Ax, Az, s.body.w)
        a = fs.poisson_stencil(s.F, solver.dx, solver.dz, V=geom[0], Ax=Ax, Az=Az, liq=cells)
        return a, solver.rhs(u, w, cells, geometry), s.phi, cells, cells - fs.water_mask(s.F, geom[0])

    s, step, out = jax.jit(solver.init)(params), 0, {}
    for t in sorted(times):
        n = int(round(t / plan.dt))
        s, step = advance(s, n - step), n
        a, f, x0, cells, enclosed = system(s)
        out[t] = {"stencil": a, "rhs": f, "warm": x0, "unknowns": int(cells.sum()),
                  "enclosed_air_cells": int(enclosed.sum()), "box_bottom_m": float(s.body.z)}
    return plan, out


def full_tank(nx, nz, dx, dz):
    d = jnp.zeros((nx, nz)).at[:, -1].set(2.0 / dz**2)
    a = Stencil(bx=jnp.ones((nx - 1, nz)), bz=jnp.ones((nx, nz - 1)), d=d, dx=dx, dz=dz)
    return {"stencil": a, "rhs": jax.random.normal(jax.random.PRNGKey(0), (nx, nz)), "warm": None,
            "unknowns": nx * nz, "enclosed_air_cells": 0}


def timed_solve(a, f, x0, pc, tol, repeats):
    fn = jax.jit(partial(solve, tol=tol, maxiter=MAXITER, preconditioner=pc))
    timing, (p, info) = compile_and_time(fn, a, f, x0, repeats=repeats)
    its = int(info.iterations)
    return p, {"iterations": its, "residual": float(info.residual), "converged": float(info.residual) <= tol,
               "solve_s": timing["median_s"], "per_iteration_s": timing["median_s"] / max(its, 1),
               "compile_s": timing["compile_s"]}


def measure(system, repeats):
    a, f, warm = system["stencil"], system["rhs"], system["warm"]
    row = {k: system[k] for k in system if k not in ("stencil", "rhs", "warm")}
    zero = jnp.zeros_like(f)
    for pc in PRECONDITIONERS:
        _, row[pc] = timed_solve(a, f, zero, pc, TOL, repeats)
        if warm is not None:
            _, row[pc]["warm"] = timed_solve(a, f, warm, pc, TOL, repeats)
        print(f"  {pc}: {row[pc]['iterations']} its, {1e3 * row[pc]['solve_s']:.1f} ms", flush=True)
    exact, _ = solve(a, f, tol=1e-12, maxiter=MAXITER)
    a32 = jax.tree_util.tree_map(lambda x: x.astype(jnp.float32), a)
    p32, r = timed_solve(a32, f.astype(jnp.float32), zero.astype(jnp.float32), "multigrid", TOL32, repeats)
    r["relative_error_vs_float64"] = float(jnp.linalg.norm(p32.astype(jnp.float64) - exact) / jnp.linalg.norm(exact))
    true = a.apply(p32.astype(jnp.float64)) - f
    r["true_residual_float64"] = float(jnp.linalg.norm(true) / jnp.linalg.norm(f))
    row["float32_multigrid"] = r
    return row


def summary(rows):
    """Per preconditioner over the Case II times: mean and max iterations (cold, warm),
    median seconds per solve and per iteration."""
    out = {}
    for pc in PRECONDITIONERS:
        its = [r[pc]["iterations"] for r in rows]
        warm = [r[pc]["warm"]["iterations"] for r in rows if "warm" in r[pc]]
        out[pc] = {"iterations_mean": float(np.mean(its)), "iterations_max": int(max(its)),
                   "warm_iterations_mean": float(np.mean(warm)) if warm else None,
                   "warm_iterations_max": int(max(warm)) if warm else None,
                   "solve_s_median": float(np.median([r[pc]["solve_s"] for r in rows])),
                   "per_iteration_s_median": float(np.median([r[pc]["per_iteration_s"] for r in rows])),
                   "all_converged": all(r[pc]["converged"] for r in rows)}
    mg = out["multigrid"]["solve_s_median"]
    for pc in PRECONDITIONERS:
        out[pc]["time_over_multigrid"] = out[pc]["solve_s_median"] / mg
    f32 = [r["float32_multigrid"] for r in rows]
    out["float32_multigrid"] = {"iterations_max": int(max(r["iterations"] for r in f32)),
                                "relative_error_max": float(max(r["relative_error_vs_float64"] for r in f32))}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="paper")
    ap.add_argument("--times", default="0.1,0.2,0.32,0.4,0.6,0.8", help="s, comma-separated")
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    times = [float(t) for t in a.times.split(",")]
    plan, systems = case_ii_systems(a.resolution, times)
    out = {"case": "L10H10P3", "resolution": a.resolution, "grid": [plan.nx, plan.nz], "dx": plan.dx,
           "dz": plan.dz, "tolerance": TOL, "float32_tolerance": TOL32, "case_ii": {}}
    for t, system in systems.items():
        print(f"Case II at t = {t} s", flush=True)
        out["case_ii"][str(t)] = measure(system, a.repeats)
    out["case_ii_summary"] = summary(list(out["case_ii"].values()))
    print("full tank, 280 x 160", flush=True)
    out["full_tank_280x160"] = measure(full_tank(280, 160, 0.005, 0.0025), a.repeats)
    write("pressure_solve", out)


if __name__ == "__main__":
    main()
