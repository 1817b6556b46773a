"""The box's wall-friction models side by side (issue #34, item 2): which one the evidence
supports, and which ones stall a box the paper ran.

Per model (`plungerjax.body`: excess, coulomb, sidewall, none; mu = 0.66):
- **Stalls, the 19 Table 1 tests** (cheap, no wave model): (a) statically: the highest box
  bottom, between the start and the stop, where the friction at full strength in still
  water, mu N, reaches the box's weight less its buoyancy (the box could hang there);
  (b) dynamically: the still-water box (`hydrostatic` solver: gravity, buoyancy, friction,
  no waves) released as in the paper: does it reach the stop within 2 s, and if not, where
  it creeps (a stall). A model that stalls a test the paper ran disagrees with the
  experiment, whose boxes all reached the bottom.
- **Cases I, II and III with our grid** (`--resolution`, paper by default, float32): the
  box bottom at 0.2 and 0.4 s, the stop time (or the height at t_end where it never
  stopped), H/h at both gauges, the largest friction and normal force, and for Case III
  the force balance at t = 0.4 s (the fluid's normal force on top, front and bottom) beside
  the paper's RANS numbers (top 26.6, front 78.6, bottom 156.0 N/m; weight 130.5 N/m).

    python benchmarks/friction_models.py [--resolution paper] [--cases I,II,III] [--t-end 1.0]
        [--models excess,coulomb,sidewall,none] [--quick]
        -> results/friction_models.json, friction_models.png
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np
from _common import RESULTS, earlier, leading_waves, save_figure, write

import plungerjax as pj
from plungerjax.body import BodyModel, normal_force, side_ratio, still_water_forces
from plungerjax.paper import PAPER, face_forces, figure_scene
from plungerjax.plan import SWITCH_CHOICES
from plungerjax.scene import CASES, TABLE1, G
from plungerjax.simulate import simulate

MODELS = SWITCH_CHOICES["friction_model"]
BOX_TIMES = (0.2, 0.4)  # [s] the box bottom reported
STILL_T_END = 2.0  # [s] the still-water box's run: long enough for every Table 1 box to reach the stop


def static_stall(scene, model: str, n: int = 2001) -> float | None:
    """The highest box bottom between its start and one stop length above the bottom where
    mu N >= M g - F_b in still water (N from the model with the still-water front force),
    or None: where a box at rest would hang."""
    box, depth = scene.box, scene.water.depth
    params = scene.params()
    body = BodyModel(height=box.height, stop_length=0.0, friction_model=model, flume_width=scene.flume.width)
    z = jnp.linspace(scene.box_bottom0(), 0.0025, n)
    fb, fx = still_water_forces(z, depth, box.length, box.height)
    weight = box.mass() * G
    friction = box.friction * normal_force(fx, fx, weight, model, side_ratio(params, body))
    hangs = np.asarray(friction >= weight - fb)
    return float(z[np.argmax(hangs)]) if hangs.any() else None


def still_water_fall(name: str, model: str) -> dict:
    """The hydrostatic solver's box (no waves): reached the stop or the height it creeps at."""
    scene = pj.from_name(name)
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=STILL_T_END))
    plan = pj.plan(scene, "hydrostatic", precision="float64", friction_model=model)
    with tempfile.TemporaryDirectory() as d:
        r = simulate(scene, "hydrostatic", plan=plan, progress=False, out=Path(d))
    t_stop = float(r.body.t_stop)
    z, w = np.asarray(r.body.z), np.asarray(r.body.w)
    return {"reaches_stop": t_stop >= 0, "t_stop_s": t_stop if t_stop >= 0 else None,
            "z_end_mm": float(z[-1]) * 1e3, "w_end_m_s": float(w[-1])}


def stalls(models) -> dict:
    out = {}
    for model in models:
        rows = {}
        for name in TABLE1:
            scene = pj.from_name(name)
            hang = static_stall(scene, model)
            rows[name] = {"static_hang_z_mm": None if hang is None else hang * 1e3, **still_water_fall(name, model)}
        out[model] = {"tests": rows, "stalls_still_water": sorted(n for n, r in rows.items() if not r["reaches_stop"]),
                      "could_hang_static": sorted(n for n, r in rows.items() if r["static_hang_z_mm"] is not None)}
        print(f"{model}: still-water stalls {out[model]['stalls_still_water']}, "
              f"static hangs {out[model]['could_hang_static']}", flush=True)
    return out


def grid_case(case: str, model: str, resolution: str, t_end: float) -> dict:
    """Our grid, one case, one friction model: the box, the waves, the forces."""
    scene = figure_scene(CASES[case], resolution, t_end, None)
    plan = pj.plan(scene, "rans", precision="float32", friction_model=model)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        r = simulate(scene, "rans", plan=plan, progress=False, out=Path(d))
    wall = time.perf_counter() - t0
    bt, bz, bw = (np.asarray(getattr(r.body, k), float) for k in ("time", "z", "w"))
    forces = np.asarray(r.body.forces, float)
    t_stop = float(r.body.t_stop)
    entry = {"z_mm": {f"{a:g}": float(np.interp(a, bt, bz)) * 1e3 for a in BOX_TIMES},
             "t_stop_s": t_stop if t_stop >= 0 else None,
             "z_end_mm": float(bz[-1]) * 1e3, "w_end_m_s": float(bw[-1]),
             "gauges": leading_waves(scene, r), "max_friction_N_m": float(np.abs(forces[:, 1]).max()),
             "max_normal_N_m": float(forces[:, 3].max()), "wall_s": wall,
             "box": {"time": bt[::2].round(5).tolist(), "z": bz[::2].round(6).tolist()}}
    faces = face_forces(r) if case == "III" else None
    if faces is not None:
        entry["faces_at_0.4_s"] = {k: v["normal"] for k, v in faces.items()}
        entry["weight_N_m"] = scene.box.mass() * G
    print(f"  {case} {model}: z {entry['z_mm']}, stop {entry['t_stop_s']}, "
          f"H/h {[g['H_over_h'] for g in entry['gauges'].values()]}, {wall:.0f} s", flush=True)
    return entry


def chart(cases: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(cases), figsize=(5 * len(cases), 4), squeeze=False)
    for ax, (case, runs) in zip(axes[0], cases.items(), strict=True):
        for n, (model, e) in enumerate(runs.items()):
            ax.plot(e["box"]["time"], np.array(e["box"]["z"]) * 1e3, color=f"C{n}", label=model)
        ax.set_title(f"Case {case}: box bottom")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("z [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("our grid, the four friction models (mu = 0.66)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", default="paper")
    ap.add_argument("--cases", default="I,II,III")
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--quick", action="store_true", help="coarse, Case III only, to 0.5 s")
    a = ap.parse_args()
    if a.quick:
        a.resolution, a.cases, a.t_end = "coarse", "III", 0.5
    name = "friction_models" if a.resolution == "paper" else f"friction_models_{a.resolution}"
    models = a.models.split(",")
    out = earlier(name)
    out["stalls"] = {**out.get("stalls", {}), **stalls(models)}
    out.update({"mu": pj.from_name(CASES["II"]).box.friction, "resolution": a.resolution, "t_end": a.t_end,
                "paper_case_III_faces_at_0.4_s": PAPER[CASES["III"]]["force_normal"]})
    write(name, out)
    cases = out.setdefault("cases", {})
    for case in a.cases.split(","):
        for model in models:
            cases.setdefault(case, {})[model] = grid_case(case, model, a.resolution, a.t_end)
            write(name, out)
    chart(cases, RESULTS / f"{name}.png")


if __name__ == "__main__":
    main()
