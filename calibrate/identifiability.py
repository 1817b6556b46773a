"""What each record set can tell about mu, per friction model, before any fit (issue #34,
item 4): the Gauss-Newton standard error of the friction coefficient at mu = 0.66 from

- the gauges alone (1 mm noise at the output rate, 100 Hz),
- a record of the box bottom alone (1 mm noise at 25 Hz, as a video gives it),
- both together,

for our grid on Cases II and III and the friction models in which mu can act. One
forward-mode pass per case and model (`jax.jvp` through the rollout: d eta / d mu and
d z / d mu at every output time), then SE = sigma / sqrt(sum (d r / d mu)^2) over each set
(the box's sensitivity interpolated to the 25 Hz samples). It is what
`plungerjax calibrate --dry-run` prints, for the three record sets at once.

    python calibrate/identifiability.py [--resolution coarse] [--t-end 0.8] [--cases II,III]
        [--models excess,sidewall]  -> calibrate/results/identifiability_<resolution>.json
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
from plungerjax.io import atomic_path
from plungerjax.scene import CASES
from plungerjax.simulate import rollout
from plungerjax.solver import get_solver

RESULTS = Path(__file__).resolve().parent / "results"
GAUGE_NOISE, BOX_NOISE, BOX_RATE = 1e-3, 1e-3, 25.0  # [m], [m], [Hz]


def sensitivities(case: str, model: str, resolution: str, t_end: float) -> dict:
    """d eta / d mu (n_t, n_g) and d z / d mu (n_t,) at mu = 0.66, by one jvp."""
    jax.config.update("jax_enable_x64", True)
    scene = pj.from_name(CASES[case])
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution=resolution))
    plan = pj.plan(scene, "rans", precision="float64", friction_model=model)
    solver = get_solver("rans", scene, plan)
    base = scene.params().astype(jnp.float64)

    def observed(mu):
        obs = rollout(solver, base.replace(friction=mu), plan)[1]
        return obs.eta, obs.z

    t0 = time.perf_counter()
    (eta, z), (deta, dz) = jax.jvp(observed, (jnp.asarray(0.66),), (jnp.asarray(1.0),))
    time_s = np.arange(plan.n_outputs + 1) * plan.output_dt
    return {"time": time_s, "deta": np.asarray(deta), "dz": np.asarray(dz), "z": np.asarray(z),
            "wall_s": time.perf_counter() - t0}


def standard_errors(s: dict) -> dict:
    """SE of mu from the gauges, the box and both (module docstring)."""
    fisher_g = float(np.sum(s["deta"] ** 2)) / GAUGE_NOISE**2
    t_box = np.arange(0.0, s["time"][-1] + 1e-9, 1.0 / BOX_RATE)
    fisher_b = float(np.sum(np.interp(t_box, s["time"], s["dz"]) ** 2)) / BOX_NOISE**2
    se = lambda f: float(1.0 / np.sqrt(f)) if f > 0 else float("inf")  # noqa: E731
    return {"gauges": se(fisher_g), "box": se(fisher_b), "both": se(fisher_g + fisher_b),
            "max_gauge_sensitivity_mm_per_unit_mu": float(np.abs(s["deta"]).max() * 1e3),
            "max_box_sensitivity_mm_per_unit_mu": float(np.abs(s["dz"]).max() * 1e3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="coarse")
    ap.add_argument("--t-end", type=float, default=0.8)
    ap.add_argument("--cases", default="II,III")
    ap.add_argument("--models", default="excess,sidewall")
    a = ap.parse_args()
    path = RESULTS / f"identifiability_{a.resolution}.json"
    out = json.loads(path.read_text()) if path.exists() else {}
    out.update({"noise_m": {"gauges": GAUGE_NOISE, "box": BOX_NOISE}, "box_rate_hz": BOX_RATE, "mu": 0.66,
                "t_end": a.t_end, "resolution": a.resolution, "solver": "rans"})
    for case in a.cases.split(","):
        for model in a.models.split(","):
            s = sensitivities(case, model, a.resolution, a.t_end)
            row = {**standard_errors(s), "wall_s": s["wall_s"]}
            out.setdefault("standard_error_of_mu", {}).setdefault(f"Case {case}", {})[model] = row
            print(f"Case {case} {model}: SE(mu) gauges {row['gauges']:.3g}, box {row['box']:.3g}, "
                  f"both {row['both']:.3g} ({s['wall_s']:.0f} s)", flush=True)
            with atomic_path(path) as tmp:
                tmp.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
