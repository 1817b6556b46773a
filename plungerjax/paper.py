"""The numbers Yim et al. (2008) report, and ours computed from results files beside them.

`case_numbers(result)` gives, for one run: the leading-wave height over depth, crest and
arrival times at each gauge, the box's stop time, the Reynolds and Froude numbers, and
the normal and shear forces on the box's top, front and bottom faces at t = 0.4 s (the
paper's Case III table). `comparison_table(results)` puts several runs and the paper's
values side by side as rows for a table (markdown or CSV).

Reynolds and Froude numbers: the paper gives ranges (Re 2.3e4 to 5.9e4, Fr 0.22 to 0.42)
without saying how it defines them. The definition that reproduces them here is the box's
mean speed through the water, V = (entry level - stop level) / (stop time - entry time)
(entry: when the bottom meets the still-water level, or release for a submerged start),
with Re = V L / nu (box length L) and Fr = V / sqrt(g h). For Case I it gives ~2.2e4 and
~0.22 (the bottom of the paper's ranges). Other readings are reported beside it (the
largest box speed, and the free-fall entry speed), so a reader can judge.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .errors import SceneError
from .gauges import leading_wave
from .scene import NU_WATER, RHO_WATER, G

# What the paper reports (read from its text and figures; per metre of flume width).
PAPER = {
    "L10H10P3": {"H_over_h": {0.40: 0.40, 0.85: 0.30}},  # Fig. 7, "about 0.4 and 0.3"
    "L10H18P3": {  # Case III at t = 0.4 s (text): normal force [N/m] and shear / normal
        "force_normal": {"top": 26.6, "front": 78.6, "bottom": 156.0},
        "shear_over_normal": {"top": 0.0021, "front": 0.0071, "bottom": 0.0025},
    },
    "ranges": {"reynolds": (2.3e4, 5.9e4), "froude": (0.22, 0.42)},
}
FORCE_TIME = 0.4  # [s] the paper's face-force table (Case III)
PAPER_SNAPSHOTS = (0.2, 0.32, 0.4, 0.6, 0.8)  # [s] the times of the paper's field figures
FRAME_EVERY = 0.04  # [s] default animation frame interval of `run_case`
C_D = 0.09  # eddy viscosity nu_t = C_d k^2 / eps (docs/physics.md, Eq. 5)


def _entry(result):
    """(time, bottom level) when the box meets the still water (release if submerged)."""
    t, z = np.asarray(result.body.time, float), np.asarray(result.body.z, float)
    h = result.scene.water.depth
    if z[0] <= h:
        return t[0], z[0]
    k = int(np.argmax(z <= h))
    if z[k] > h:
        return float("nan"), float("nan")
    # linear interpolation between the records around the crossing
    t0, t1, z0, z1 = t[k - 1], t[k], z[k - 1], z[k]
    return float(t0 + (h - z0) * (t1 - t0) / (z1 - z0)), h


REST_SPEED = 0.01  # [m/s] a box slower than this from then on is at rest


def rest_time(result) -> float:
    """When the box stops: the solver's bottom stop when it has one, else the first time
    after which its speed stays under REST_SPEED (a box held above the bottom, e.g. by
    SPH particles trapped beneath it); NaN if neither."""
    t_stop = float(result.body.t_stop)
    if t_stop >= 0:
        return t_stop
    t, w = np.asarray(result.body.time, float), np.abs(np.asarray(result.body.w, float))
    moving = np.flatnonzero(w >= REST_SPEED)
    if moving.size == 0 or moving[-1] + 1 >= t.size:
        return float("nan")
    return float(t[moving[-1] + 1])


def flow_numbers(result) -> dict:
    """Reynolds and Froude numbers of the box's descent through the water (module docstring)."""
    box, h = result.scene.box, result.scene.water.depth
    t, z, w = (np.asarray(a, float) for a in (result.body.time, result.body.z, result.body.w))
    t_stop = rest_time(result)
    t_in, z_in = _entry(result)
    if t_stop > t_in:
        V = (z_in - float(np.interp(t_stop, t, z))) / (t_stop - t_in)
    else:
        V = float("nan")
    w_max = float(np.max(-w))
    # the speed at impact: the last record before the bottom meets the water
    entry_speed = float(-w[max(int(np.searchsorted(t, t_in, side="right")) - 1, 0)]) if np.isfinite(t_in) else float("nan")
    re = lambda v: v * box.length / NU_WATER
    fr = lambda v: v / np.sqrt(G * h)
    return {"mean_speed_in_water": V, "reynolds": re(V), "froude": fr(V),
            "max_speed": w_max, "reynolds_max_speed": re(w_max), "froude_max_speed": fr(w_max),
            "entry_time": t_in, "entry_speed": entry_speed}


def _grid_face_forces(result, k) -> dict:
    """Normal and shear force [N/m] on the box's top, front and bottom faces from the grid
    snapshot k. Normal: the solver's own per-face pressure integrals (rans.box.BoxGrid.
    face_forces: the cells each face crosses; their sum over bottom - top is the fluid
    force the box feels). Shear, a diagnostic the paper also reports: rho (nu + nu_t) |u_t|
    / d over the same cells, u_t the tangential water velocity relative to the face and
    d = dz/2 (dx/2) the distance to the face; a no-slip estimate from the free-slip solution,
    given with the molecular viscosity alone and with the eddy viscosity nu_t = C_d k^2/eps."""
    from .rans.box import BoxGrid

    plan, box = result.plan, result.scene.box
    f = {n: np.asarray(result.fields[n][k], float) for n in ("p", "u", "w", "k", "eps")}
    t = float(np.asarray(result.field_time)[k])
    time = np.asarray(result.body.time)
    zb = float(np.interp(t, time, np.asarray(result.body.z)))
    W = float(np.interp(t, time, np.asarray(result.body.w)))
    grid = BoxGrid(box.length, box.height, plan.nx, plan.nz, plan.dx, plan.dz, result.body.z.dtype)
    normal = {n: float(v) for n, v in grid.face_forces(f["p"], zb).items()}
    jb, jt = (int(j) for j in grid.crossing_rows(zb))
    a, b = np.asarray(grid.a), np.asarray(grid.rows(zb))
    nu = NU_WATER + C_D * f["k"] ** 2 / np.maximum(f["eps"], 1e-12)
    wet = f["p"] != 0.0  # air cells hold p = 0
    cells = {"bottom": (np.s_[:, jb], f["u"], a * plan.dx, plan.dz / 2),
             "top": (np.s_[:, jt], f["u"], a * plan.dx, plan.dz / 2),
             "front": (np.s_[int(grid.front), :], f["w"] - W, b * plan.dz, plan.dx / 2)}
    out = {}
    for name, (sl, u_t, width, d) in cells.items():
        stress = RHO_WATER * np.abs(u_t[sl]) / d * wet[sl] * width
        out[name] = {"normal": normal[name], "shear_molecular": float(np.sum(NU_WATER * stress)),
                     "shear_effective": float(np.sum(nu[sl] * stress))}
    return out


def face_forces(result, t: float = FORCE_TIME) -> dict | None:
    """{face: {normal, shear_molecular, shear_effective}} [N/m] at the snapshot at t (grid
    solver), or None. The SPH solver records only the total force on the box particles:
    a per-face split from the snapshot's particle pressures (the mean pressure of the water
    within 1.5 dp of each face) was tried and matched hydrostatics at rest within 7-13%, but
    in motion it is dominated by the pressure noise next to the repellent particles (Case
    II at 0.4 s: front 267 N/m against the grid's 24), so it is not reported."""
    from .io import snapshot_index as _snapshot_index

    k = _snapshot_index(result, t)
    if k is None or result.scene.box is None or "F" not in result.fields:
        return None
    return _grid_face_forces(result, k)


def case_numbers(result) -> dict:
    """The paper's reported quantities, computed from one results file."""
    h = result.scene.water.depth
    gauges = {}
    t = np.asarray(result.gauges.time)
    for g, x in enumerate(np.asarray(result.gauges.x)):
        H, t_crest, t_arrival = leading_wave(t, np.asarray(result.gauges.eta[:, g]), h)
        gauges[round(float(x), 3)] = {"H_over_h": H, "crest_time": t_crest, "arrival_time": t_arrival}
    t_stop, t_rest = float(result.body.t_stop), rest_time(result)
    z_rest = float(np.interp(t_rest, np.asarray(result.body.time), np.asarray(result.body.z)))
    return {"case": result.scene.name, "solver": result.solver, "resolution": result.plan.resolution,
            "gauges": gauges, "t_stop": t_stop if t_stop >= 0 else float("nan"), "t_rest": t_rest,
            "z_rest": z_rest,
            "flow": flow_numbers(result), "faces": face_forces(result)}


def _fmt(v, spec=".3g") -> str:
    return "-" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, spec)


def comparison_rows(results) -> list[list[str]]:
    """Rows (header first) of ours beside the paper's numbers, one column per run."""
    nums = [case_numbers(r) for r in results]
    name = nums[0]["case"]
    paper = PAPER.get(name, {})
    head = ["quantity", "paper"] + [f"{n['solver']} ({n['resolution']})" for n in nums]
    rows = [head]
    for x in nums[0]["gauges"]:
        ref = paper.get("H_over_h", {}).get(x)
        rows.append([f"H/h at x = {x:.2f} m", _fmt(ref, ".2f") if ref else "-"]
                    + [_fmt(n["gauges"][x]["H_over_h"], ".3f") for n in nums])
        rows.append([f"crest time at x = {x:.2f} m [s]", "-"] + [_fmt(n["gauges"][x]["crest_time"], ".3f") for n in nums])
        rows.append([f"arrival at x = {x:.2f} m [s]", "-"] + [_fmt(n["gauges"][x]["arrival_time"], ".3f") for n in nums])
    rows.append(["box stop time at the bottom [s]", "< 0.4 (Case II)" if name == "L10H10P3" else "-"]
                + [_fmt(n["t_stop"], ".3f") for n in nums])
    rows.append(["box at rest: time [s], bottom above the flume's [mm]", "-"]
                + [f"{_fmt(n['t_rest'], '.2f')}, {_fmt(1000 * n['z_rest'], '.1f')}" for n in nums])
    re_lo, re_hi = PAPER["ranges"]["reynolds"]
    fr_lo, fr_hi = PAPER["ranges"]["froude"]
    rows.append(["Re = V L / nu (V: mean speed in water)", f"{re_lo:.2g} to {re_hi:.2g} (all tests)"]
                + [_fmt(n["flow"]["reynolds"], ".2e") for n in nums])
    rows.append(["Fr = V / sqrt(g h)", f"{fr_lo} to {fr_hi} (all tests)"] + [_fmt(n["flow"]["froude"], ".3f") for n in nums])
    rows.append(["Re, Fr with the largest box speed", "-"]
                + [f"{_fmt(n['flow']['reynolds_max_speed'], '.2e')}, {_fmt(n['flow']['froude_max_speed'], '.2f')}"
                   for n in nums])
    for face in ("top", "front", "bottom"):
        ref = paper.get("force_normal", {}).get(face)
        rows.append([f"{face} normal force at {FORCE_TIME} s [N/m]", _fmt(ref, ".1f") if ref else "-"]
                    + [_fmt(n["faces"][face]["normal"], ".1f") if n["faces"] else "-" for n in nums])
        ref = paper.get("shear_over_normal", {}).get(face)
        rows.append([f"{face} shear / normal (molecular; with nu_t)", _fmt(100 * ref, ".2f") + "%" if ref else "-"]
                    + [_shear_ratio(n["faces"], face) for n in nums])
    return rows


def _shear_ratio(faces, face) -> str:
    if not faces or not np.isfinite(faces[face]["shear_molecular"]) or faces[face]["normal"] == 0:
        return "-"
    f = faces[face]
    return f"{100 * f['shear_molecular'] / abs(f['normal']):.2f}%; {100 * f['shear_effective'] / abs(f['normal']):.1f}%"


def markdown_table(rows) -> str:
    """Rows as a GitHub markdown table."""
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    return "\n".join(lines)


# ------------------------------------------------------------ runs for the figures


def figure_scene(spec: str, resolution=None, t_end=None, frames=None):
    """The scene of `spec` (test name, case I/II/III or scene file) with the run settings
    given, snapshotting the fields at the paper's figure times (when the scene names none)
    and, with `frames` = DT, every DT seconds as well (animation frames)."""
    from .scenefile import load

    scene = load(spec)
    run = scene.run
    if resolution is not None:
        run = dataclasses.replace(run, resolution=resolution)
    if t_end is not None:
        run = dataclasses.replace(run, t_end=t_end)
    if not run.snapshots:
        run = dataclasses.replace(run, snapshots=tuple(t for t in PAPER_SNAPSHOTS if t <= run.t_end))
    if frames is not None:
        run = dataclasses.replace(run, snapshots=_with_frames(run.snapshots, frames, run.t_end))
    return scene.replace(run=run)


def _with_frames(snapshots, every: float, t_end: float) -> tuple[float, ...]:
    """The snapshot times plus one every `every` seconds from 0 to t_end."""
    if not 0 < every <= t_end:
        raise SceneError("frames", every, f"(0, t_end = {t_end}] s")
    n = int(round(t_end / every))
    frames = {round(k * every, 9) for k in range(n + 1) if k * every <= t_end + 1e-9}
    return tuple(sorted(set(snapshots) | frames))


def run_case(spec: str, solver: str = "rans", resolution=None, t_end=None, frames=FRAME_EVERY,
             out="results", precision=None, progress=False):
    """The results of one case for the figures: read from `out/<name>-<solver>.h5` when that
    file holds exactly this run (same scene, run settings and plan), else run it (writing
    that file). Returns the `Result`."""
    from .io import read_result
    from .plan import plan as make_plan
    from .scenefile import scene_to_dict
    from .simulate import simulate

    scene = figure_scene(spec, resolution, t_end, frames)
    p = make_plan(scene, solver, precision=precision)
    path = Path(out) / f"{scene.name}-{solver}.h5"
    if path.is_file():
        old = read_result(path)
        if scene_to_dict(old.scene) == scene_to_dict(scene) and old.solver == solver and old.plan == p:
            return old
    Path(out).mkdir(parents=True, exist_ok=True)
    return simulate(scene, solver, plan=p, progress=progress, out=out)
