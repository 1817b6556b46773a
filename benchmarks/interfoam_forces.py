"""The box's forces face by face (issue #40 item 3): interFoam's own falling box beside our grid
driven along that same fall, so that a difference in the force is a difference in how the two
codes compute the water's push on one motion, not in the motion.

interFoam: the fall of `interfoam_fall.py` (same mesh, same body coupling, the box free), with a
`forces` function object on the box patch, binned along y (`binData`, 40 bins over the box's
starting height). The bins are fixed at the start and the box moves down through them, so the
bottom face (its centres below the first bin) is always in bin 0, and so is the top once the box
has travelled more than 39/40 of its height. The front face's normal is along x: its pressure
adds nothing to the y force. So the x force is the front's; the y force is the bottom's less the
top's; and the top's is, while the top is above bin 0, the y force outside bin 0, and from the
written fields (every `--every` s) the pressure in the row of cells on the top (centres half a
cell above it) times the width. The pressure in the squashed row under the box and in the column
beside the front is kept too (the distributions along each face).

Our grid: the box prescribed along interFoam's recorded fall (thinned to TABLE_DT; friction
none, float32): the fluid force the box feels (`forces.fluid`, by virtual work, with the
hydrostatic offset from the cell centres to the faces) every output (`--output-rate`, by default
about every step), its mean over windows of WINDOW s beside interFoam's (time-weighted over its steps),
and per face (`paper.face_forces`: the cells each face crosses, no offset) at snapshots every
`--every` s, with the pressure in the row the bottom crosses.

    python benchmarks/interfoam_forces.py [--case III] [--factor 4] [--t-end 0.32] [--every 0.025]
        -> results/interfoam_forces.json, interfoam_forces-<case>.png
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import RESULTS, earlier, save_figure, write
from _openfoam import is_time, openfoam_env, read_alpha
from interfoam_fall import FALL_WRITE_DT, run_free_fall, thinned, write_fall_case
from interfoam_plunger import foam_mesh, prepare

import plungerjax as pj
from plungerjax.scene import CASES

NAME = "interfoam_forces"
N_BINS = 40
# [s] the prescribed box's table: its velocity is the table's slope, piecewise constant, so the
# added mass's reaction m_a dW/dt falls in the steps where the slope changes. With interFoam's
# fall thinned to 1 ms (interfoam_plunger.json) none of the steps ending on an output time (every
# 10 ms) holds such a change: the recorded force misses m_a dW/dt. At 0.1 ms every step of
# 0.5 ms takes its share.
TABLE_DT = 1e-4
WINDOW = 0.025  # [s] the force's means are over windows this long, from 0.1 s (the box in the water)


def forces_function(mesh) -> str:
    """The forces function object on the box patch, N_BINS bins along y over the box's start."""
    return (f'box_forces {{ type forces; libs ("libforces.so"); writeControl timeStep; writeInterval 1; log false;\n'
            f'    patches (box); rho rho; CofR ({mesh.L / 2:.6g} {mesh.zb0:.6g} 0);\n'
            f'    binData {{ nBin {N_BINS}; direction (0 1 0); cumulative no; }} }}')


def read_bins(path: Path) -> dict:
    """forceBin.dat: per step the time and, per bin, (total, pressure, viscous) vectors [N per
    cell thickness]."""
    rows = {}
    for line in path.read_text().splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        nums = [float(v) for v in re.findall(r"[-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?", line)]
        rows[nums[0]] = np.array(nums[1:]).reshape(N_BINS, 3, 3)
    t = np.array(sorted(rows))
    return {"t": t, "bins": np.stack([rows[s] for s in t])}  # (step, bin, total/pressure/viscous, xyz)


def faces_from_bins(bins: dict, thickness: float) -> dict:
    """Per metre of width: the fluid's y force (pressure + viscous), the front's pressure force
    (positive into the box), bin 0's y pressure force (the bottom's, less the top's once the
    top has reached bin 0) and the y pressure force of the other bins (minus the top's)."""
    b = bins["bins"] / thickness
    return {"t": bins["t"], "fluid": b[:, :, 0, 1].sum(axis=1), "front": -b[:, :, 1, 0].sum(axis=1),
            "bin0_y": b[:, 0, 1, 1], "others_y": b[:, 1:, 1, 1].sum(axis=1), "viscous_y": b[:, :, 2, 1].sum(axis=1)}


def cell_rows(mesh) -> dict:
    """Indices of the cells in the row under the box (squashed), the row on its top and the
    column beside its front, ordered along each face."""
    c = mesh.cells()
    pick = {"under": (c["xc"] < mesh.L) & np.isclose(c["yt"], mesh.zb0),
            "above": (c["xc"] < mesh.L) & np.isclose(c["yb"], mesh.zb0 + mesh.B),
            "beside": np.isclose(c["xc"], mesh.L + mesh.dx / 2) & (c["yb"] > mesh.zb0 - 1e-9)
            & (c["yt"] < mesh.zb0 + mesh.B + 1e-9)}
    along = {"under": c["xc"], "above": c["xc"], "beside": c["yb"]}
    return {k: np.flatnonzero(m)[np.argsort(along[k][m])] for k, m in pick.items()}, len(c["col"])


def interfoam_forces(env, case: str, factor: float, t_end: float, every: float) -> dict:
    """interFoam's free box to t_end with the binned forces, the box record and the pressure in
    the cells along the faces every `every` s."""
    scene = pj.from_name(CASES[case])
    paper_plan = pj.plan(scene, "rans", resolution="paper", t_end=t_end)
    mesh = foam_mesh(scene, factor, scene.box_bottom0() - paper_plan.dz * factor, paper_plan)
    rows_of, n = cell_rows(mesh)
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        write_fall_case(root, mesh, scene, t_end, paper_plan.dt * factor, "laminar")
        control = root / "system/controlDict"
        text = control.read_text().replace(f"writeInterval {FALL_WRITE_DT:.10g};", f"writeInterval {every:.10g};")
        control.write_text(text.replace("functions {\n", "functions {\n" + forces_function(mesh) + "\n", 1))
        prepare(env, root)
        print(f"interFoam's box, Case {case}, x{factor:g} ({mesh.dx * 1e3:g} x {mesh.dz * 1e3:g} mm), to {t_end:g} s, "
              "forces binned ...", flush=True)
        rows, wall, cpu, _ = run_free_fall(env, root, -1.0)
        bins = faces_from_bins(read_bins(root / "postProcessing/box_forces/0/forceBin.dat"), mesh.dx)
        written = sorted((q for q in root.iterdir() if is_time(q.name) and float(q.name) > 0),
                         key=lambda q: float(q.name))
        cells_p, fields = {}, {}
        for p in written:
            pressure = read_alpha(p / "p", n)  # any scalar field
            cells_p[f"{float(p.name):.4g}"] = {k: pressure[i].round(2).tolist() for k, i in rows_of.items()}
            fields[f"{float(p.name):.4g}"] = {"p": pressure, "alpha": read_alpha(p / "alpha.water", n)}
    t = np.array(sorted(rows))
    zb = np.array([rows[s][0] for s in t]) - mesh.B / 2
    w = np.array([rows[s][1] for s in t])
    return {"factor": factor, "dx": mesh.dx, "dz": mesh.dz, "B": mesh.B, "zb0": mesh.zb0, "wall_s": wall,
            "cpu_s": cpu, "t": t, "zb": zb, "w": w, "bins": bins, "cells_p": cells_p, "fields": fields,
            "mesh": mesh,
            "bottom_x": (np.arange(len(rows_of["under"])) + 0.5) * mesh.dx}


def foam_faces_at(foam: dict, s: float) -> dict:
    """interFoam's bottom, top and front pressure forces [N/m] at the written time s: the top
    from the bins while it is above bin 0, else from the cells on it; the bottom is the y force
    plus the top's."""
    b = foam["bins"]
    y = lambda k: float(np.interp(s, b["t"], b[k]))  # noqa: E731
    travel = foam["zb0"] - float(np.interp(s, foam["t"], foam["zb"]))
    top_cells = float(np.sum(foam["cells_p"][f"{s:.4g}"]["above"]) * foam["dx"])
    top = -y("others_y") if travel < foam["B"] * (N_BINS - 1) / N_BINS else top_cells
    return {"bottom": y("bin0_y") + y("others_y") + top, "top": top, "front": y("front"), "top_from_cells": top_cells,
            "bottom_from_cells": float(np.sum(foam["cells_p"][f"{s:.4g}"]["under"]) * foam["dx"]),
            "fluid": y("fluid")}


def grid_forces_along(case: str, t, zb, resolution: str, t_end: float, every: float, output_rate: float,
                      **switches) -> dict:
    """Our grid (friction none, float32) with the box prescribed along (t, zb): the fluid force
    every output, each face's force and the pressure along the bottom at snapshots."""
    from plungerjax.paper import face_forces
    from plungerjax.rans.box import BoxGrid
    from plungerjax.simulate import simulate
    from plungerjax.trajectory import Trajectory

    scene = pj.from_name(CASES[case])
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution=resolution, frames=every,
                                                  output_rate=output_rate))
    plan = pj.plan(scene, "rans", precision="float32", friction_model="none", box_motion="prescribed", **switches)
    box = thinned(t, zb, np.gradient(zb, t), dt=TABLE_DT)
    t0 = time.perf_counter()
    r = simulate(scene, "rans", plan=plan, progress=False,
                 trajectory=Trajectory.from_arrays(box["time"], box["z"], "interFoam's fall"))
    print(f"our grid ({resolution}) along interFoam's fall: {time.perf_counter() - t0:.0f} s", flush=True)
    bt, bz = np.asarray(r.body.time, float), np.asarray(r.body.z, float)
    fluid = np.asarray(r.body.forces, float)[:, 0]
    grid = BoxGrid(scene.box.length, scene.box.height, plan.nx, plan.nz, plan.dx, plan.dz, r.body.z.dtype)
    n_box = int(round(scene.box.length / plan.dx))
    faces, bottom_p = {}, {}
    for k, ts in enumerate(np.asarray(r.field_time, float)):
        if ts <= 0:
            continue
        faces[f"{ts:.4g}"] = {face: v["normal"] for face, v in face_forces(r, float(ts)).items()}
        jb, _ = grid.crossing_rows(float(np.interp(ts, bt, bz)))
        bottom_p[f"{ts:.4g}"] = np.asarray(r.fields["p"][k], float)[:n_box, int(jb)].round(2).tolist()
    return {"resolution": resolution, "dx": plan.dx, "dz": plan.dz, "t": bt, "zb": bz, "fluid": fluid,
            "faces": faces, "bottom_x": (np.arange(n_box) + 0.5) * plan.dx, "bottom_p": bottom_p, "result": r}


def sph_force_along(case: str, t, zb, resolution: str, t_end: float) -> dict:
    """Our SPH (friction none, float32) with the box prescribed along (t, zb): the total fluid
    force on the box particles every output (the SPH splits no force by face: paper.face_forces)."""
    from plungerjax.simulate import simulate
    from plungerjax.trajectory import Trajectory

    scene = pj.from_name(CASES[case])
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution=resolution))
    plan = pj.plan(scene, "sph", precision="float32", friction_model="none", box_motion="prescribed")
    box = thinned(t, zb, np.gradient(zb, t), dt=TABLE_DT)
    t0 = time.perf_counter()
    r = simulate(scene, "sph", plan=plan, progress=False,
                 trajectory=Trajectory.from_arrays(box["time"], box["z"], "interFoam's fall"))
    print(f"our SPH ({resolution}) along interFoam's fall: {time.perf_counter() - t0:.0f} s", flush=True)
    return {"resolution": resolution, "dp": plan.dp, "t": np.asarray(r.body.time, float),
            "zb": np.asarray(r.body.z, float), "fluid": np.asarray(r.body.forces, float)[:, 0]}


def window_means(t, f, t_end: float) -> dict:
    """The force f(t) [N/m] averaged over windows of WINDOW s from 0.1 s to t_end, time-weighted
    (each sample stands for the interval up to it), keyed by the window's start [s]."""
    t, f = np.asarray(t, float), np.asarray(f, float)
    span = np.diff(t, prepend=t[0])
    out = {}
    for a in np.arange(0.1, t_end - WINDOW / 2, WINDOW):
        m = (t > a) & (t <= a + WINDOW)
        if span[m].sum() > 0:
            out[f"{a:.3g}"] = round(float(np.sum(f[m] * span[m]) / span[m].sum()), 2)
    return out


def table(foam: dict, ours: dict) -> dict:
    """Both codes' forces [N/m] and box bottoms [mm] at our snapshot times."""
    times = [s for s in ours["faces"] if s in foam["cells_p"]]
    ff = {s: foam_faces_at(foam, float(s)) for s in times}
    r = lambda v: round(float(v), 2)  # noqa: E731
    return {"time_s": [float(s) for s in times],
            "interfoam": {k: [r(ff[s][k]) for s in times] for k in ff[times[0]]},
            "ours": {**{k: [r(ours["faces"][s][k]) for s in times] for k in ("bottom", "top", "front")},
                     "fluid": [r(np.interp(float(s), ours["t"], ours["fluid"])) for s in times]},
            "box_bottom_mm": {"interfoam": [r(np.interp(float(s), foam["t"], foam["zb"]) * 1e3) for s in times],
                              "ours": [r(np.interp(float(s), ours["t"], ours["zb"]) * 1e3) for s in times]}}


def chart(case: str, foam: dict, ours: dict, tab: dict, means: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    ax = axes[0]
    ax.plot(foam["bins"]["t"], foam["bins"]["fluid"], "k-", lw=1, label=f"interFoam x{foam['factor']:g}: fluid")
    ax.plot(ours["t"], ours["fluid"], "k--", lw=1, label="our grid: fluid (virtual work)")
    for n, k in enumerate(("bottom", "top", "front")):
        ax.plot(tab["time_s"], tab["interfoam"][k], "-", color=f"C{n}", lw=1, label=f"interFoam: {k}")
        ax.plot(tab["time_s"], tab["ours"][k], "o", color=f"C{n}", ms=4, label=f"our grid: {k}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("force [N/m]")
    for who, style, wm in (("interFoam", "k-", means["interfoam"]), ("our grid", "r-", means["ours"])):
        a0 = np.array([float(k) for k in wm])
        ax.hlines(list(wm.values()), a0, a0 + means["window_s"], colors=style[0], lw=3, alpha=0.5,
                  label=f"{who}: mean over {means['window_s'] * 1e3:g} ms")
    ax.set_xlim(0.05, max(tab["time_s"]))
    ax.set_ylim(-100, 300)  # our single-step force dips far below this where the bottom crosses a row
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("along one fall (interFoam's own)")
    for ax, pick in zip(axes[1:], (0.15, 0.25), strict=True):
        s = min(ours["bottom_p"], key=lambda q: abs(float(q) - pick))
        ax.plot(ours["bottom_x"], ours["bottom_p"][s], "k.-", label=f"our grid, the row the bottom crosses, t = {s} s")
        if s in foam["cells_p"]:
            ax.plot(foam["bottom_x"], foam["cells_p"][s]["under"], "C0.-",
                    label=f"interFoam, the row under it, t = {s} s")
        ax.set_xlabel("x [m] (end wall at 0, box front at L)")
        ax.set_ylabel("p [Pa]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_title("pressure along the box bottom")
    fig.suptitle(f"Case {case}: the water's force on the box, face by face, interFoam and our grid along one fall",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def check_options(ap, a) -> None:
    """Stop with argparse's error naming the option, its value and what is allowed, before
    anything runs: --t-end, --every, --output-rate, --factor here, the rest by the plan and interFoam's
    mesh (the box must sit on its cell faces)."""
    if not a.t_end > 0.1:
        ap.error(f"--t-end: {a.t_end:g} s: allowed > 0.1 s (the force's windows start at 0.1 s, the box in the water)")
    if not 0 < a.every <= a.t_end:
        ap.error(f"--every: {a.every:g} s: allowed (0, --t-end = {a.t_end:g}] s")
    if not a.output_rate > 0:
        ap.error(f"--output-rate: {a.output_rate:g} Hz: allowed > 0")
    if not a.factor > 0:
        ap.error(f"--factor: {a.factor:g}: allowed > 0 (interFoam's spacing over the paper's)")
    scene = pj.from_name(CASES[a.case])
    try:
        run = dataclasses.replace(scene.run, t_end=a.t_end, resolution=a.resolution, frames=a.every,
                                  output_rate=a.output_rate)
        pj.plan(scene.replace(run=run), "rans")
        paper_plan = pj.plan(scene, "rans", resolution="paper", t_end=a.t_end)
        foam_mesh(scene, a.factor, scene.box_bottom0() - paper_plan.dz * a.factor, paper_plan).cells()
    except (pj.errors.SceneError, ValueError) as e:
        ap.error(str(e))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="III", choices=sorted(CASES))
    ap.add_argument("--factor", type=float, default=4.0, help="interFoam's spacing over the paper's (5 mm x 2.5 mm)")
    ap.add_argument("--t-end", type=float, default=0.32)
    ap.add_argument("--every", type=float, default=0.025, help="[s] between the per-face snapshots")
    ap.add_argument("--resolution", default="paper", help="our grid's preset")
    ap.add_argument("--output-rate", type=float, default=2000.0, help="[Hz] our box's record (2000: about every step)")
    a = ap.parse_args()
    check_options(ap, a)
    env = openfoam_env()
    if env is None:
        print("interFoam is not installed (Debian: apt-get install openfoam): nothing measured, nothing written")
        return
    foam = interfoam_forces(env, a.case, a.factor, a.t_end, a.every)
    ours = grid_forces_along(a.case, foam["t"], foam["zb"], a.resolution, a.t_end, a.every, a.output_rate)
    tab = table(foam, ours)
    means = {"window_s": WINDOW, "interfoam": window_means(foam["bins"]["t"], foam["bins"]["fluid"], a.t_end),
             "ours": window_means(ours["t"], ours["fluid"], a.t_end)}
    entry = {"interfoam_wall_s": foam["wall_s"], "interfoam_cells_mm": [foam["dx"] * 1e3, foam["dz"] * 1e3],
             "ours_cells_mm": [ours["dx"] * 1e3, ours["dz"] * 1e3], "ours_output_rate_hz": a.output_rate,
             "fluid_force_window_means_N_per_m": means, **tab,
             "bottom_pressure_Pa": {"interfoam_row_under": {s: v["under"] for s, v in foam["cells_p"].items()},
                                    "ours_row_crossed": ours["bottom_p"],
                                    "x_interfoam": foam["bottom_x"].round(5).tolist(),
                                    "x_ours": ours["bottom_x"].round(5).tolist()}}
    out = earlier(NAME)
    out.update({"note": __doc__.split("\n\n")[0].replace("\n", " ")})
    out.setdefault("runs", {})[f"{CASES[a.case]} interFoam x{a.factor:g}, ours {a.resolution}"] = entry
    write(NAME, out)
    chart(a.case, foam, ours, tab, means, RESULTS / f"interfoam_forces-{CASES[a.case]}.png")


if __name__ == "__main__":
    main()
