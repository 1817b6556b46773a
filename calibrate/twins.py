"""Twin experiments and the cross-model study at a chosen preset (issue 6, item 4 and 5).

Each study makes gauge records with known parameters, starts elsewhere, fits with
`plungerjax.calibrate.calibrate`, and writes `calibrate/results/<study>.h5` (the
calibration layout) and `<study>.png` (loss and parameters per iteration), and a line
in `calibrate/results/summary.json` (fitted values, iterations, wall time, peak RSS).

    python calibrate/twins.py --study grid-mu            # mu = 0.66 from 0.2
    python calibrate/twins.py --study grid-mu-noise      # + 1 mm noise (seed 0), 0.02 s clock offset
    python calibrate/twins.py --study sph-alpha          # alpha = 0.07 from 0.02
    python calibrate/twins.py --study sph-mu-alpha       # both, dynamic box
    python calibrate/twins.py --study cross              # SPH alpha, mu fitted to grid records (Case II)
    python calibrate/twins.py --study sph-alpha-box --t-end 0.2 --gradient central   # landscape.py's box scene
    options: --resolution paper|coarse  --t-end 2.0  --max-iter 30  --noise 0.001  --params alpha (a subset)
             --gradient reverse|central  --smoothing 0.1

Each fit also reports the Gauss-Newton standard errors of its parameters for records
with `--noise` metres of noise (default 1 mm, the noisy study's level): whether such
records could pin the parameters down at all (`misfit.standard_errors`).

Over 0.8 s at the paper preset the grid's gauges decorrelate in mu after the bottom stop
(a local minimum at mu = 0.2-0.235; `landscape.py --study grid-case`): grid-mu there wants
--t-end 0.4, where J(mu) is smooth. The paper preset runs for hours on 2 cores (a 2 s Case II grid gradient is several
forward runs); --resolution coarse --t-end 0.6 gives a first look in minutes.
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import plungerjax as pj
from plungerjax.calibrate import calibrate, plot_history, write_calibration
from plungerjax.io import atomic_path
from plungerjax.records import Records
from plungerjax.simulate import simulate

RESULTS = Path(__file__).resolve().parent / "results"
STUDIES = {
    "grid-mu": dict(solver="rans", params=("friction",), truth={"friction": 0.66}, start={"friction": 0.2}),
    "grid-mu-noise": dict(solver="rans", params=("friction", "offset"), truth={"friction": 0.66, "offset": 0.02},
                          start={"friction": 0.2}, noise=0.001),
    "sph-alpha": dict(solver="sph", params=("alpha",), truth={"alpha": 0.07}, start={"alpha": 0.02}),
    "sph-mu-alpha": dict(solver="sph", params=("friction", "alpha"), truth={"friction": 0.66, "alpha": 0.07},
                         start={"friction": 0.2, "alpha": 0.02}),
    "sph-alpha-box": dict(solver="sph", params=("alpha",), truth={"alpha": 0.07}, start={"alpha": 0.02},
                          scene="sph-box"),
}


def records_from(result, offset: float = 0.0, noise: float = 0.0, seed: int = 0) -> Records:
    """A run's gauges as records on a clock shifted by `offset` (record time = t + offset),
    with Gaussian noise of `noise` metres (fixed seed)."""
    eta = np.asarray(result.gauges.eta, float)
    if noise:
        eta = eta + np.random.default_rng(seed).normal(0.0, noise, eta.shape)
    return Records(time=jnp.asarray(np.asarray(result.gauges.time) + offset), eta=jnp.asarray(eta),
                   x=result.gauges.x, source="twin")


def run_study(name: str, resolution: str, t_end: float, max_iter: int, noise: float = 0.001,
              gradient: str = "reverse", smoothing: float = 0.1, params: tuple[str, ...] | None = None) -> dict:
    jax.config.update("jax_enable_x64", True)
    scene = pj.from_name("L10H10P3")
    if "scene" in STUDIES.get(name, {}):
        from landscape import study_scene  # calibrate/landscape.py, beside this script

        scene = study_scene(STUDIES[name]["scene"], t_end, resolution)
    if name == "cross":
        plan_grid = pj.plan(scene, "rans", resolution=resolution, precision="float64", t_end=t_end)
        rec = records_from(simulate(scene, "rans", plan=plan_grid, progress=True))
        spec = dict(solver="sph", params=("friction", "alpha"), truth={}, start={"friction": 0.66, "alpha": 0.07})
    else:
        spec = STUDIES[name]
        plan_t = pj.plan(scene, spec["solver"], resolution=resolution, precision="float64", t_end=t_end)
        truth = {k: v for k, v in spec["truth"].items() if k != "offset"}
        ref = simulate(scene, spec["solver"], scene.params().replace(**truth), plan_t, progress=True)
        rec = records_from(ref, spec["truth"].get("offset", 0.0), spec.get("noise", 0.0))
    if params is not None:  # fit a subset; the rest stay at the records' values (or the study's start)
        unknown = sorted(set(params) - set(spec["params"]))
        if unknown:
            raise SystemExit(f"--params: {', '.join(unknown)} not fitted by study {name!r} (it fits {', '.join(spec['params'])})")
        spec = {**spec, "params": tuple(params), "start": {k: spec["start"][k] for k in params if k in spec["start"]}}
    plan = pj.plan(scene, spec["solver"], resolution=resolution, precision="float64", t_end=t_end)
    t0 = time.perf_counter()
    fit = calibrate(scene, spec["solver"], rec, spec["params"], start=spec["start"], plan=plan,
                    max_iter=max_iter, progress=True, checkpoint="planned", uncertainty=noise,
                    gradient=gradient, smoothing=smoothing)
    wall = time.perf_counter() - t0
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = study_stem(name, resolution, t_end, gradient, params)
    write_calibration(fit, RESULTS / f"{stem}.h5")
    plot_history(fit, RESULTS / f"{stem}.png", truth=spec["truth"])
    out = {"study": name, "resolution": resolution, "t_end": t_end, "gradient": gradient,
           "smoothing": smoothing if gradient == "central" else None, "fitted": fit.values, "truth": spec["truth"],
           "start": spec["start"], "iterations": fit.iterations, "stopped": fit.stopped,
           "loss_first": float(fit.history["loss"][0]), "loss_last": fit.loss, "wall_s": wall,
           "standard_error": fit.standard_error, "noise_m": fit.noise, "fit_wall_s": fit.wall_s,
           "peak_rss_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}
    print(json.dumps(out, indent=1))
    return out


def study_stem(name, resolution, t_end, gradient, params=None) -> str:
    """The result files' stem and the summary's key: study, preset, window (+ gradient, fitted subset)."""
    return (f"{name}-{resolution}-{t_end:g}s" + ("-central" if gradient == "central" else "")
            + (f"-{'-'.join(params)}" if params else ""))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--study", required=True, choices=sorted(STUDIES) + ["cross"])
    ap.add_argument("--resolution", default="paper")
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--max-iter", type=int, default=30)
    ap.add_argument("--noise", type=float, default=0.001, help="record noise [m] the standard errors assume")
    ap.add_argument("--gradient", choices=("reverse", "central"), default="reverse")
    ap.add_argument("--smoothing", type=float, default=0.1)
    ap.add_argument("--params", default=None, help="fit only these (comma list of the study's), e.g. alpha")
    args = ap.parse_args()
    params = tuple(args.params.split(",")) if args.params else None
    out = run_study(args.study, args.resolution, args.t_end, args.max_iter, args.noise, args.gradient, args.smoothing,
                    params)
    summary_path = RESULTS / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    summary[study_stem(args.study, args.resolution, args.t_end, args.gradient, params)] = out
    with atomic_path(summary_path) as tmp:
        tmp.write_text(json.dumps(summary, indent=1) + "\n")


if __name__ == "__main__":
    main()
