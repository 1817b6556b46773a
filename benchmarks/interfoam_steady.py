"""The water's force on a box driven along a simple motion (issue #40 item 3): interFoam, our grid
and our SPH along one prescribed motion, so that a difference in the force is a difference in
how the codes compute the water's push, with no slam of a free box and no coupling in it.

Three motions, friction none; the steady ones start impulsively at t = 0:

- `submerged`: Case I's box (its bottom 3 cm under the surface, its top in the air) at
  0.37 m/s for 0.1 s: the squeeze flow under the box and the flow round its front corner,
  with the front face under water all along (no cavity);
- `entering`: Case III's box from 3 cm above the surface at 0.55 m/s for 0.3 s: the box
  enters the water (at 0.055 s) and the water it pushes aside separates at the front corner,
  leaving the front face dry behind it (the cavity of the dynamic cases);
- `touching`: Case III's box from its bottom on the still surface at 0.55 m/s for 0.24 s: the
  entering motion less the air gap, so that the air cushion of a two-phase code (interFoam's air
  decelerates the water under a box 0-10 mm above it: 200 N/m at 0.03-0.04 s in `entering`) has
  no part in it;
- `accelerating`: Case I's box from rest at a constant 4 m/s^2 downward for 0.1 s (0.4 m/s,
  20 mm at the end): the added mass's share, m_a dW/dt, beside the squeeze flow's.

interFoam (two-phase, laminar, the mesh of `interfoam_plunger.py` moved by a table of the
motion) with a `forces` function object on the box patch (`interfoam_forces.py`), at
`--factors` times the paper's spacing; our grid (`--resolutions`, float64, every step
recorded) with the box prescribed along the same table, and with `--sph` our SPH (paper, dp 4 mm,
float32, every 0.2 ms). Per code the fluid force's means over windows (10 ms for Case I's box,
20 ms for Case III's; `entering` from 0.08 s, past the entry). The SPH's force carries the
weakly compressible tank's acoustic oscillation (along interFoam's Case III fall: 10-30 Hz, +-20
N/m; in `accelerating` +-150 N/m), which windows this short do not average out. The pressure
in the row under the box and in the column beside its front is kept every FIELD_DT (both grids).

    python benchmarks/interfoam_steady.py [--motions submerged,entering] [--factors 2,1]
        [--resolutions coarse,paper] [--sph] [--no-interfoam] [--label TEXT] [--dt-scale 1] [--quick]
        -> results/interfoam_steady.json, interfoam_steady.png
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
from _common import RESULTS, comma_list, earlier, save_figure, write
from _openfoam import foam, is_time, openfoam_env, read_alpha
from interfoam_forces import faces_from_bins, forces_function, read_bins
from interfoam_plunger import foam_mesh, prepare, write_case

import plungerjax as pj

NAME = "interfoam_steady"
class Motion(NamedTuple):
    scene: str
    speed: float  # [m/s, down; 0: accelerating at ACCELERATION]
    t_end: float  # [s]
    window: float  # [s] of the force's means
    start: float  # [s] the first window's
    box_start: float | None  # [m] the box bottom's start above the still water; None: the scene's


MOTIONS = {"submerged": Motion("L10H10M3", 0.37, 0.1, 0.01, 0.01, None),
           "accelerating": Motion("L10H10M3", 0.0, 0.1, 0.01, 0.01, None),
           "entering": Motion("L10H18P3", 0.55, 0.3, 0.02, 0.08, None),
           "touching": Motion("L10H18P3", 0.55, 0.24, 0.02, 0.02, 0.0)}
ACCELERATION = 4.0  # [m/s^2, down] of `accelerating`
# [s] the motion's table: a prescribed box's velocity is the table's slope, piecewise constant,
# so an acceleration is resolved only as finely as the table (interfoam_forces.TABLE_DT)
TABLE_DT = 1e-4
SPH_OUTPUT_RATE = 5000.0  # [Hz]
FIELD_DT = 0.05  # [s] the pressure along the bottom and beside the front is kept at these multiples
FRONT_Z = np.arange(0.06, 0.2501, 0.01)  # [m] heights of the pressure kept in the column beside the front


def motion_table(name: str):
    """(scene, t, z of the bottom) of a motion from the scene's start: constant speed, or
    constant acceleration from rest."""
    m = MOTIONS[name]
    scene = pj.from_name(m.scene)
    if m.box_start is not None:
        scene = scene.replace(box=dataclasses.replace(scene.box, start=m.box_start))
    t = np.arange(0.0, m.t_end + 0.01 + TABLE_DT / 2, TABLE_DT)
    travel = m.speed * t if m.speed > 0 else 0.5 * ACCELERATION * t**2
    return scene, t, scene.box_bottom0() - travel


def foam_force(env, name: str, factor: float) -> dict:
    """interFoam along the motion: the fluid force on the box every step [N/m]."""
    case, t_end = MOTIONS[name].scene, MOTIONS[name].t_end
    scene, t_tab, z_tab = motion_table(name)
    paper = pj.plan(scene, "rans", resolution="paper", t_end=t_end)
    mesh = foam_mesh(scene, factor, scene.box_bottom0() - z_tab[-1], paper)
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        write_case(root, mesh, scene, t_tab, z_tab - scene.box_bottom0(), t_end, paper.dt * factor, "laminar",
                   write_interval=FIELD_DT)
        control = root / "system/controlDict"
        text = control.read_text()
        control.write_text(text.replace("functions {\n", "functions {\n" + forces_function(mesh) + "\n", 1))
        prepare(env, root)
        print(f"interFoam, {name} ({case}), x{factor:g} ({mesh.dx * 1e3:g} x {mesh.dz * 1e3:g} mm), "
              f"to {t_end:g} s ...", flush=True)
        wall, cpu, _ = foam(env, root, "interFoam")
        bins = faces_from_bins(read_bins(root / "postProcessing/box_forces/0/forceBin.dat"), mesh.dx)
        c, profiles = mesh.cells(), {}
        for q in sorted(q for q in root.iterdir() if is_time(q.name) and float(q.name) > 0):
            tq = float(q.name)
            Z = float(np.interp(tq, t_tab, z_tab))
            _, yb, yt = mesh.geometry(c, Z - scene.box_bottom0())
            profiles[f"{tq:.3g}"] = foam_profiles(c, yb, yt, read_alpha(q / "p", len(c["col"])), Z, mesh)
    return {"t": bins["t"], "fluid": bins["fluid"], "wall_s": wall, "cpu_s": cpu,
            "cells_mm": [mesh.dx * 1e3, mesh.dz * 1e3], "profiles": profiles}


def foam_profiles(c, yb, yt, p, Z, mesh) -> dict:
    """interFoam's pressure [Pa] in the row under the box bottom (at Z, x < L) and, at FRONT_Z,
    in the column beside the front (interpolated between its cell centres)."""
    under = np.isclose(yt, Z, atol=1e-6) & (c["xc"] < mesh.L)
    order = np.flatnonzero(under)[np.argsort(c["xc"][under])]
    col = np.isclose(c["xc"], mesh.L + mesh.dx / 2, atol=1e-6)
    ic = np.flatnonzero(col)[np.argsort(yb[col])]
    front = np.interp(FRONT_Z, 0.5 * (yb[ic] + yt[ic]), p[ic])
    return {"x_under_m": np.round(c["xc"][order], 5).tolist(), "under": np.round(p[order], 1).tolist(),
            "front": np.round(front, 1).tolist()}


def grid_profiles(r, plan, Z: float, k: int, L: float) -> dict:
    """Our grid's pressure [Pa] in the first open row under the bottom (x < L) and, at FRONT_Z,
    in the column beside the front, from frame k of the result r."""
    p = np.asarray(r.fields["p"][k], float)
    j = int(np.ceil(Z / plan.dz - 1e-6)) - 1
    n = int(round(L / plan.dx))
    zc = (np.arange(p.shape[1]) + 0.5) * plan.dz
    return {"x_under_m": np.round((np.arange(n) + 0.5) * plan.dx, 5).tolist(), "under": np.round(p[:n, j], 1).tolist(),
            "front": np.round(np.interp(FRONT_Z, zc, p[n]), 1).tolist()}


def ours_force(name: str, solver: str, resolution: str, dt_scale: float = 1.0) -> dict:
    """Our grid (float64, every step) or SPH (float32, SPH_OUTPUT_RATE) along the motion."""
    from plungerjax.simulate import simulate
    from plungerjax.trajectory import Trajectory

    t_end = MOTIONS[name].t_end
    scene, t_tab, z_tab = motion_table(name)
    grid = solver == "rans"
    planned = pj.plan(scene, solver, resolution=resolution, t_end=t_end, dt_scale=dt_scale)
    rate = 1.0 / planned.dt if grid else SPH_OUTPUT_RATE
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution=resolution, output_rate=rate,
                                                  frames=FIELD_DT if grid else None))
    plan = pj.plan(scene, solver, precision="float64" if grid else "float32", friction_model="none",
                   box_motion="prescribed", dt_scale=dt_scale)
    t0 = time.perf_counter()
    r = simulate(scene, solver, plan=plan, progress=False, trajectory=Trajectory.from_arrays(t_tab, z_tab, name))
    wall = time.perf_counter() - t0
    print(f"our {solver} ({resolution}), {name}: {wall:.0f} s", flush=True)
    profiles = {}
    for k, tk in enumerate(np.asarray(r.field_time, float) if grid else []):
        if tk > 0:
            profiles[f"{tk:.3g}"] = grid_profiles(r, plan, float(np.interp(tk, t_tab, z_tab)), k, scene.box.length)
    return {"t": np.asarray(r.body.time, float), "fluid": np.asarray(r.body.forces, float)[:, 0], "wall_s": wall,
            "profiles": profiles}


def window_means(name: str, t, f) -> dict:
    """The force's plain means over the motion's windows (the records are at even steps),
    keyed by the window's start [s]."""
    _, _, t_end, window, start, _ = MOTIONS[name]
    t, f = np.asarray(t, float), np.asarray(f, float)
    out = {}
    for a in np.arange(start, t_end - window / 2, window):
        m = (t > a + 1e-9) & (t <= a + window + 1e-9)
        if m.any():
            out[f"{a:.3g}"] = round(float(f[m].mean()), 2)
    return out


def ratios(ours: dict, ref: dict) -> dict:
    return {k: round(v / ref[k], 4) for k, v in ours.items() if k in ref and ref[k] != 0}


def chart(entries: dict, records: dict, path: Path) -> None:
    """Per motion: the force (this run's records, faint) and its window means (bars), and
    below, each code's window means over the reference's (interFoam at its finest), in %."""
    import matplotlib.pyplot as plt

    n = len(entries)
    fig, axes = plt.subplots(2, n, figsize=(5.5 * n, 7.5), squeeze=False, sharex="col")
    for k, (name, e) in enumerate(entries.items()):
        _, _, t_end, window, start, _ = MOTIONS[name]
        ax, ax_r = axes[0, k], axes[1, k]
        ref = e["window_means_N_per_m"][e["reference"]]
        for c, (who, wm) in enumerate(e["window_means_N_per_m"].items()):
            if who in records.get(name, {}):
                t, f = records[name][who]
                ax.plot(t, f, "-", color=f"C{c}", lw=0.6, alpha=0.35)
            a0 = np.array([float(q) for q in wm])
            ax.hlines(list(wm.values()), a0, a0 + window, colors=f"C{c}", lw=2.5, label=who)
            ratio = [100 * (wm[q] / ref[q] - 1) for q in wm if q in ref]
            ax_r.plot(a0 + window / 2, ratio, "o-", color=f"C{c}", ms=3, lw=1, label=who)
        ax.set_xlim(start - window, t_end)
        ax.set_ylim(0, 1.4 * max(max(v.values()) for v in e["window_means_N_per_m"].values()))
        ax.set_ylabel("fluid force on the box [N/m]")
        how = f"at {e['speed_m_s']:g} m/s" if e["speed_m_s"] else f"from rest at {ACCELERATION:g} m/s^2"
        ax.set_title(f"{name}: {e['scene']} {how} (bars: {window * 1e3:g} ms means)", fontsize=9)
        ax.legend(fontsize=7)
        ax_r.axhline(0, color="k", lw=0.5)
        ax_r.set_ylim(-15, 15)
        ax_r.set_xlabel("t [s]")
        ax_r.set_ylabel(f"window mean over {e['reference']}'s - 1 [%]")
        for a in (ax, ax_r):
            a.grid(alpha=0.3)
    fig.suptitle("The water's force on a box driven along one prescribed motion: interFoam and our models", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", default=",".join(MOTIONS), help=f"comma list of {', '.join(MOTIONS)}")
    ap.add_argument("--factors", default="2,1", help="interFoam's spacings over the paper's (5 mm x 2.5 mm)")
    ap.add_argument("--resolutions", default="coarse,paper", help="our grid's presets")
    ap.add_argument("--sph", action="store_true", help="add our SPH (its force swings with the tank's acoustics)")
    ap.add_argument("--no-interfoam", action="store_true", help="our runs only, beside interFoam's recorded ones")
    ap.add_argument("--label", default="", help="added to our runs' names (e.g. the code they measure)")
    ap.add_argument("--dt-scale", type=float, default=1.0,
                    help="our grid's step over the planned one (the fine grid's impulsive start needs 0.7)")
    ap.add_argument("--quick", action="store_true", help="submerged only, interFoam x2, our grid coarse, no SPH")
    a = ap.parse_args()
    if a.quick:
        a.motions, a.factors, a.resolutions, a.sph = "submerged", "2", "coarse", False
    motions = comma_list(ap, "--motions", a.motions, MOTIONS)
    if not 0 < a.dt_scale <= 1:
        ap.error(f"--dt-scale: {a.dt_scale:g}: allowed (0, 1]")
    resolutions = comma_list(ap, "--resolutions", a.resolutions, ("coarse", "paper", "fine"))
    try:
        factors = [float(v) for v in a.factors.split(",")]
    except ValueError:
        ap.error(f"--factors: {a.factors!r}: allowed a comma list of numbers > 0")
    if not all(f > 0 for f in factors):
        ap.error(f"--factors: {a.factors}: allowed numbers > 0")
    for name in motions:  # the box must sit on interFoam's cell faces: say so before anything runs
        scene, _, z_tab = motion_table(name)
        paper = pj.plan(scene, "rans", resolution="paper", t_end=MOTIONS[name].t_end)
        for f in factors:
            try:
                foam_mesh(scene, f, scene.box_bottom0() - z_tab[-1], paper).cells()
            except ValueError as e:
                ap.error(f"--factors: {f:g}: {e}")
    env = openfoam_env()
    if env is None and not a.no_interfoam:
        print("interFoam is not installed (Debian: apt-get install openfoam): nothing measured, nothing written")
        return
    out = earlier(NAME)
    out.update({"note": __doc__.split("\n\n")[0].replace("\n", " ")})
    entries, records = out.setdefault("motions", {}), {}
    for name in motions if a.no_interfoam else []:
        if f"interFoam x{min(factors):g}" not in entries.get(name, {}).get("window_means_N_per_m", {}):
            ap.error(f"--no-interfoam: no interFoam x{min(factors):g} run of {name} in {NAME}.json: run it first")
    for name in motions:
        case, speed, t_end, window = MOTIONS[name][:4]
        runs, label = {}, f", {a.label}" if a.label else ""
        for f in [] if a.no_interfoam else sorted(factors, reverse=True):
            runs[f"interFoam x{f:g}"] = foam_force(env, name, f)
        for res in resolutions:
            scaled = f", dt x {a.dt_scale:g}" if a.dt_scale != 1 else ""
            runs[f"our grid ({res}{label}{scaled})"] = ours_force(name, "rans", res, a.dt_scale)
        if a.sph:
            runs[f"our SPH (paper{label})"] = ours_force(name, "sph", "paper")
        means = {who: window_means(name, r["t"], r["fluid"]) for who, r in runs.items()}
        finest = f"interFoam x{min(factors):g}"
        entry = entries.setdefault(name, {})
        entry.update({"scene": case, "speed_m_s": speed, "t_end_s": t_end, "window_s": window,
                      "box_start_m": motion_table(name)[0].box.start,
                      **({} if speed else {"acceleration_m_s2": ACCELERATION}), "reference": finest})
        cells = {k: r["cells_mm"] for k, r in runs.items() if "cells_mm" in r}
        entry.setdefault("interfoam_cells_mm", {}).update(cells)
        entry.setdefault("wall_s", {}).update({k: round(r["wall_s"], 1) for k, r in runs.items()})
        entry.setdefault("window_means_N_per_m", {}).update(means)
        entry["front_column_z_m"] = np.round(FRONT_Z, 3).tolist()
        entry.setdefault("pressure_Pa", {}).update({k: r["profiles"] for k, r in runs.items() if r.get("profiles")})
        entry["over_reference"] = {who: ratios(m, entry["window_means_N_per_m"][finest])
                                   for who, m in entry["window_means_N_per_m"].items() if who != finest}
        records[name] = {who: (r["t"], r["fluid"]) for who, r in runs.items()}
        for who, m in means.items():
            print(f"  {name} {who:22s} " + " ".join(f"{v:7.1f}" for v in m.values()), flush=True)
        write(NAME, out)
    chart({k: entries[k] for k in MOTIONS if k in entries}, records, RESULTS / f"{NAME}.png")


if __name__ == "__main__":
    main()
