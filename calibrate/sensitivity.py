"""How much do the gauges move with one parameter? Forward runs only (issue 6): the RMS
and largest gauge difference between runs at `--values` and the run at the first value,
against the record noise a calibration would face. Where a small change (0.659 against
0.66) moves the gauges about as much as a large one (0.2 against 0.66), the response is
the flow's chaos, not the parameter's signal. Writes `calibrate/results/sensitivity.json`
(one entry per solver, case, parameter, preset and window).

    python calibrate/sensitivity.py --solver sph --param friction --values 0.66,0.2,0.659 --t-end 0.45
    python calibrate/sensitivity.py --solver rans --param friction --values 0.66,0.2 --t-end 0.4 --resolution paper
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import jax
import numpy as np

import plungerjax as pj
from plungerjax.io import atomic_path
from plungerjax.simulate import simulate

RESULTS = Path(__file__).resolve().parent / "results"


def gauge_response(case, solver, param, values, t_end, resolution) -> dict:
    """{value: {rms_m, max_m}} of the gauges against the run at values[0], float64."""
    scene = pj.from_name(case)
    plan = pj.plan(scene, solver, resolution=resolution, precision="float64", t_end=t_end)
    eta = {v: np.asarray(simulate(scene, solver, scene.params().replace(**{param: v}), plan, progress=False).gauges.eta)
           for v in values}
    base = eta[values[0]]
    return {"largest_abs_eta_m": float(np.abs(base).max()),
            "against": values[0],
            "response": {f"{v:g}": {"rms_m": float(np.sqrt(np.mean((eta[v] - base) ** 2))),
                                    "max_m": float(np.abs(eta[v] - base).max())} for v in values[1:]}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", choices=("rans", "sph"), required=True)
    ap.add_argument("--case", default="L10H10P3")
    ap.add_argument("--param", required=True, help="a scene parameter: friction, alpha, ...")
    ap.add_argument("--values", required=True, help="comma list; the first is the reference")
    ap.add_argument("--t-end", type=float, required=True)
    ap.add_argument("--resolution", default="coarse")
    a = ap.parse_args()
    values = [float(x) for x in a.values.split(",")]
    if len(values) < 2:
        ap.error(f"--values: {a.values!r}: give the reference and at least one more value")
    jax.config.update("jax_enable_x64", True)
    out = gauge_response(a.case, a.solver, a.param, values, a.t_end, a.resolution)
    for v, r in out["response"].items():
        print(f"{a.solver} {a.case} {a.resolution} {a.t_end:g} s: {a.param} {v} against {values[0]:g}: gauges "
              f"{1e6 * r['rms_m']:.3g} um RMS, {1e6 * r['max_m']:.3g} um largest (largest |eta| "
              f"{1e3 * out['largest_abs_eta_m']:.1f} mm)")
    path = RESULTS / "sensitivity.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    data[f"{a.solver}-{a.case}-{a.param}-{a.resolution}-{a.t_end:g}s"] = out
    RESULTS.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
