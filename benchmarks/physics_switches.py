"""Model no more than a scene needs: what each physics switch the plan can turn off or
crop saves, and what it costs, on Case II (grid solver).

Reference: float64, k-epsilon, the default domain (OUTLET_BUFFER beyond the last gauge).
Each variant changes one thing (float32; laminar; the outlet 0.25 or 0.10 m beyond the
last gauge; float32 and laminar together). Time: the jitted rollout, compile apart
(median of --repeats). Cost: the RMS difference of the gauge records (both gauges) from
the reference's, over the reference's largest |eta|, and of the box trajectory.
The grid solver has no air phase to switch off (free-surface VOF; enclosed air is a
pressure cell), and SPH's switches (kernel, delta-SPH) change the scheme, not its extent:
they are in sph_validation.py.

    python benchmarks/physics_switches.py [--resolution coarse] [--t-end 1.2] [--repeats 1]
        [--variants reference,float32,laminar,outlet_0.25,outlet_0.10,float32_laminar]
"""

from __future__ import annotations

import argparse

import jax
import numpy as np
from _common import comma_list, compile_and_time, write

import plungerjax as pj
from plungerjax.simulate import rollout
from plungerjax.solver import get_solver

VARIANTS = {  # key: (name, precision, plan switches); the first is the reference
    "reference": ("reference (float64, k-epsilon)", "float64", {}),
    "float32": ("float32", "float32", {}),
    "laminar": ("laminar", "float64", {"turbulence": "laminar"}),
    "outlet_0.25": ("outlet 0.25 m past the last gauge", "float64", {"outlet_buffer": 0.25}),
    "outlet_0.10": ("outlet 0.10 m past the last gauge", "float64", {"outlet_buffer": 0.10}),
    "float32_laminar": ("float32 + laminar", "float32", {"turbulence": "laminar"}),
}


def one(scene, resolution, t_end, precision, switches, repeats):
    plan = pj.plan(scene, "rans", resolution=resolution, precision=precision, t_end=t_end, **switches)
    solver = get_solver("rans", scene, plan)
    params = scene.params().astype(plan.dtype)
    fn = jax.jit(lambda p: rollout(solver, p, plan, checkpoint=False)[1])
    timing, obs = compile_and_time(fn, params, repeats=repeats)
    return plan, timing, np.asarray(obs.eta, float), np.asarray(obs.z, float)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--t-end", type=float, default=1.2)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--variants", default=",".join(VARIANTS), help="comma list (the reference always runs, first)")
    args = ap.parse_args()
    keys = ["reference"] + [k for k in comma_list(ap, "--variants", args.variants, VARIANTS) if k != "reference"]
    jax.config.update("jax_enable_x64", True)
    scene = pj.from_name("L10H10P3")
    rows, ref = {}, None
    for name, precision, switches in (VARIANTS[k] for k in keys):
        plan, timing, eta, z = one(scene, args.resolution, args.t_end, precision, switches, args.repeats)
        if ref is None:
            ref = (timing, eta, z)
        scale = np.max(np.abs(ref[1]))
        rows[name] = {"precision": precision, "switches": switches, "cells": plan.nx * plan.nz,
                      "domain_m": plan.length, "timing": timing,
                      "time_over_reference": timing["median_s"] / ref[0]["median_s"],
                      "gauge_rms_over_max": float(np.sqrt(np.mean((eta - ref[1]) ** 2)) / scale),
                      "box_z_rms_m": float(np.sqrt(np.mean((z - ref[2]) ** 2)))}
        r = rows[name]
        print(f"{name}: {timing['median_s']:.1f} s (x {r['time_over_reference']:.2f}), gauges "
              f"{100 * r['gauge_rms_over_max']:.3g}% RMS, box {1e3 * r['box_z_rms_m']:.3g} mm RMS", flush=True)
    write("physics_switches", {"case": "L10H10P3", "solver": "rans", "resolution": args.resolution,
                               "t_end": args.t_end, "variants": rows})


if __name__ == "__main__":
    main()
