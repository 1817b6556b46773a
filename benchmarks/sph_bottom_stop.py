"""Does the SPH box reach the bottom? A case with the dynamic box (default Case III,
L10H18P3: the deepest of the three, the longest squeeze), float32 (coarse by default), run as an
ensemble per scheme variant. The members differ only in t_end: the plan sizes the domain
for the far-wall reflection to miss every gauge until t_end, so the particle count, the
sort order and with them the float32 round-off differ, while the water near the box
sees the same physics until t_end. The last 2-3 particle rows under the box either drain
or jam (a static film: the box rests on it), and which one happens is sensitive to that
round-off, so a single run says little: the ensemble gives the share that reach the gap
of one particle spacing (the paper's SPH stop, `plan.stop_length`).

Per run: the stop time (first time the gap is below dp), whether the box is held at the
end, the final gap, the gap every 0.1 s, the run's wall time.

    python benchmarks/sph_bottom_stop.py [--case L10H18P3] [--resolution coarse] [--t-ends 1.0,1.1,1.2,1.3,1.5]
        [--variants "paper;alpha=0.02;alpha=0;delta=0.1"]

A variant is `paper` (the paper's scheme: alpha = 0.07, no density diffusion) or
`;`-separated items `alpha=X` (Monaghan's alpha, a differentiable parameter) and
`delta=Y` (the delta-SPH option, `--density-diffusion`), comma-joined to combine them.
Writes benchmarks/results/sph_bottom_stop_<resolution>.json (`--keep`: the variants of the
last one that this run does not redo stay, each with the date and commit it was measured at).
"""

from __future__ import annotations

import argparse
import time

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from _common import commit, earlier, now, parse_variant, sph_switches, write

import plungerjax as pj
from plungerjax import validation as v
from plungerjax.simulate import run


def one(case: str, variant: dict, t_end: float, resolution: str) -> dict:
    scene = pj.from_name(case)
    solver, plan, params = v.sph_setup(scene, t_end, resolution, "float32", **sph_switches(variant))
    if "alpha" in variant:
        params = eqx.tree_at(lambda p: p.alpha, params, jnp.asarray(variant["alpha"], params.alpha.dtype))
    t0 = time.perf_counter()
    state, obs, _ = run(solver, params, plan, progress=False)
    wall = time.perf_counter() - t0
    z = np.asarray(obs.z, float)
    every = max(1, int(round(0.1 / plan.output_dt)))
    held = bool(float(state.body.held) == 1.0)
    rec = {"t_end": t_end, "domain_length_m": plan.length, "water_particles": solver.n_water,
           "held": held, "t_stop_s": float(state.body.t_stop) if held else None, "final_gap_mm": float(1e3 * z[-1]),
           "gap_every_0.1s_mm": [round(float(1e3 * g), 2) for g in z[::every]], "wall_s": wall}
    print(case, variant or "paper", rec, flush=True)
    return rec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="L10H18P3")
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--t-ends", default="1.0,1.1,1.2,1.3,1.5")
    ap.add_argument("--variants", default="paper;alpha=0.02;alpha=0;delta=0.1")
    ap.add_argument("--keep", action="store_true",
                    help="keep the variants of the last JSON at this resolution that this run does not redo")
    a = ap.parse_args()
    t_ends = [float(t) for t in a.t_ends.split(",")]
    plan = pj.plan(pj.from_name(a.case), "sph", resolution=a.resolution, precision="float32", t_end=t_ends[0])
    last = earlier(f"sph_bottom_stop_{a.resolution}") if a.keep else {}
    if last and last["case"] != a.case:
        raise SystemExit(f"--keep: the last JSON holds {last['case']}, not {a.case}: nothing to keep")
    results = {k: {"measured": last["machine"]["date"], "commit": last["machine"].get("commit"), **r}
               for k, r in last.get("variants", {}).items()}
    for name in a.variants.split(";"):
        runs = [one(a.case, parse_variant(name), t, a.resolution) for t in t_ends]
        stops = [r["t_stop_s"] for r in runs if r["held"]]
        results[name] = {"measured": now(), "commit": commit(), "runs": runs, "reached": len(stops), "members": len(runs),
                         "t_stop_median_s": float(np.median(stops)) if stops else None,
                         "jammed_gaps_mm": [round(r["final_gap_mm"], 1) for r in runs if not r["held"]]}
    write(f"sph_bottom_stop_{a.resolution}", {"case": a.case, "resolution": a.resolution, "precision": "float32", "dp_m": plan.dp,
                              "stop_length_m": plan.stop_length, "variants": results})


if __name__ == "__main__":
    main()
