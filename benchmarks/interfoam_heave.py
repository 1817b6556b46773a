"""The small heave of a floating box computed by interFoam (issue #33, an independent reference):
the 600 kg/m^3 box of `tests/test_floating.py: small_heave` (h = 0.12 m, released at rest 5 mm
above its Archimedes draft, against the end wall, friction none) moved by interFoam's
six-degree-of-freedom body restrained to vertical translation (`interfoam_fall.write_fall_case`),
beside our grid's own heave of the same box (coarse and paper, float64).

A light body is where a partitioned body-flow coupling diverges (the added mass exceeds the
box's own): interFoam's iteration converges where |1 - r (1 + m_a / m)| < 1 for the body's
acceleration relaxation r, so this runs r = `--relaxation` (0.1) with `--correctors` (15)
outer correctors, the mesh moved in each (at r = 0.2 and 6 it diverged at 0.17 s).

Reported per code: the first minimum and maximum of the bottom's height (values and times),
the crossings of the draft and the first full period (up-crossing to up-crossing), the
half-cycle amplitudes. interFoam's far end is a wall 0.76 m from the end wall (our grid's
radiation outlet there): the water the box displaces stays in the tank and raises its level by up
to 0.76 mm once it has spread (~0.7 s at sqrt(g h)), and the radiated wave comes back after about
1.4 s (interFoam's box at 62.7 mm at 1.6 s against a draft of 60), so only the first half-cycle
compares cleanly there; the maximum after it is lifted by part of that level, and interFoam's
"first period" is not the heave's. `--tank` lengthens interFoam's tank (1.6 m: the reflection is
back after ~2.9 s, and the displaced water spreads over more length); the period is then also
read from minimum to minimum (`minima_s`, `min_to_min_s`), which a shift of the mean level does
not move.

    python benchmarks/interfoam_heave.py [--factor 2] [--t-end 1.6] [--tank 0.76] [--relaxation 0.1]
        [--correctors 15] [--quick]      -> results/interfoam_heave.json, interfoam_heave.png
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from _common import RESULTS, earlier, save_figure, write
from _openfoam import openfoam_env
from interfoam_fall import run_free_fall, write_fall_case
from interfoam_plunger import foam_mesh, prepare

import plungerjax as pj
from plungerjax.heave import archimedes_bottom, floating_scene, heave_cycles
from plungerjax.simulate import run
from plungerjax.solver import get_solver

jax.config.update("jax_enable_x64", True)
NAME = "interfoam_heave"
DENSITY, DEPTH, RELEASE = 600.0, 0.12, 0.005  # [kg/m^3], [m], [m above the draft]


def heave_scene(t_end: float, resolution: str):
    z_a = archimedes_bottom(DENSITY, DEPTH)
    return floating_scene(DENSITY, z_a - DEPTH + RELEASE, DEPTH, gauge=0.2, flume_height=0.25, t_end=t_end,
                          resolution=resolution), z_a


def minima(t, z) -> list[float]:
    """The times of the record's local minima below its start [s], each refined by the parabola
    through its three samples."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    i = np.flatnonzero((z[1:-1] < z[:-2]) & (z[1:-1] <= z[2:]) & (z[1:-1] < z[0])) + 1
    out = []
    for k in i:
        den = z[k - 1] - 2 * z[k] + z[k + 1]
        shift = 0.5 * (z[k - 1] - z[k + 1]) / den if den > 0 else 0.0
        out.append(float(t[k] + shift * (t[k + 1] - t[k])))
    return out


def summary(t, z, z_a) -> dict:
    """The first minimum and the maximum after it, the draft's crossings, the first period
    (up-crossing to up-crossing of the draft) and the minima's times and spacing."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    c = heave_cycles(t, z, z_a)
    m = minima(t, z)
    i1 = int(np.argmin(np.where(t < 0.7, z, np.inf)))
    after = (t > t[i1]) & (t < t[i1] + 0.6)
    i2 = int(np.flatnonzero(after)[np.argmax(z[after])]) if after.any() else i1
    return {"first_min_mm": round(float(z[i1]) * 1e3, 3), "first_min_s": round(float(t[i1]), 4),
            "next_max_mm": round(float(z[i2]) * 1e3, 3), "next_max_s": round(float(t[i2]), 4),
            "crossings_s": np.round(c["crossings"], 4).tolist(),
            "first_period_s": round(float(c["periods"][0]), 4) if len(c["periods"]) else None,
            "half_cycle_amplitudes_mm": np.round(c["amplitudes"][:4] * 1e3, 3).tolist(),
            "minima_s": np.round(m, 4).tolist(),
            "min_to_min_s": round(m[1] - m[0], 4) if len(m) > 1 else None}


def record(t, z) -> dict:
    """The bottom's height [mm] every 5 ms (interpolated: interFoam's steps vary)."""
    grid = np.arange(0.0, float(t[-1]) + 1e-9, 0.005)
    return {"t": np.round(grid, 4).tolist(), "z_mm": np.round(np.interp(grid, t, z) * 1e3, 4).tolist()}


def foam_heave(env, factor: float, t_end: float, relaxation: float, correctors: int, tank: float | None) -> dict:
    scene, z_a = heave_scene(t_end, "paper")
    paper = pj.plan(scene, "rans", resolution="paper", t_end=t_end)
    mesh = foam_mesh(scene, factor, 2 * RELEASE, paper)
    if tank is not None:  # a closed tank of that length (whole cells: Mesh.n checks)
        mesh = dataclasses.replace(mesh, length=tank)
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        write_fall_case(root, mesh, scene, t_end, paper.dt * factor, "laminar", relaxation, correctors)
        prepare(env, root)
        print(f"interFoam's heave, x{factor:g} ({mesh.dx * 1e3:g} x {mesh.dz * 1e3:g} mm), tank {mesh.length:g} m, "
              f"r = {relaxation:g}, "
              f"{correctors} correctors, to {t_end:g} s ...", flush=True)
        rows, wall, cpu, _ = run_free_fall(env, root, -1.0)
    t = np.array(sorted(rows))
    z = np.array([rows[s][0] for s in t]) - mesh.B / 2
    return {"t": t, "z": z, "wall_s": wall, "cpu_s": cpu, "cells_mm": [mesh.dx * 1e3, mesh.dz * 1e3], "z_a": z_a,
            "tank_m": mesh.length}


def grid_heave(resolution: str, t_end: float) -> dict:
    scene, z_a = heave_scene(t_end, resolution)
    plan = pj.plan(scene, "rans", friction_model="none")
    solver = get_solver("rans", scene, plan)
    t0 = time.perf_counter()
    _, obs, _ = run(solver, scene.params().astype(jnp.float64), plan, progress=False)
    print(f"our grid ({resolution}): {time.perf_counter() - t0:.0f} s", flush=True)
    return {"t": np.arange(obs.z.size) * plan.output_dt, "z": np.asarray(obs.z), "z_a": z_a}


def chart(runs: dict, z_a: float, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for who, r in runs.items():
        ax.plot(r["t"], np.asarray(r["z"]) * 1e3, lw=1, label=who)
    ax.axhline(z_a * 1e3, color="k", lw=0.5, ls=":", label="Archimedes draft")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("box bottom [mm]")
    ax.set_title(f"The small heave of a {DENSITY:g} kg/m^3 box released {RELEASE * 1e3:g} mm above its draft",
                 fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factor", type=float, default=2.0, help="interFoam's spacing over the paper's (5 mm x 2.5 mm)")
    ap.add_argument("--t-end", type=float, default=1.6)
    ap.add_argument("--tank", type=float, help="interFoam's tank length [m] (default: our grid's domain, 0.76 m)")
    ap.add_argument("--relaxation", type=float, default=0.1, help="interFoam's body acceleration relaxation")
    ap.add_argument("--correctors", type=int, default=15, help="interFoam's outer correctors per step")
    ap.add_argument("--resolutions", default="coarse,paper", help="our grid's presets")
    ap.add_argument("--label", default="", help="added to our runs' names (e.g. the code they measure)")
    ap.add_argument("--quick", action="store_true", help="to 0.9 s (the first minimum and maximum), our grid coarse")
    a = ap.parse_args()
    if a.quick:
        a.t_end, a.resolutions = 0.9, "coarse"
    if not 0.5 < a.t_end <= 5:
        ap.error(f"--t-end: {a.t_end:g} s: allowed (0.5, 5] s (the first cycle lasts ~0.8 s)")
    if not 0 < a.relaxation <= 1:
        ap.error(f"--relaxation: {a.relaxation:g}: allowed (0, 1]")
    if a.tank is not None and not 0.76 <= a.tank <= 5:
        ap.error(f"--tank: {a.tank:g} m: allowed [0.76, 5] m (whole cells of interFoam's dx)")
    if a.correctors < 1:
        ap.error(f"--correctors: {a.correctors}: allowed >= 1")
    if a.factor not in (0.5, 1.0, 2.0):
        ap.error(f"--factor: {a.factor:g}: allowed 0.5, 1, 2 (the box's bottom must sit on interFoam's cell faces)")
    resolutions = [r for r in a.resolutions.split(",") if r]
    for r in resolutions:
        if r not in ("coarse", "paper", "fine"):
            ap.error(f"--resolutions: {r!r}: allowed coarse, paper, fine")
    env = openfoam_env()
    if env is None:
        print("interFoam is not installed (Debian: apt-get install openfoam): nothing measured, nothing written")
        return
    foam = f"interFoam x{a.factor:g}" + (f", tank {a.tank:g} m" if a.tank else "")
    runs = {foam: foam_heave(env, a.factor, a.t_end, a.relaxation, a.correctors, a.tank)}
    label = f", {a.label}" if a.label else ""
    for r in resolutions:
        runs[f"our grid ({r}{label})"] = grid_heave(r, a.t_end)
    z_a = runs[foam]["z_a"]
    out = earlier(NAME)
    out.update({"note": __doc__.split("\n\n")[0].replace("\n", " "), "density_kg_m3": DENSITY, "depth_m": DEPTH,
                "release_m": RELEASE, "draft_bottom_mm": z_a * 1e3})
    res = out.setdefault("runs", {})
    for r in res.values():  # earlier runs recorded before the minima were read: read them from their records
        if "minima_s" not in r and "record_every_5_ms" in r:
            m = minima(r["record_every_5_ms"]["t"], r["record_every_5_ms"]["z_mm"])
            r.update(minima_s=np.round(m, 4).tolist(), min_to_min_s=round(m[1] - m[0], 4) if len(m) > 1 else None)
    for who, r in runs.items():
        res[who] = {**summary(r["t"], r["z"], z_a),
                    **({"cells_mm": r["cells_mm"], "tank_m": r["tank_m"], "wall_s": round(r["wall_s"], 1),
                        "relaxation": a.relaxation, "correctors": a.correctors} if "cells_mm" in r else {}),
                    "record_every_5_ms": record(r["t"], r["z"])}
        print(f"  {who}: {res[who]['first_min_mm']} mm at {res[who]['first_min_s']} s, {res[who]['next_max_mm']} mm "
              f"at {res[who]['next_max_s']} s, first period {res[who]['first_period_s']} s", flush=True)
    write(NAME, out)
    chart(runs, z_a, RESULTS / f"{NAME}.png")


if __name__ == "__main__":
    main()
