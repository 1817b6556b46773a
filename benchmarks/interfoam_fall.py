"""interFoam's own falling box (issue #40): the box's fall computed by an independent code,
beside our grid's and our SPH's, and our grid's wave along each of the three falls.

The flume, the cells, the mesh motion and the fields are those of
`benchmarks/interfoam_plunger.py` (its docstring says why a z-only layered mesh); what
differs is who moves the box. Here OpenFOAM's `sixDoFRigidBodyDisplacement` boundary
condition on the box's points integrates the box's motion from the pressure and viscous
force on the box patch and gravity (the box's mass per metre times the mesh's one-cell
thickness), restrained to vertical translation (a `line` constraint along y and an
`orientation` constraint), with no friction against the end wall (our `none`); the layered
mesh follows the box (`uniformFollow` of the box patch's displacement in both cell zones, as
OpenFOAM's own falling-sphere tutorial does). The box's added mass is of the order of its
own mass at the slam (von Karman: rho pi L^2 / 2 ~ 16 kg/m against 13.3 kg/m for Case II)
and grows without bound in the squeeze film under it (rho L^3 / (3 gap)), so an explicit
coupling would diverge: every step iterates the body and the flow (PIMPLE outer correctors
with the mesh moved in each, the body's acceleration under-relaxed), until the change in
the box's acceleration is small (measured: the residual per step in the JSON).

The stop is the paper's rule, as our grid applies it: the box is held once the gap under it
is one cell height (dz of interFoam's mesh). interFoam cannot hold a body one-sidedly, so
the run is two stages: the free fall until the gap reaches one cell (the log's body state
is read every step and the run stopped there), then a restart from the last written time
with the box prescribed along the fall's own record to the stop and held after it. The
stop time is where the gap reaches one cell.

Recorded per case and spacing (benchmarks/results/interfoam_plunger.json, "falls"): the
box bottom z(t) and velocity w(t) at every step (thinned to 1 ms), the velocity just after
the slam (the velocity's first local minimum in magnitude after the bottom passes the still
water level, the end of the slam's deceleration), the stop time, z at 0.1 ... 0.3 s, the
gauges, the water volume; and our grid's and SPH's falls with friction `none` (paper
preset, float32) beside them, and our grid's wave along interFoam's fall (prescribed mode).

    python benchmarks/interfoam_fall.py [--cases I,II,III] [--factors 4,2] [--t-end 1.0] [--quick]
        -> results/interfoam_plunger.json ("falls"), interfoam_fall-<case>.png
    python benchmarks/interfoam_fall.py --cases III --handoff 0.1   # our grid released after the entry
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import RESULTS, earlier, save_figure, write
from _openfoam import foam, is_time, openfoam_env, openfoam_version, read_alpha, steps_of, write_dict
from interfoam_plunger import WRITE_DT, foam_mesh, gauge_eta, pair, prepare, read_outputs, records, waves, write_case

import plungerjax as pj
from plungerjax.scene import CASES

BOX_TIMES = (0.1, 0.15, 0.2, 0.25, 0.3)  # [s] where the box bottom is compared (as motion_swap.py)
FALL_WRITE_DT = 0.002  # [s] fields written during the free fall: the restart point is at most this before the stop
# The body-flow iteration of a step (PIMPLE outer correctors, the mesh moved in each, the body's
# acceleration under-relaxed by r) converges where |1 - r (1 + m_a / m)| < 1: with the squeeze
# film's added mass rho L^3 / (3 gap), 50 kg/m at 6.6 mm against the box's 13.3, r = 0.5 diverged
# there (measured, 10 x 5 mm cells); r = 0.2 holds to m_a / m = 9 (a 2.8 mm gap; the free fall
# ends at one cell, 5 mm or more), six correctors bring the slam's error (m_a / m ~ 1.2) to 3%.
ACCELERATION_RELAXATION = 0.2
OUTER_CORRECTORS = 6
MAX_SPEED = 5.0  # [m/s] a box faster than this has diverged (free fall from the start reaches ~0.8)
NAME = "interfoam_plunger"
SLAM_WINDOW = 0.05  # [s] after the box bottom reaches the still-water level: where the slam's end is read


# -- the case: interfoam_plunger's, with the box free ----------------------------------
def write_fall_case(root: Path, mesh, scene, t_end: float, max_dt: float, turbulence: str,
                    relaxation: float = ACCELERATION_RELAXATION, correctors: int = OUTER_CORRECTORS) -> None:
    """interfoam_plunger's case with the box moved by the six-degree-of-freedom boundary
    condition instead of a table: the layered mesh follows the box patch's displacement, the
    body's acceleration relaxed by `relaxation` over `correctors` outer correctors a step."""
    write_case(root, mesh, scene, [0.0, t_end], [0.0, 0.0], t_end, max_dt, turbulence, write_interval=FALL_WRITE_DT)
    follow = "type uniformFollow; patch box;"
    write_dict(root / "constant/dynamicMeshDict", "dictionary", f"""dynamicFvMesh dynamicMotionSolverFvMesh;
motionSolverLibs ("libfvMotionSolvers.so" "libsixDoFRigidBodyMotion.so");
solver displacementLayeredMotion;
displacementLayeredMotionCoeffs {{ regions {{
  low {{ interpolationScheme linear; boundaryField {{
    fzBottom {{ type fixedValue; value uniform (0 0 0); }} fzMid {{ {follow} }} }} }}
  high {{ interpolationScheme linear; boundaryField {{ fzMid {{ {follow} }} fzTop {{ {follow} }} }} }}
}} }}
""")
    thickness = mesh.dx  # the mesh is one cell thick: forces and mass per that thickness
    mass = scene.box.mass() * thickness
    inertia = mass * (mesh.L ** 2 + mesh.B ** 2) / 12.0
    com = (mesh.L / 2, mesh.zb0 + mesh.B / 2, thickness / 2)
    body = f"""type sixDoFRigidBodyDisplacement; mass {mass:.10g};
    centreOfMass ({com[0]:.10g} {com[1]:.10g} {com[2]:.10g});
    momentOfInertia ({inertia:.6g} {inertia:.6g} {inertia:.6g});
    velocity (0 0 0); rho rho; report on; accelerationRelaxation {relaxation}; accelerationDamping 1;
    constraints {{ maxIterations 500;
      vertical {{ sixDoFRigidBodyMotionConstraint line; centreOfRotation ({com[0]:.10g} {com[1]:.10g} {com[2]:.10g});
                 direction (0 1 0); }}
      fixedOrientation {{ sixDoFRigidBodyMotionConstraint orientation; }} }}
    solver {{ type Newmark; }}
    value uniform (0 0 0);"""
    write_dict(root / "0/pointDisplacement", "pointVectorField", f"""dimensions [0 1 0 0 0 0 0];
internalField uniform (0 0 0);
boundaryField {{
  walls {{ type zeroGradient; }} atmosphere {{ type zeroGradient; }} frontAndBack {{ type empty; }}
  box {{ {body} }}
}}
""")
    text = (root / "system/fvSolution").read_text()
    text = text.replace("nOuterCorrectors 1;", f"nOuterCorrectors {correctors};")
    text = text.replace("moveMeshOuterCorrectors no;", "moveMeshOuterCorrectors yes;")
    (root / "system/fvSolution").write_text(text)


def hold_box(root: Path, start: str, t_tab, D_tab) -> None:
    """The restart's box: prescribed along (t_tab, D_tab) (the fall's record to the stop,
    then held), in the pointDisplacement of the restart time."""
    table = "(\n" + "\n".join(f"({a:.10g} (0 {d:.10g} 0))" for a, d in zip(t_tab, D_tab, strict=True)) + "\n)"
    path = root / start / "pointDisplacement"
    text = path.read_text()
    i = text.index("box", text.index("boundaryField"))
    j = text.index("{", i)
    depth, k = 0, j
    while True:  # the box entry's closing brace
        depth += {"{": 1, "}": -1}.get(text[k], 0)
        if depth == 0:
            break
        k += 1
    new = f"box {{ type uniformFixedValue; uniformValue table {table}; value uniform (0 0 0); }}"
    path.write_text(text[:i] + new + text[k + 1:])


# -- running it in two stages ------------------------------------------------------------
def parse_body(line: str, state: dict) -> bool:
    """One log line into the running body state: the time, then the centre of mass and the
    linear velocity (the last print of a step is its converged state). True when a
    velocity line completed a row."""
    if line.startswith("Time = "):
        state["t"] = float(line.split()[2])
    elif "Centre of mass:" in line:
        state["y"] = float(line.split("(")[1].split()[1])
    elif "Linear velocity:" in line:
        state["w"] = float(line.split("(")[1].split()[1])
        state["rows"][state["t"]] = (state["y"], state["w"])
        return True
    return False


def run_free_fall(env, root: Path, y_stop: float) -> tuple[dict, float, float, str]:
    """interFoam with the box free until its centre of mass is at y_stop (the gap one
    cell): (the body's rows {t: (y_com, w)}, wall s, CPU s, the log)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.Popen(["interFoam", "-case", str(root)], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    state, log = {"t": 0.0, "y": None, "w": None, "rows": {}}, []
    diverged = None
    for line in p.stdout:
        log.append(line)
        if not parse_body(line.strip(), state):
            continue
        if not (abs(state["w"]) < MAX_SPEED and math.isfinite(state["y"])):
            diverged = (f"at t = {state['t']:g} s the box's velocity is {state['w']:g} m/s "
                        "(the body-flow iteration diverged)")
        if diverged or state["y"] <= y_stop:
            p.terminate()
            break
    p.wait()
    if diverged:
        raise RuntimeError(f"interFoam (free box): {diverged}:\n{''.join(log[-40:])}")
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    text = "".join(log)
    if p.returncode not in (0, -15) or not state["rows"]:
        raise RuntimeError(f"interFoam (free box) failed (exit {p.returncode}):\n{text[-3000:]}")
    return state["rows"], wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime), text


def coupling_residual(log: str) -> float:
    """The largest change of the box's velocity in a step's last outer corrector [m/s]:
    how far from converged the body-flow iteration stops."""
    worst = 0.0
    for block in log.split("\nTime = ")[1:]:
        last = [re.findall(r"Linear velocity: \(\S+ (\S+) \S+\)", it)
                for it in block.split("PIMPLE: iteration")[1:]]
        last = [float(v[-1]) for v in last if v]
        if len(last) >= 2:
            worst = max(worst, abs(last[-1] - last[-2]))
    return worst


def latest_write_before(root: Path, t: float) -> str:
    """The name of the last time folder written before t (the restart point)."""
    times = [p.name for p in root.iterdir() if is_time(p.name) and float(p.name) < t - 1e-12]
    return max(times, key=float)


def interfoam_fall(env, scene, mesh, t_end: float, max_dt: float, turbulence: str, keep: Path | None) -> dict:
    """The box free until the gap under it is one cell (mesh.dz), then held: the body's
    record (t, z of its bottom, w), the stop time, the gauges and water volume (every step),
    the costs of both stages."""
    gap_stop = mesh.dz
    with tempfile.TemporaryDirectory() as d:
        root = Path(d) if keep is None else keep
        write_fall_case(root, mesh, scene, t_end, max_dt, turbulence)
        text = (root / "system/controlDict").read_text()
        (root / "system/controlDict").write_text(text.replace("purgeWrite 0;", "purgeWrite 4;"))
        setup = prepare(env, root)
        rows, wall, cpu, log = run_free_fall(env, root, gap_stop + mesh.B / 2)
        (root / "log.interFoam.fall").write_text(log)
        residual = coupling_residual(log)
        t = np.array(sorted(rows))
        zb = np.array([rows[s][0] for s in t]) - mesh.B / 2
        w = np.array([rows[s][1] for s in t])
        reached = bool(zb[-1] <= gap_stop)
        t_stop = float(t[-1]) if reached else None
        steps = steps_of(log)
        if reached and t_stop < t_end:
            start = latest_write_before(root, t_stop)
            after = t >= float(start)
            t_tab = np.concatenate([t[after], [t_end]])
            D_tab = np.concatenate([zb[after], [zb[-1]]]) - mesh.zb0
            hold_box(root, start, t_tab, D_tab)
            text = (root / "system/controlDict").read_text()
            text = text.replace("startFrom startTime;", "startFrom latestTime;")
            text = text.replace(f"writeInterval {FALL_WRITE_DT:.10g};", f"writeInterval {WRITE_DT:.10g};")
            text = text.replace("purgeWrite 4;", "purgeWrite 0;")
            (root / "system/controlDict").write_text(text)
            for p in root.iterdir():  # the fall's writes after the restart point
                if is_time(p.name) and float(p.name) > float(start):
                    shutil.rmtree(p)
            text = (root / "system/fvSolution").read_text()  # a prescribed box needs no body-flow iteration
            text = text.replace(f"nOuterCorrectors {OUTER_CORRECTORS};", "nOuterCorrectors 1;")
            (root / "system/fvSolution").write_text(text.replace("moveMeshOuterCorrectors yes;",
                                                                 "moveMeshOuterCorrectors no;"))
            w2, c2, log2 = foam(env, root, "interFoam")
            (root / "log.interFoam.held").write_text(log2)
            wall, cpu, steps = wall + w2, cpu + c2, steps + steps_of(log2)
            keep_t = t <= t_stop
            t, zb, w = (np.concatenate([t[keep_t], [t_stop + 1e-9, t_end]]),
                        np.concatenate([zb[keep_t], [zb[-1], zb[-1]]]), np.concatenate([w[keep_t], [0.0, 0.0]]))
        out = read_outputs(root, scene, mesh, every=None)
    return {**out, "t": t, "zb": zb, "w": w, "t_stop": t_stop, "gap_stop": gap_stop, "wall_s": wall, "cpu_s": cpu,
            "setup_s": setup, "steps": steps,
            "coupling_residual_m_s": residual}


# -- what a fall is compared by ----------------------------------------------------------
def slam_velocity(t, zb, w, scene) -> dict:
    """The box's speed at the end of the slam: the smallest downward speed within SLAM_WINDOW
    after its bottom reaches the still-water level (None for a box that starts submerged),
    and the speed just before the entry."""
    t, zb, w = map(np.asarray, (t, zb, w))
    depth = scene.water.depth
    if zb[0] <= depth:
        return {"entry_s": None, "before_entry_m_s": None, "after_slam_m_s": None, "at_s": None,
                "note": "the box starts below the still-water level: no slam"}
    k = int(np.argmax(zb <= depth))
    if zb[k] > depth:
        return {"entry_s": None, "before_entry_m_s": None, "after_slam_m_s": None, "at_s": None,
                "note": "the box bottom never reaches the still-water level"}
    window = (t >= t[k]) & (t <= t[k] + SLAM_WINDOW)
    j = np.flatnonzero(window)[int(np.argmin(np.abs(w[window])))]
    return {"entry_s": float(t[k]), "before_entry_m_s": float(-w[max(k - 1, 0)]), "after_slam_m_s": float(-w[j]),
            "at_s": float(t[j])}


def fall_summary(t, zb, w, t_stop, scene) -> dict:
    """z at BOX_TIMES [mm], the slam, the stop time."""
    return {"z_mm": {f"{a:g}": float(np.interp(a, t, zb)) * 1e3 for a in BOX_TIMES},
            "slam": slam_velocity(t, zb, w, scene), "t_stop_s": t_stop}


def thinned(t, zb, w, dt=0.001) -> dict:
    grid = np.arange(0.0, float(t[-1]) + 1e-9, dt)
    return {"time": grid.round(6).tolist(), "z": np.interp(grid, t, zb).round(7).tolist(),
            "w": np.interp(grid, t, w).round(6).tolist()}


# -- ours ----------------------------------------------------------------------------------
CACHE = Path(__file__).resolve().parent / "results" / "quick" / "interfoam_fall"  # gitignored


def ours_fall(case: str, solver: str, resolution: str, t_end: float) -> dict:
    """Our model's own fall with friction `none` (float32), cached: the box record, its
    summary and the gauges' leading waves, and the results file."""
    from plungerjax.simulate import simulate

    scene = pj.from_name(CASES.get(case, case))
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution=resolution))
    out = CACHE / f"{scene.name}-{solver}-{resolution}-{t_end:g}-none"
    h5 = out / f"{scene.name}-{solver}.h5"
    if not h5.exists():
        plan = pj.plan(scene, solver, precision="float32", friction_model="none")
        t0 = time.perf_counter()
        simulate(scene, solver, plan=plan, progress=False, out=out)
        print(f"ours: {solver} {scene.name} {resolution} friction none to {t_end:g} s in "
              f"{time.perf_counter() - t0:.0f} s", flush=True)
    return read_fall(h5, scene)


def read_fall(h5: Path, scene) -> dict:
    import h5py

    with h5py.File(h5, "r") as f:
        t, z, w = (f[f"body/{k}"][()].astype(float) for k in ("time", "z", "w"))
        t_stop = float(f["body"].attrs["t_stop"])
        gt, eta = f["gauges/time"][()].astype(float), f["gauges/eta"][()].astype(float)
    t_stop = t_stop if t_stop >= 0 else None
    return {"h5": h5, "t": t, "zb": z, "w": w, "t_stop": t_stop, "summary": fall_summary(t, z, w, t_stop, scene),
            "gauges": waves(gt, eta, scene), "gauge_t": gt, "gauge_eta": eta}


def grid_along(case: str, resolution: str, key: str, t, zb, t_end: float) -> dict:
    """Our grid (friction none) along another code's fall (a time,z CSV), cached."""
    from plungerjax.simulate import simulate
    from plungerjax.trajectory import Trajectory

    scene = pj.from_name(CASES.get(case, case))
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution=resolution))
    out = CACHE / f"{scene.name}-rans-{resolution}-{t_end:g}-along-{key}"
    h5 = out / f"{scene.name}-rans.h5"
    if not h5.exists():
        out.mkdir(parents=True, exist_ok=True)
        csv = out / "trajectory.csv"
        csv.write_text("time,z\n" + "\n".join(f"{a:.6f},{b:.7f}" for a, b in zip(t, zb, strict=True)) + "\n")
        plan = pj.plan(scene, "rans", precision="float32", friction_model="none", box_motion="prescribed")
        simulate(scene, "rans", plan=plan, progress=False, out=out, trajectory=Trajectory.read(csv))
    return read_fall(h5, scene)


# -- one case ------------------------------------------------------------------------------
def foam_fall(env, case: str, factor: float, t_end: float, turbulence: str, keep: Path | None) -> dict:
    """interFoam's fall of one case at one spacing, cached as JSON: the entry for the results."""
    scene = pj.from_name(CASES.get(case, case))
    cache = CACHE / f"foam-{scene.name}-x{factor:g}-{t_end:g}-{turbulence}.json"
    if cache.exists():
        return json.loads(cache.read_text())
    paper_plan = pj.plan(scene, "rans", resolution="paper", t_end=t_end)
    mesh = foam_mesh(scene, factor, scene.box_bottom0() - paper_plan.dz * factor, paper_plan)
    print(f"interFoam's own box, {case} ({scene.name}), x{factor:g} ({mesh.dx * 1e3:g} x {mesh.dz * 1e3:g} mm), "
          f"{turbulence}, to {t_end:g} s ...", flush=True)
    r = interfoam_fall(env, scene, mesh, t_end, paper_plan.dt * factor, turbulence, keep)
    t, eta = gauge_eta(r, scene, mesh)
    w = waves(t, eta, scene)
    for g in w.values():  # a crest at the record's end is a wave still rising: no reading
        if not g["crest_time_s"] < t_end - 0.02:
            g.update(H_over_h=None, crest_time_s=None, note=f"the record ends at {t_end:g} s before the crest")
    vol = r["water"][:, 1]
    cells = len(r["cells"]["col"])
    entry = {"factor": factor, "dx": mesh.dx, "dz": mesh.dz, "cells": cells, "turbulence": turbulence, "t_end": t_end,
             "box_mass_kg_per_m": scene.box.mass(), "friction": "none (no wall friction; no-slip walls on the box)",
             "gap_at_stop_m": r["gap_stop"], **fall_summary(r["t"], r["zb"], r["w"], r["t_stop"], scene),
             "box": thinned(r["t"], r["zb"], r["w"]), "H_over_h": pair(w, scene), "gauges": w,
             "records": records(t, eta, scene), "water_volume_change": float(vol[-1] / vol[0] - 1),
             "coupling_residual_m_s": r["coupling_residual_m_s"], "outer_correctors": OUTER_CORRECTORS,
             "acceleration_relaxation": ACCELERATION_RELAXATION, "wall_s": r["wall_s"], "cpu_s": r["cpu_s"],
             "setup_s": r["setup_s"], "steps": r["steps"], "wall_per_sim_s": r["wall_s"] / t_end}
    print(f"  stop {entry['t_stop_s']} s, slam {entry['slam']}, z {entry['z_mm']}, H/h {entry['H_over_h']}, "
          f"{r['wall_s']:.0f} s wall", flush=True)
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_text(json.dumps(entry, default=float))
    return entry


def merged(before: dict, now: dict) -> dict:
    """A case's entry with this run's results over the earlier ones: spacings, our runs and the
    waves along falls that this run did not compute are kept (a `--factors 2` run adds to x4)."""
    out = {**before, **now}
    for key in ("interfoam", "our grid along"):
        out[key] = {**before.get(key, {}), **now.get(key, {})}
    return out


def ours_entry(o: dict) -> dict:
    return {**o["summary"], "box": thinned(o["t"], o["zb"], o["w"]), "gauges": o["gauges"],
            "H_over_h": [g["H_over_h"] for g in o["gauges"].values()]}


def chart(case: str, scene, foams: dict, grid: dict, sph: dict | None, along: dict, resolution: str,
          path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    falls = {**{f"interFoam {k}": (np.array(f["box"]["time"]), np.array(f["box"]["z"]), np.array(f["box"]["w"]))
                for k, f in foams.items()},
             f"our grid ({resolution})": (grid["t"], grid["zb"], grid["w"])}
    if sph is not None:
        falls[f"our SPH ({resolution})"] = (sph["t"], sph["zb"], sph["w"])
    for n, (key, (t, z, w)) in enumerate(falls.items()):
        style = "-" if key.startswith("interFoam") else ("k-" if "grid" in key else "k:")
        kw = {"color": f"C{n}"} if key.startswith("interFoam") else {}
        axes[0, 0].plot(t, z * 1e3, style, lw=1.2, label=key, **kw)
        axes[0, 1].plot(t, -w, style, lw=1.2, label=key, **kw)
    axes[0, 0].axhline(scene.water.depth * 1e3, color="0.6", lw=0.8, ls="--", label="still-water level")
    for ax, label in ((axes[0, 0], "box bottom z [mm]"), (axes[0, 1], "box speed -w [m/s]")):
        ax.set_xlim(0, 0.5)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for i, x in enumerate(scene.gauges.x):
        ax = axes[1, i]
        for n, (key, o) in enumerate(along.items()):
            ax.plot(o["gauge_t"], o["gauge_eta"][:, i] * 1e3, lw=1.2, color=f"C{n}" if "interFoam" in key else "k",
                    ls=":" if "SPH" in key else "-", label=f"our grid along {key}")
        ax.set_title(f"our grid's wave ({resolution}) at x = {x:.2f} m")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("eta [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Case {case} ({scene.name}): the box's fall, friction none: interFoam's own box, our grid's, "
                 "our SPH's; and our grid's wave along each", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="I,II,III", help="comma list of I, II, III")
    ap.add_argument("--factors", default="4,2", help="interFoam's spacings over the paper's (5 mm x 2.5 mm)")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--resolution", default="paper", help="our models' preset")
    ap.add_argument("--sph-t-end", type=float, default=0.5, help="our SPH's run (its fall only)")
    ap.add_argument("--turbulence", choices=("laminar", "kOmegaSST"), default="laminar")
    ap.add_argument("--keep", help="keep the OpenFOAM case in this folder (one case, one spacing)")
    ap.add_argument("--no-sph", action="store_true", help="leave our SPH out")
    ap.add_argument("--quick", action="store_true", help="Case II, interFoam at 4x the paper spacing, to 0.5 s, "
                    "our grid coarse, no SPH")
    ap.add_argument("--prescribed-check", action="store_true",
                    help="interFoam driven along its own recorded Case II fall with interfoam_plunger.py's settings "
                         "(one outer corrector): how much the prescribed runs' settings move the wave")
    ap.add_argument("--handoff", type=float, metavar="T",
                    help="our grid along interFoam's recorded fall (finest spacing) to T, then released: does our box "
                         "gain on interFoam's in the water after the entry? (no OpenFOAM run)")
    ap.add_argument("--entry", action="store_true",
                    help="only what brakes interFoam's box before it touches the water: Case II to 0.1 s at each "
                         "--factors, air of 1 and 0.1 kg/m^3 (the pressure and water fraction under the box)")
    a = ap.parse_args()
    if a.handoff is not None:  # our grid alone, along interFoam's recorded fall: no OpenFOAM needed
        out = earlier(NAME)
        for case in a.cases.split(","):
            scene = pj.from_name(CASES.get(case, case))
            falls = out["falls"][scene.name]["interfoam"]
            finest = min(falls, key=lambda k: float(k[1:]))
            out["falls"][scene.name][f"handoff_after_interfoam_{finest}"] = handoff(case, falls[finest], a.handoff,
                                                                                   a.resolution)
            write(NAME, out)
        return
    env = openfoam_env()
    if env is None:
        print("interFoam is not installed (Debian: apt-get install openfoam): nothing measured, nothing written")
        return
    if a.prescribed_check:
        out = earlier(NAME)
        for f in a.factors.split(","):
            scene = pj.from_name(CASES["II"])
            fall = out["falls"][scene.name]["interfoam"][f"x{float(f):g}"]
            out["falls"][scene.name].setdefault("interfoam_prescribed_along_own_fall", {})[f"x{float(f):g}"] = \
                prescribed_along_own_fall(env, scene, fall, float(f), a.t_end)
            write(NAME, out)
        return
    if a.entry:
        runs = {f"x{float(f):g}, air {rho:g} kg/m^3": entry_diagnostic(env, "II", float(f), rho)
                for f in a.factors.split(",") for rho in (1.0, 0.1)}
        out = earlier(NAME)
        out["fall_entry"] = {**out.get("fall_entry", {}), **runs}
        write(NAME, out)
        return
    if a.quick:
        a.cases, a.factors, a.t_end, a.resolution, a.no_sph = "II", "4", 0.5, "coarse", True
    version = subprocess.run(["interFoam", "-help"], env=env, capture_output=True, text=True, check=False).stdout
    name = NAME if not a.quick else "interfoam_fall_quick"  # a quick run never replaces the measured falls
    for case in a.cases.split(","):
        scene = pj.from_name(CASES.get(case, case))
        grid = ours_fall(case, "rans", a.resolution, a.t_end)
        sph = None if a.no_sph else ours_fall(case, "sph", a.resolution, a.sph_t_end)
        foams = {f"x{float(f):g}": foam_fall(env, case, float(f), a.t_end, a.turbulence,
                                              Path(a.keep) if a.keep else None) for f in a.factors.split(",")}
        finest = min(foams, key=lambda k: float(k[1:]))
        f = foams[finest]
        along = {"its own box (dynamic)": grid,
                 f"interFoam's box ({finest})": grid_along(case, a.resolution, f"interfoam-{finest}",
                                                           f["box"]["time"], f["box"]["z"], a.t_end)}
        if sph is not None:
            along["our SPH's box"] = grid_along(case, a.resolution, "sph", sph["t"], sph["zb"], a.t_end)
        entry = {"interfoam": foams, f"our grid ({a.resolution}, own box)": ours_entry(grid),
                 **({f"our SPH ({a.resolution}, own box)": ours_entry(sph)} if sph is not None else {}),
                 "our grid along": {k: {"H_over_h": [g["H_over_h"] for g in o["gauges"].values()],
                                        "gauges": o["gauges"]} for k, o in along.items()},
                 "interfoam_minus_grid_z_mm": {s: f["z_mm"][s] - grid["summary"]["z_mm"][s] for s in f["z_mm"]}}
        out = earlier(name)  # read again: another process may have written other cases meanwhile
        out.setdefault("falls", {})[scene.name] = merged(out["falls"].get(scene.name, {}), entry)
        out.update({"interfoam": openfoam_version(version), "cpu_count": os.cpu_count(),
                    "falls_note": "interFoam's box moved by sixDoFRigidBodyDisplacement (interfoam_fall.py), "
                    "held once the gap is one cell; ours with friction none, float32"})
        write(name, out)
        kept = out["falls"][scene.name]
        if sph is None and f"our SPH ({a.resolution}, own box)" in kept:  # an earlier run's SPH fall, in the chart
            box = kept[f"our SPH ({a.resolution}, own box)"]["box"]
            sph = {"t": np.array(box["time"]), "zb": np.array(box["z"]), "w": np.array(box["w"])}
        chart(case, scene, kept["interfoam"], grid, sph, along, a.resolution,
              RESULTS / f"interfoam_fall-{scene.name}.png")



def prescribed_along_own_fall(env, scene, fall: dict, factor: float, t_end: float) -> dict:
    """interfoam_plunger's prescribed run along interFoam's own fall record: H/h beside the
    dynamic run's (same cells, same motion, the prescribed runs' one outer corrector)."""
    from interfoam_plunger import foam_one

    with tempfile.TemporaryDirectory() as d:
        csv = Path(d) / "fall.csv"
        csv.write_text("time,z\n" + "\n".join(f"{t:.6f},{z:.7f}" for t, z in zip(fall["box"]["time"], fall["box"]["z"],
                                                                                 strict=True)) + "\n")
        paper_plan = pj.plan(scene, "rans", resolution="paper", t_end=t_end)
        entry, _ = foam_one(env, scene, "II", "interFoam's own fall", csv, factor, t_end, "laminar", paper_plan, None)
    return {"H_over_h_prescribed": entry["H_over_h"], "H_over_h_dynamic": fall["H_over_h"],
            "outer_correctors": {"prescribed": 1, "dynamic": OUTER_CORRECTORS}, "wall_s": entry["wall_s"]}


# -- where our grid's box gains on interFoam's: a hand-off after the entry -----------------
def handoff(case: str, fall: dict, t_handoff: float, resolution: str = "paper", t_end: float = 0.32) -> dict:
    """Our grid (friction none, float32) with the box prescribed along interFoam's recorded
    fall to t_handoff, then released (dynamic) from that state: its fall after t_handoff
    beside interFoam's. What our box gains after the hand-off is made in the water, not
    inherited from the entry (where interFoam's box is braked before it touches the water)."""
    import jax

    from plungerjax.simulate import rollout
    from plungerjax.solver import get_solver
    from plungerjax.trajectory import Trajectory

    tf, zf, wf = (np.asarray(fall["box"][k], float) for k in ("time", "z", "w"))
    scene = pj.from_name(CASES.get(case, case))
    before = pj.plan(scene, "rans", resolution=resolution, t_end=t_handoff, friction_model="none",
                     box_motion="prescribed")
    after = pj.plan(scene, "rans", resolution=resolution, t_end=t_end - t_handoff, friction_model="none")
    if before.dt != after.dt:
        raise RuntimeError(f"the two plans' steps differ ({before.dt} against {after.dt}): no hand-off")
    params = scene.params().astype(before.dtype)
    led = get_solver("rans", scene, before, trajectory=Trajectory.from_arrays(tf, zf, "interFoam's fall"))
    state, obs, _ = jax.jit(lambda q: rollout(led, q, before, checkpoint=False))(params)
    free = get_solver("rans", scene, after)
    _, obs2, (finite, _) = jax.jit(lambda q, s: rollout(free, q, after, state=s, checkpoint=False))(params, state)
    t2 = t_handoff + np.arange(after.n_outputs + 1) * after.output_dt
    z2, w2 = np.asarray(obs2.z, float), np.asarray(obs2.w, float)
    rows = {f"{x:g}": {"ours_mm": float(np.interp(x, t2, z2) * 1e3), "interfoam_mm": float(np.interp(x, tf, zf) * 1e3),
                       "ours_w": float(np.interp(x, t2, w2)), "interfoam_w": float(np.interp(x, tf, wf))}
            for x in BOX_TIMES if x >= t_handoff - 1e-9}
    return {"t_handoff_s": t_handoff, "resolution": resolution, "finite": bool(np.all(np.asarray(finite))),
            "z_at_handoff_mm": float(np.asarray(obs.z)[-1] * 1e3), "w_at_handoff": float(np.asarray(obs.w)[-1]),
            "box": rows}


# -- what slows interFoam's box before it touches the water -------------------------------
def entry_diagnostic(env, case: str, factor: float, rho_air: float, t_end: float = 0.1,
                     every: float = 0.005) -> dict:
    """interFoam's free box to just past the entry with air of density rho_air: the box's
    speed, and under its bottom (the cells of the low zone's top row with x < L) the mean
    pressure and water fraction, every `every` s; the pressure force those cells put on
    the box (mean p x L, per metre)."""
    scene = pj.from_name(CASES.get(case, case))
    paper_plan = pj.plan(scene, "rans", resolution="paper", t_end=t_end)
    mesh = foam_mesh(scene, factor, scene.box_bottom0() - paper_plan.dz * factor, paper_plan)
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        write_fall_case(root, mesh, scene, t_end, paper_plan.dt * factor, "laminar")
        props = root / "constant/transportProperties"
        props.write_text(props.read_text().replace("rho 1.0;", f"rho {rho_air:g};"))
        text = (root / "system/controlDict").read_text()
        (root / "system/controlDict").write_text(text.replace(f"writeInterval {FALL_WRITE_DT:.10g};",
                                                              f"writeInterval {every:.10g};"))
        prepare(env, root)
        rows, wall, _, _ = run_free_fall(env, root, -1.0)
        cells = mesh.cells()
        n = len(cells["col"])
        under = np.flatnonzero((cells["xc"] < mesh.L) & np.isclose(cells["yt"], mesh.zb0))
        out = {"rho_air": rho_air, "factor": factor, "time": [], "w": [], "gap_m": [], "p_under_Pa": [],
               "alpha_under": [], "force_under_N_m": [], "wall_s": wall}
        for p in sorted((q for q in root.iterdir() if is_time(q.name) and float(q.name) > 0),
                        key=lambda q: float(q.name)):
            t = float(p.name)
            y, w = rows[min(rows, key=lambda s: abs(s - t))]
            pr, al = read_alpha(p / "p", n)[under], read_alpha(p / "alpha.water", n)[under]  # any scalar field
            out["time"].append(t)
            out["w"].append(w)
            out["gap_m"].append(y - mesh.B / 2 - scene.water.depth)
            out["p_under_Pa"].append(float(pr.mean()))
            out["alpha_under"].append(float(al.mean()))
            out["force_under_N_m"].append(float(pr.mean() * mesh.L))
    return out


if __name__ == "__main__":
    main()
