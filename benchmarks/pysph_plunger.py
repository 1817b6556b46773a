"""An independent SPH code on the plunger (issue #32, item 2): PySPH's WCSPH with the box
prescribed along our models' box trajectories, beside our SPH and our grid along the same
trajectories; and PySPH's loss of a solitary wave beside ours.

Which PySPH scheme, and why: `WCSPHScheme`, set up as PySPH's own 2D dam break example sets
it (benchmarks/pysph_plunger_case.py says what that is), with its standard solid walls, the
"dynamic" boundary particles (density from continuity, pressure from the equation of state;
three layers, to fill the kernel's support). It is the paper's kind of method (weakly
compressible, Tait gamma = 7, continuity density, Monaghan's artificial viscosity with the
paper's alpha = 0.07 and beta = 0, as ours), so a difference from ours is one of
implementation and wall treatment (ours: repellent lines, docs/physics.md "Repellent walls and box"), kernel (Wendland
quintic there, Johnson-Stryk-Beissel here), XSPH (there) and integrator (EPEC there), not
of formulation. EDAC and TVF change the pressure equation or add a background pressure
(TVF is meant for internal flows) and would not answer "is our SPH's wave WCSPH's". Same
spacing (dp = 4 mm), h = 1.3 dp, c0 and domain (length and height) as our SPH's plan for
the same t_end: the far wall as far as ours, so that its reflection misses the 0.85 m gauge.

The box: a filled block of solid particles, L x 0.10 m, flush against the end wall, moved
after every integrator stage to z(t) of the trajectory table (linear in between), with the
table's slope as its velocity (plungerjax.trajectory's rule). The water starts as ours does
(plungerjax.sph.particles.water_lattice: the lattice at rest, hydrostatic density, mass
rho dp^2); the walls and the box are this file's (solid-particle layers, hydrostatic density
below the SWL). Gauges are read as ours reads its SPH (the Wendland column integral of
particle volume, same h), every 0.01 s; leading wave as `_common.leading_waves`.

Trajectories: `grid` (our grid's dynamic box, `plungerjax run --solver rans`) and `sph` (our
SPH's dynamic box); `--trajectory FILE` (a results file or a time,z CSV) adds one. Without
`--trajectory-dir`, our runs go to benchmarks/results/quick/pysph_plunger/ (gitignored) and
are reused from there when present for the same case and t_end. Along each trajectory: our
SPH and our grid prescribed along it (the run that made it is its model's own box; the
prescribed run is what is compared, so that all three read the same table).

Solitary wave: PySPH started from the same particles as our SPH in
benchmarks/solitary_propagation.py (its `sph_solitary_state`: Grimshaw's surface, the grid's
potential flow under it), in the same 2 m tank with PySPH's walls; crest over A at 0.5, 0.7,
0.9, 1.1 m beside ours (read from benchmarks/results/solitary_propagation.json).

Costs: wall and CPU seconds (the PySPH process's CPU, every OpenMP thread counted; ours: this
process's, every XLA thread, compile included) per simulated second, and particle-steps per
CPU second (all particles, walls and box included; PySPH's EPEC evaluates the forces twice a
step, ours once).

    python benchmarks/pysph_plunger.py --pysph PYSPH_VENV/bin/python [--cases II] [--trajectories grid,sph]
        [--t-end 1.2] [--parts plunger,solitary] [--openmp]
Run PySPH serial on a shared 2-core host: with --openmp (2 threads) a coarse smoke run made
4.4e4 particle-steps per CPU-second against 4.5e5 serial (2026-12-22, load ~8: the threads
wait on each other). Writes benchmarks/results/pysph_plunger.json and pysph_plunger.png. Without `--pysph` (or
with one that cannot import pysph) it says what is missing and writes nothing. Not in
`python -m benchmarks`: one PySPH run of Case II takes minutes (no cheap --quick).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import RESULTS, comma_list, earlier, leading_waves, save_figure, write

import plungerjax as pj
from plungerjax.gauges import leading_wave
from plungerjax.io import read_result
from plungerjax.scene import CASES
from plungerjax.simulate import simulate
from plungerjax.solver import get_solver
from plungerjax.sph.particles import hydrostatic_density, water_lattice
from plungerjax.trajectory import Trajectory

HERE = Path(__file__).resolve().parent
CASE_SCRIPT = HERE / "pysph_plunger_case.py"
CACHE = RESULTS / "quick" / "pysph_plunger"
HDX = 1.3  # h / dp, as ours (plungerjax.sph.plan.H_OVER_DP) and PySPH's dam break
WALL_LAYERS = 3  # the Wendland quintic reaches 2h = 2.6 dp: three rows fill it
ALPHA = 0.07  # the paper's artificial viscosity (ours too)
CFL = 0.25  # the first step, CFL h / c0 (then PySPH's adaptive step)
RHO0 = 1000.0


def check_pysph(python) -> str | None:
    """None when `python` imports pysph, else what is missing."""
    if not python:
        return "no --pysph PYTHON given (PySPH's interpreter, in a venv of its own: `VENV/bin/pip install pysph`)"
    try:
        done = subprocess.run([python, "-c", "import pysph; print(pysph.__version__)"], capture_output=True, text=True)
    except OSError as e:
        return f"--pysph {python}: {e}"
    return None if done.returncode == 0 else f"--pysph {python}: cannot import pysph ({done.stderr.strip()[-200:]})"


# ---------------------------------------------------------------- particles for PySPH


def solid_walls(length, height, dp, level, c0):
    """End wall, bottom and far wall as WALL_LAYERS rows of particles outside the water
    (first row dp/2 outside, as our wall line), corners filled; hydrostatic density."""
    k = np.arange(WALL_LAYERS) + 0.5
    xs = np.arange(-WALL_LAYERS, round(length / dp) + WALL_LAYERS) * dp + 0.5 * dp  # bottom rows, corners in
    bx, bz = np.meshgrid(xs, -k * dp, indexing="ij")
    zs = (np.arange(round(height / dp)) + 0.5) * dp
    lx, lz = np.meshgrid(-k * dp, zs, indexing="ij")
    rx, rz = np.meshgrid(length + k * dp, zs, indexing="ij")
    x = np.concatenate([bx.ravel(), lx.ravel(), rx.ravel()])
    z = np.concatenate([bz.ravel(), lz.ravel(), rz.ravel()])
    rho = hydrostatic_density(z, level, c0)
    return {"x": x, "z": z, "u": 0 * x, "w": 0 * x, "m": rho * dp * dp, "rho": rho}


def solid_box(length, height, dp, bottom, level, c0):
    """The box as a filled block of particles, dp/2 inside its faces."""
    x, zr = np.meshgrid((np.arange(round(length / dp)) + 0.5) * dp, (np.arange(round(height / dp)) + 0.5) * dp,
                        indexing="ij")
    x, z = x.ravel(), bottom + zr.ravel()
    rho = hydrostatic_density(z, level, c0)
    return {"x": x, "z": z, "u": 0 * x, "w": 0 * x, "m": rho * dp * dp, "rho": rho}


def plunger_case(scene, plan, traj_t, traj_z, t_end) -> dict:
    """The arrays pysph_plunger_case.py reads, for `scene` with the box along (traj_t, traj_z)."""
    dp, c0, level = plan.dp, plan.c0, scene.water.depth
    z0 = float(np.interp(0.0, traj_t, traj_z))
    xf, zf, _, area = water_lattice(scene, plan.length, dp, z0)
    rho = hydrostatic_density(zf, level, c0)
    fluid = {"x": xf, "z": zf, "u": 0 * xf, "w": 0 * xf, "m": rho * area, "rho": rho}
    case = {f"fluid_{k}": v for k, v in fluid.items()}
    case |= {f"wall_{k}": v for k, v in solid_walls(plan.length, plan.height, dp, level, c0).items()}
    case |= {f"box_{k}": v for k, v in solid_box(scene.box.length, scene.box.height, dp, z0, level, c0).items()}
    return case | {"traj_t": np.asarray(traj_t, float), "traj_z": np.asarray(traj_z, float),
                   **scalars(scene.gauges.x, level, dp, c0, t_end, plan.output_dt, plan.length, plan.height)}


def scalars(gauges_x, level, dp, c0, t_end, out_dt, length, height) -> dict:
    return {"length": length, "height": height, "wall_layers": WALL_LAYERS, "gauges_x": np.asarray(gauges_x, float), "still_level": level, "dp": dp, "hdx": HDX, "c0": c0,
            "alpha": ALPHA, "dt": CFL * HDX * dp / c0, "t_end": t_end, "out_dt": out_dt}


def run_pysph(python, case: dict, openmp: bool) -> dict:
    """Run pysph_plunger_case.py on `case` in PySPH's interpreter (compiled first in a child run)."""
    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "case.npz", Path(tmp) / "out.json"
        np.savez(path, **case)
        cmd = [python, str(CASE_SCRIPT), str(path), str(out), "--warm"] + (["--openmp"] if openmp else [])
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise SystemExit(f"PySPH run failed ({done.returncode}): {done.stderr[-2000:]}")
        r = json.loads(out.read_text())
    sim = r["time"][-1]  # t_end, or where it failed (r["error"])
    if r["error"]:
        print(f"PySPH run stopped at t = {sim:.3f} s: {r['error']}", flush=True)
    r["cost"] = cost(r["wall_s"], r["cpu_s"], sim, r["particles"] * r["steps"], "particle")
    r["cost"]["force_evaluations_per_step"] = 2  # EPEC
    return r


def cost(wall, cpu, sim_s, point_steps, what) -> dict:
    return {"wall_s": wall, "cpu_s": cpu, "wall_s_per_sim_s": wall / sim_s, "cpu_s_per_sim_s": cpu / sim_s,
            f"{what}_steps": point_steps, f"{what}_steps_per_cpu_s": point_steps / cpu}


def records(time_s, eta, gauges_x) -> dict:
    """Gauge records for the JSON: time [s] and eta [m] per gauge, to the micrometre."""
    eta = np.asarray(eta, float)
    return {"time_s": np.round(np.asarray(time_s, float), 6).tolist(),
            "eta_m": {f"{x:.2f}": np.round(eta[:, i], 6).tolist() for i, x in enumerate(gauges_x)}}


def waves(time_s, eta, gauges_x, depth) -> dict:
    """Leading wave per gauge, as _common.leading_waves reads a Result."""
    out = {}
    for i, x in enumerate(gauges_x):
        hh, tc, ta = leading_wave(np.asarray(time_s), np.asarray(eta)[:, i], depth)
        out[f"{x:.2f}"] = {"H_over_h": hh, "crest_time_s": tc, "arrival_s": ta}
    return out


# ---------------------------------------------------------------- our runs


def ours(scene, solver, t_end, folder: Path, trajectory_file=None) -> dict:
    """Our model's run (its own box, or prescribed along `trajectory_file`), cached in `folder`
    as <scene>-<solver>.h5 with its cost in cost.json beside it."""
    h5, meta = folder / f"{scene.name}-{solver}.h5", folder / "cost.json"
    if h5.exists() and meta.exists() and json.loads(meta.read_text()).get("t_end") == t_end:
        result, c = read_result(h5), json.loads(meta.read_text())
    else:
        switches = {"box_motion": "prescribed"} if trajectory_file else {}
        plan = pj.plan(scene, solver, resolution="paper", precision="float32", t_end=t_end, **switches)
        traj = Trajectory.read(trajectory_file) if trajectory_file else None
        t0, c0 = time.perf_counter(), time.process_time()
        result = simulate(scene, solver, plan=plan, progress=False, out=folder, trajectory=traj)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        points = (get_solver(solver, scene, plan, trajectory=traj).n_particles if solver == "sph"
                  else plan.nx * plan.nz)
        what = "particle" if solver == "sph" else "cell"
        c = {"t_end": t_end, **cost(wall, cpu, t_end, points * plan.n_steps, what), "steps": plan.n_steps,
             "points": points, "compile_included": True}
        meta.write_text(json.dumps(c))
    t, eta = np.asarray(result.gauges.time), np.asarray(result.gauges.eta)
    return {"h5": h5, "box": "own" if trajectory_file is None else f"prescribed ({Path(trajectory_file).name})",
            "gauges": leading_waves(scene, result), "records": records(t, eta, scene.gauges.x), "cost": c}


def pair(gauges) -> list:
    return [gauges["0.40"]["H_over_h"], gauges["0.85"]["H_over_h"]]


def plunger(python, case_name, trajectories, extra, t_end, folder: Path, openmp, done, grid_along="all") -> dict:
    """Case `case_name` along each trajectory; `done(result so far)` after each."""
    scene = pj.from_name(CASES.get(case_name, case_name))
    folder = folder / scene.name
    own = {"grid": ("rans", None), "sph": ("sph", None)}
    files = {}
    for name in trajectories:
        solver = own[name][0]
        run = ours(scene, solver, t_end, folder / f"{solver}-own")
        files[name] = run["h5"]
        print(f"{scene.name}: {solver} own box: {pair(run['gauges'])}", flush=True)
    if extra:
        files[Path(extra).name] = Path(extra)
    plan = pj.plan(scene, "sph", resolution="paper", precision="float32", t_end=t_end)
    out = {}
    head = {"scene": scene.name, "t_end": t_end, "domain_m": [plan.length, plan.height], "dp_m": plan.dp,
            "c0": plan.c0, "by_trajectory": out}
    for name, f in files.items():
        traj = Trajectory.read(f)
        tt, zz = np.asarray(traj.time, float), np.asarray(traj.z, float)
        entry = {"trajectory": str(f.name), "box_z_mm": {f"{a:g}": 1e3 * float(np.interp(a, tt, zz))
                                                         for a in (0.0, 0.1, 0.2, 0.3, t_end)}}
        for solver, label in (("sph", "ours_sph"), ("rans", "ours_grid")):
            if name == "grid" and solver == "rans":  # the grid's own box is this table: its own run
                run = ours(scene, solver, t_end, folder / "rans-own")
            elif solver == "rans" and grid_along == "own":
                continue
            else:
                run = ours(scene, solver, t_end, folder / f"{solver}-along-{name}", trajectory_file=f)
            run.pop("h5")
            entry[label] = run | {"H_over_h": pair(run["gauges"])}
            print(f"{scene.name} along {name}: {label} {entry[label]['H_over_h']}", flush=True)
            if solver == "sph":  # PySPH next (the comparison itself), the grid's run last
                r = run_pysph(python, plunger_case(scene, plan, tt, zz, t_end), openmp)
        ph = {"gauges": waves(r["time"], r["eta"], scene.gauges.x, scene.water.depth),
              "records": records(r["time"], r["eta"], scene.gauges.x), "cost": r["cost"],
              "particles": r["particles"], "fluid_particles": r["fluid_particles"], "steps": r["steps"],
              "dt": r["dt"], "final": r["final"], "pysph": r["pysph"], "openmp": r["openmp"], "threads": r["threads"],
              "error": r.get("error"), "escaped": r.get("escaped"), "diagnostics": r.get("diagnostics")}
        entry["pysph"] = ph | {"H_over_h": pair(ph["gauges"])}
        entry["pysph_over_ours_sph"] = [p / o for p, o in zip(entry["pysph"]["H_over_h"], entry["ours_sph"]["H_over_h"])]
        entry["within_5pct_of_ours_sph"] = all(abs(q - 1) < 0.05 for q in entry["pysph_over_ours_sph"])
        print(f"{scene.name} along {name}: pysph {entry['pysph']['H_over_h']} ({entry['pysph']['cost']})", flush=True)
        out[name] = entry
        done(head)
    return head


# ---------------------------------------------------------------- the solitary wave


def solitary(python, amplitude, t_end, dp, openmp) -> dict:
    """PySPH from our SPH's solitary start (solitary_propagation.py), crest over A per gauge."""
    import solitary_propagation as sp

    from plungerjax import validation as v
    from plungerjax.scene import Solitary

    amp = amplitude * sp.DEPTH
    scene = v.tank(sp.LENGTH, sp.DEPTH, height=0.2, gauges=sp.GAUGES, solitary=Solitary(amp, sp.CREST_X))
    grid, _, gparams = v.setup(scene, t_end, (0.005, 0.0025), "float32")
    still = v.tank(sp.LENGTH, sp.DEPTH, height=0.2, gauges=sp.GAUGES)
    _, plan, params = v.sph_setup(still, t_end, dp, "float32")
    plan = plan.replace(length=dp * np.floor(sp.LENGTH / dp + 1e-9))  # the whole tank, as solitary_propagation
    sph = get_solver("sph", still, plan)
    s = sph_start = sp.sph_solitary_state(sph, params, grid, grid.init(gparams), amp)
    on = np.asarray(s.active)
    fluid = {k: np.asarray(getattr(sph_start, a), float)[on]
             for k, a in (("x", "x"), ("z", "z"), ("u", "u"), ("w", "w"), ("m", "mass"), ("rho", "rho"))}
    case = {f"fluid_{k}": val for k, val in fluid.items()}
    case |= {f"wall_{k}": val for k, val in solid_walls(plan.length, 0.2, dp, sp.DEPTH, plan.c0).items()}
    case |= scalars(sp.GAUGES, sp.DEPTH, dp, plan.c0, t_end, plan.output_dt, plan.length, 0.2)
    r = run_pysph(python, case, openmp)
    eta = np.asarray(r["eta"])
    mine = earlier("solitary_propagation")
    return {"amplitude_over_h": amplitude, "gauges_m": list(sp.GAUGES), "t_end": t_end, "dp_m": dp, "c0": plan.c0,
            "pysph": {"crest_over_A": (eta.max(0) / amp).tolist(), "records": records(r["time"], eta, sp.GAUGES),
                      "cost": r["cost"], "particles": r["particles"], "steps": r["steps"], "dt": r["dt"],
                      "final": r["final"], "error": r.get("error"), "escaped": r.get("escaped"),
                      "diagnostics": r.get("diagnostics")},
            "ours (solitary_propagation.json)": {k: mine["runs"][k]["crest_over_A"] for k in mine.get("runs", {})},
            "ours_measured": {k: mine["machine"][k] for k in ("date", "commit")} if mine else None}


# ---------------------------------------------------------------- figure


def figure(cases: dict, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [(c, name, e) for c in cases.values() for name, e in c["by_trajectory"].items()]
    fig, axes = plt.subplots(len(rows), 2, figsize=(10, 2.6 * len(rows)), squeeze=False, sharex=True)
    style = {"ours_grid": ("grid (ours)", "C0", "-"), "ours_sph": ("SPH (ours)", "C1", "-"),
             "pysph": ("PySPH WCSPH", "C3", "--")}
    for row, (c, name, e) in zip(axes, rows):
        for ax, g in zip(row, ("0.40", "0.85")):
            for key, (label, color, ls) in style.items():
                if key not in e:
                    continue
                rec = e[key]["records"]
                note = " (blew up: not a result)" if "verdict" in e[key] else ""
                ax.plot(rec["time_s"], 1e3 * np.asarray(rec["eta_m"][g]), color=color, ls=ls,
                        label=f"{label}: H/h {e[key]['gauges'][g]['H_over_h']:.3f}{note}")
            ax.set_title(f"{c['scene']}, box of {name}, x = {g} m", fontsize=9)
            ax.set_ylabel("eta [mm]")
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    save_figure(fig, path)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pysph", metavar="PYTHON", help="PySPH's interpreter (its own venv)")
    ap.add_argument("--cases", default="II", help="comma list of I, II, III (or test names)")
    ap.add_argument("--trajectories", default="grid,sph", help="comma list of grid, sph (our models' own boxes)")
    ap.add_argument("--trajectory", help="a further trajectory: a results file or a time,z CSV")
    ap.add_argument("--t-end", type=float, default=1.2)
    ap.add_argument("--parts", default="plunger,solitary")
    ap.add_argument("--amplitude", type=float, default=0.4, help="the solitary wave's A/h")
    ap.add_argument("--grid-along", choices=("all", "own"), default="all",
                    help="our grid along every trajectory, or only along its own box (saves a run)")
    ap.add_argument("--openmp", action="store_true", help="PySPH with OpenMP (OMP_NUM_THREADS threads)")
    ap.add_argument("--trajectory-dir", type=Path, default=CACHE, help="where our runs are kept and reused")
    a = ap.parse_args()
    missing = check_pysph(a.pysph)
    if missing:
        print(f"pysph_plunger: {missing}; nothing written", file=sys.stderr)
        return 2
    parts = comma_list(ap, "--parts", a.parts, ("plunger", "solitary"))
    trajectories = comma_list(ap, "--trajectories", a.trajectories, ("grid", "sph")) if a.trajectories else []
    data = earlier("pysph_plunger")
    data.pop("benchmark", None), data.pop("machine", None)
    data.setdefault("cases", {})
    if "plunger" in parts:
        def done(r):  # keeps the trajectories of earlier runs that this one did not redo
            kept = data["cases"].get(r["scene"], {}).get("by_trajectory", {})
            data["cases"][r["scene"]] = r | {"by_trajectory": kept | r["by_trajectory"]}
            write("pysph_plunger", data)

        for c in a.cases.split(","):
            plunger(a.pysph, c, trajectories, a.trajectory, a.t_end, a.trajectory_dir, a.openmp, done, a.grid_along)
        figure(data["cases"], RESULTS / "pysph_plunger.png")
    if "solitary" in parts:
        data["solitary"] = solitary(a.pysph, a.amplitude, 0.6, 0.004, a.openmp)
        print("solitary:", data["solitary"]["pysph"]["crest_over_A"], flush=True)
        write("pysph_plunger", data)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
