"""How well each model carries a wave: one solitary wave (Grimshaw's third-order surface and the
grid's steady potential flow under it) started in both models and read at gauges as it travels.
The grid's solitary start is the validated one (tests/test_rans.py); the SPH has no solitary
start of its own (scene.water.solitary is refused), so this script builds one from the still-
water lattice: each column stretched under the surface (z' = z (h + eta) / h), the particle mass
scaled with the stretched area and the hydrostatic density under the local surface, and the
grid's initial face velocities interpolated to the particles. SPH runs in a tank of the whole
length (no far-wall reflection before t_end). Writes benchmarks/results/solitary_propagation.json.

    python benchmarks/solitary_propagation.py [--amplitude 0.4] [--variants "paper;alpha=0.02;delta=0.1;kernel=wendland"]
"""

from __future__ import annotations

import argparse
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from _common import parse_variant, sph_switches, write
from scipy.interpolate import RegularGridInterpolator  # scipy comes with jax

from plungerjax import validation as v
from plungerjax.scene import Solitary
from plungerjax.simulate import rollout
from plungerjax.solver import get_solver
from plungerjax.sph.particles import hydrostatic_density
from plungerjax.waves import solitary_surface

DEPTH, LENGTH, CREST_X = 0.1, 2.0, 0.5  # [m]
GAUGES = (0.5, 0.7, 0.9, 1.1)  # [m]; the crest starts at the first


def rolled(solver, params, plan, state=None) -> tuple[np.ndarray, float]:
    """Gauge records [m] (n_outputs + 1, gauges) and the wall time of the compiled run."""
    fn = jax.jit(lambda p, s: rollout(solver, p, plan, state=s, checkpoint=False)[1].eta)
    s0 = solver.init(params) if state is None else state
    jax.block_until_ready(fn(params, s0))  # compile (and a first run)
    t0 = time.perf_counter()
    eta = jax.block_until_ready(fn(params, s0))
    return np.asarray(eta), time.perf_counter() - t0


def sph_solitary_state(solver, params, grid, grid_state, amplitude):
    """The SPH state of the module docstring: the still-water lattice under the solitary surface."""
    s0 = solver.init(params)
    x, z, on = np.asarray(s0.x, float), np.asarray(s0.z, float), np.asarray(s0.active)
    eta = np.asarray(solitary_surface(jnp.asarray(x), amplitude, DEPTH, CREST_X), float)
    zn = z * (DEPTH + eta) / DEPTH
    faces_u = ((np.arange(grid.nx + 1) * grid.dx, (np.arange(grid.nz) + 0.5) * grid.dz), np.asarray(grid_state.u, float))
    faces_w = (((np.arange(grid.nx) + 0.5) * grid.dx, np.arange(grid.nz + 1) * grid.dz), np.asarray(grid_state.w, float))
    inside = x <= grid.nx * grid.dx
    pts = np.column_stack([np.minimum(x, grid.nx * grid.dx), zn])
    u, w = (np.where(inside, RegularGridInterpolator(*f, bounds_error=False, fill_value=None)(pts), 0.0)
            for f in (faces_u, faces_w))
    rho = hydrostatic_density(zn, DEPTH + eta, solver.plan.c0)
    mass = np.asarray(s0.mass) * (DEPTH + eta) / DEPTH * rho / np.asarray(s0.rho)
    dt = solver.plan.dtype
    keep = lambda new, old: jnp.asarray(np.where(on, new, old), dt)  # padding untouched
    s1 = eqx.tree_at(lambda q: (q.z, q.u, q.w, q.rho, q.mass), s0,
                     (keep(zn, z), keep(u, 0.0), keep(w, 0.0), keep(rho, np.asarray(s0.rho)),
                      keep(mass, np.asarray(s0.mass))))
    return solver.rebuild(s1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--amplitude", type=float, default=0.4, help="A/h")
    ap.add_argument("--variants", default="paper;alpha=0.02;delta=0.1;kernel=wendland",
                    help="SPH schemes, ';'-separated: paper, or alpha=X, delta=Y, kernel=wendland (comma-combined)")
    ap.add_argument("--t-end", type=float, default=0.6)
    ap.add_argument("--dp", type=float, default=0.004, help="SPH spacing [m] (the paper's 4 mm)")
    ap.add_argument("--grid", default="0.005,0.0025", help="grid dx,dz [m] (the paper's)")
    a = ap.parse_args()
    variants = {name: parse_variant(name, ("alpha", "delta", "kernel")) for name in a.variants.split(";") if name}
    dx, dz = (float(x) for x in a.grid.split(","))
    amp = a.amplitude * DEPTH
    scene = v.tank(LENGTH, DEPTH, height=0.2, gauges=GAUGES, solitary=Solitary(amp, CREST_X))
    grid, gplan, gparams = v.setup(scene, a.t_end, (dx, dz), "float32")
    eta, wall = rolled(grid, gparams, gplan)
    runs = {"grid (laminar)": {"crest_over_A": (eta.max(0) / amp).tolist(), "wall_s": wall,
                               "cells": grid.nx * grid.nz, "length_m": gplan.length}}
    print(runs, flush=True)
    still = v.tank(LENGTH, DEPTH, height=0.2, gauges=GAUGES)
    grid_start = grid.init(gparams)
    for name, variant in variants.items():
        _, plan, params = v.sph_setup(still, a.t_end, a.dp, "float32", **sph_switches(variant))
        plan = plan.replace(length=a.dp * np.floor(LENGTH / a.dp + 1e-9))  # the whole tank (module docstring)
        sph = get_solver("sph", still, plan)
        if "alpha" in variant:
            params = params.replace(alpha=jnp.asarray(variant["alpha"], plan.dtype))
        start = sph_solitary_state(sph, params, grid, grid_start, amp)
        eta, wall = rolled(sph, params, plan, start)
        runs[f"SPH {name}"] = {"crest_over_A": (eta.max(0) / amp).tolist(), "wall_s": wall, "alpha": float(params.alpha),
                               "particles": sph.n_water, "length_m": float(plan.length)}
        print(name, runs[f"SPH {name}"], flush=True)
    write("solitary_propagation", {"amplitude_over_h": a.amplitude, "depth_m": DEPTH, "gauges_m": list(GAUGES),
                                   "t_end": a.t_end, "dp_m": a.dp, "grid_m": [dx, dz], "precision": "float32",
                                   "runs": runs})


if __name__ == "__main__":
    main()
