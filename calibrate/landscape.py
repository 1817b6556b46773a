"""Is the gradient informative? The misfit's landscape in one parameter, and reverse
mode against central differences, for a twin's window (issue 6).

A twin fits records made at `truth`. This maps J(p) over a range of p (forward runs),
compares d J/d p by reverse mode with central differences of three step sizes at a few
points, and follows the gauge's sensitivity d eta/d p over time (forward mode against a
central difference of step 1e-3 p): where the flow is chaotic at the particle scale the
tangent grows much faster than the difference quotient and the exact local derivative no
longer shows the loss's trend. Writes `calibrate/results/landscape.json` (one entry per
study, resolution and window) and `landscape-<entry>.png`.

    python calibrate/landscape.py --study sph-dam --t-end 0.15   # the CI twin's window
    python calibrate/landscape.py --study sph-dam --t-end 0.3
    python calibrate/landscape.py --study sph-box --t-end 0.2    # aerial box, gauge at 0.2 m
    python calibrate/landscape.py --study sph-case --t-end 0.8 --forward-only   # Case II, gauges 0.40, 0.85 m
    python calibrate/landscape.py --study sph-case --t-end 0.8 --forward-only --records rans   # cross-model
    python calibrate/landscape.py --study grid-case --t-end 0.8 --resolution paper   # grid, J(mu), forward runs

--forward-only maps J alone (the reverse and forward-mode passes cost most at long windows).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import plungerjax as pj
from plungerjax import validation as v
from plungerjax.io import atomic_path
from plungerjax.misfit import make_target
from plungerjax.misfit import misfit as calibrate_misfit
from plungerjax.records import Records
from plungerjax.scene import Column
from plungerjax.simulate import rollout, simulate
from plungerjax.solver import get_solver

RESULTS = Path(__file__).resolve().parent / "results"
VALUES = (0.02, 0.03, 0.04, 0.05, 0.06, 0.065, 0.07, 0.075, 0.08, 0.1)  # alpha, twins
CROSS_VALUES = (0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.07, 0.1)  # alpha, against the grid's records
MU_VALUES = (0.1, 0.2, 0.235, 0.3, 0.45, 0.6, 0.66, 0.8)  # friction, grid twin (truth 0.66)
PROBES = (0.02, 0.04, 0.06)
STEPS = (1e-3, 1e-4, 1e-5)


def study_scene(name: str, t_end: float, resolution: str) -> pj.Scene:
    if name == "sph-dam":  # dam break n^2 = 1, gauge in the surge
        scene = v.tank(0.6, 0.0, height=0.4, gauges=(0.15,), column=Column(0.1, 0.1), name="dam")
    elif name == "sph-box":  # the box released 1 cm above the water, gauge at 0.2 m
        scene = pj.Scene(name="box", flume=pj.Flume(length=0.5, height=0.3), water=pj.Water(depth=0.1),
                         box=pj.Box(length=0.1, start=0.01), gauges=pj.Gauges((0.2,)))
    elif name in ("sph-case", "grid-case"):  # the paper's Case II (L10H10P3), its gauges
        scene = pj.from_name("L10H10P3")
    else:
        raise SystemExit(f"unknown study {name!r}")
    return scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution=resolution, precision="float64"))


def landscape(name: str, t_end: float, resolution: str, truth: float = 0.07, derivatives: bool = True,
              records: str = "sph", values=None) -> dict:
    """J over the study's parameter values (SPH alpha; "grid-case": the grid's friction mu,
    forward runs only). records: "sph" (a twin: records at the truth) or "rans" (the grid
    solver's gauges: the cross-model question, which alpha makes SPH's waves the grid's)."""
    jax.config.update("jax_enable_x64", True)
    scene = study_scene(name, t_end, resolution)
    grid = name.startswith("grid")  # the grid solver's friction: forward runs only
    solver, param, derivatives = ("rans", "friction", False) if grid else ("sph", "alpha", derivatives)
    truth = 0.66 if grid else truth
    plan = pj.plan(scene, solver)
    sol = get_solver(solver, scene, plan)
    base = scene.params().astype(jnp.float64)
    sim_time = jnp.asarray(np.arange(plan.n_outputs + 1) * plan.output_dt)

    @jax.jit
    def gauge(value):
        _, obs, _ = rollout(sol, base.replace(**{param: value}), plan)
        return obs.eta

    if records == "rans":
        g = simulate(scene, "rans", plan=pj.plan(scene, "rans"), progress=False).gauges
        ref = Records(time=g.time, eta=g.eta, x=g.x, source="grid solver")
    else:
        ref = Records(time=sim_time, eta=gauge(truth), x=scene.gauges.x, source="twin")
    target = make_target(ref, np.asarray(sim_time), None, (0.0, 0.0))

    def misfit(alpha):  # [cm^2], calibrate's
        return calibrate_misfit(sim_time, gauge(alpha), target, 0.0)

    t0 = time.perf_counter()
    if values is None:
        values = MU_VALUES if grid else CROSS_VALUES if records == "rans" else VALUES
    values = tuple(sorted(set(values) | {truth}))
    J = [float(misfit(a)) for a in values]
    out = {"study": name, "records": "twin" if records == "sph" else "grid solver", "resolution": resolution, "t_end": t_end, "param": param,
           "truth": truth, "values": list(values), "J_cm2": J, "monotone": _monotone(values, J, truth),
           "gauges": list(scene.gauges.x), "best": values[int(np.argmin(J))], "J_at_truth_cm2": J[values.index(truth)]}
    if not derivatives:
        out["wall_s"] = time.perf_counter() - t0
        print(json.dumps(out, indent=1))
        return out
    grad = jax.jit(jax.grad(misfit))
    probes = []
    for a in PROBES:
        fd = {f"{d:g}": float(misfit(a + d) - misfit(a - d)) / (2 * d) for d in STEPS}
        probes.append({"alpha": a, "reverse": float(grad(a)), "central": fd})
    a = PROBES[0]
    tangent = jax.jit(lambda x: jax.jvp(gauge, (x,), (jnp.ones_like(x),))[1])(a)[:, 0]  # the first gauge
    quotient = (gauge(a * 1.001) - gauge(a * 0.999))[:, 0] / (0.002 * a)
    out.update(probes=probes, time=list(np.arange(plan.n_outputs + 1) * plan.output_dt),
               deta_dalpha_forward=np.asarray(tangent).tolist(), deta_dalpha_central=np.asarray(quotient).tolist(),
               tangent_at=a, wall_s=time.perf_counter() - t0)
    print(json.dumps({k: out[k] for k in ("study", "t_end", "J_cm2", "probes", "monotone")}, indent=1))
    return out


def _monotone(values, J, truth) -> bool:
    """J falls towards the truth from both sides."""
    left = [j for a, j in zip(values, J) if a <= truth]
    right = [j for a, j in zip(values, J) if a >= truth]
    return all(np.diff(left) < 0) and all(np.diff(right) > 0)


def plot(out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    two = "probes" in out
    fig, axs = plt.subplots(1, 1 + two, figsize=(5 + 5 * two, 3.8), squeeze=False)
    a1 = axs[0, 0]
    a1.semilogy(out["values"], np.maximum(out["J_cm2"], 1e-12), "o-")
    if out["records"] == "twin":
        a1.axvline(out["truth"], color="k", lw=0.8, ls="--")
    a1.set(xlabel=out.get("param", "alpha"), ylabel="misfit J [cm$^2$]", title=f"{out['study']}, {out['t_end']:g} s, {out['resolution']}, records: {out['records']}")
    if two:
        a2 = axs[0, 1]
        a2.semilogy(out["time"], np.abs(out["deta_dalpha_forward"]), label="forward mode (exact, local)")
        a2.semilogy(out["time"], np.abs(out["deta_dalpha_central"]), "--", label="central difference, 0.1%")
        a2.set(xlabel="t [s]", ylabel=f"|d eta / d alpha| [m] at alpha = {out['tangent_at']:g}")
        a2.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--study", required=True, choices=("sph-dam", "sph-box", "sph-case", "grid-case"))
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--t-end", type=float, required=True)
    ap.add_argument("--forward-only", action="store_true", help="J over alpha only (no derivatives)")
    ap.add_argument("--records", choices=("sph", "rans"), default="sph",
                    help="sph: a twin (records at alpha = 0.07); rans: the grid solver's gauges (cross-model)")
    ap.add_argument("--values", help="parameter values, comma separated (default: the study's)")
    ap.add_argument("--tag", default="", help="suffix of the results entry")
    args = ap.parse_args()
    values = None if args.values is None else [float(x) for x in args.values.split(",")]
    out = landscape(args.study, args.t_end, args.resolution, derivatives=not args.forward_only, records=args.records,
                    values=values)
    key = (f"{args.study}-{args.resolution}-{args.t_end:g}s" + ("-grid-records" if args.records == "rans" else "")
           + (f"-{args.tag}" if args.tag else ""))
    RESULTS.mkdir(parents=True, exist_ok=True)
    plot(out, RESULTS / f"landscape-{key}.png")
    path = RESULTS / "landscape.json"
    entries = json.loads(path.read_text()) if path.exists() else {}
    entries[key] = out
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(entries, indent=1) + "\n")


if __name__ == "__main__":
    main()
