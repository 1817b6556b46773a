"""Stability: where each solver's runs complete, and why they stop where they do not.

Map: for each solver and resolution, one sweep per time-step multiple `dt_scale` (x the
planned dt, the plan switch) of drop height (-3 to +10 cm above the SWL; the plan grows
the domain to fit) x box density (100 to 3000 kg/m^3), Case II otherwise, through the
impact and the bottom stop (`--t-end`). Members that break a guard are kept
(`on_failure="mark"`) with the guard's message, classified into a cause (CAUSES). The
map is charted per solver and resolution (benchmarks/results/stability-<solver>.png).

Margins: for every Table 1 test, from the coarse Table 1 sweep files that
`sweep_speed.py --table1` writes (benchmarks/results/table1/): the grid's CFL margin
0.5 / max CFL over the 2 s run, scaled from the sweep's dt to the test's own planned dt
(CFL is proportional to dt, so this is the largest multiple of its planned dt the CFL
guard admits) and, for SPH, the Mach headroom 0.3 / max
(|v| / c0) (not a dt limit: c0 is the plan's) and the density headroom.

    python benchmarks/stability.py [--quick] [--solvers rans,sph] [--resolutions coarse]
        [--starts A,B] [--densities A,B] [--dt-scales A,B] [--t-end T] [--add]

`--add` merges the new members into the committed map of the same solver and resolution
(same t_end; a member of the same dt multiple, drop and density is replaced), so a map can
grow by a few multiples without rerunning the others.

The committed maps: both solvers coarse over the full grid (grid dt x 1, 2, 3; SPH x 1-6,
8 and 10: SPH completes everything up to 6 and stops from 8, so its x 5-10 were added to
the x 1-4 map with --add), and at the paper preset the corners (drops -3 and +10 cm,
densities 100 and 3000; grid dt x 1 and 2, SPH x 1, 6 and 8), each run one map at a time:
`--solvers rans`, `--solvers sph --dt-scales 1,2,3,4` then `--solvers sph --dt-scales
5,6,8,10 --add`, `--solvers rans --resolutions paper --starts=-0.03,0.1 --densities
100,3000 --dt-scales 1,2` (a negative list needs the `=`), the same with `--solvers sph
--dt-scales 1,6,8` (the maps of solvers and resolutions not rerun are kept).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np
from _common import RESULTS, save_figure, write

import plungerjax as pj
from plungerjax.sweep import read_sweep, sweep

STARTS = (-0.03, 0.03, 0.10)  # [m] drop heights (box bottom above the SWL)
DENSITIES = (100.0, 1330.0, 3000.0)  # [kg m^-3]
DT_SCALES = (1.0, 2.0, 3.0)
CAUSES = {  # guard name (start of the quantity) -> cause
    "CFL": "CFL", "state": "NaN", "CG iterations": "CG stagnation", "box penetration": "box penetration",
    "neighbour run": "neighbour overflow", "water particles through a wall": "particle penetration",
    "water particles inside the box": "particle penetration", "Mach": "Mach", "density deviation": "density",
    "time step over its force limit": "force limit",
}


def cause(message: str) -> str:
    """The cause of a guard's message ('... (t = ... s): <quantity> = <value>, limit ...')."""
    quantity = message.split("): ", 1)[-1]
    return next((c for k, c in CAUSES.items() if quantity.startswith(k)), quantity.split(" = ")[0])


def stability_map(solver: str, resolution: str, dt_scales, starts, densities, t_end: float) -> dict:
    """One run per (dt_scale, start, density), each with its own plan (its speed bound,
    which grows with density above 1330 kg/m^3, sets dt and, for SPH, c0; its height the
    domain), so dt_scale is the multiple of that scene's planned dt. (A sweep over
    density would share the heaviest member's plan: the lighter ones would run below
    their own dt x dt_scale.) Each run is a one-member sweep, so a guard's stop is
    recorded with its message instead of raised."""
    scene = pj.from_name("L10H10P3")
    rows = []
    for s in dt_scales:
        for z0 in starts:
            for rho in densities:
                t0 = time.perf_counter()
                member = scene.replace(box=dataclasses.replace(scene.box, start=z0, density=rho))
                sw = sweep(member, solver, resolution=resolution, t_end=t_end, on_failure="mark", progress=False,
                           switches={"dt_scale": s}, density=[rho])
                why = sw.failed.get(0)
                rows.append({"dt_scale": s, "start": z0, "density": rho, "ok": why is None,
                             "cause": None if why is None else cause(why), "message": why, "dt": sw.result.plan.dt})
                print(f"{solver} {resolution} dt x {s:g}, start {100 * z0:+.0f} cm, {rho:g} kg/m^3: "
                      f"{'complete' if why is None else cause(why)}, dt = {sw.result.plan.dt:.3g} s "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)
    return {"solver": solver, "resolution": resolution, "t_end": t_end, "dt_scales": list(dt_scales),
            "starts": list(starts), "densities": list(densities), "members": rows}


def committed_map(solver: str, resolution: str, t_end: float) -> dict | None:
    """The committed map of a solver and resolution, its members tagged with the run that
    made them (for --add; it must have run to the same t_end)."""
    path = RESULTS / "stability.json"
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    old = next((m for m in data["maps"] if (m["solver"], m["resolution"]) == (solver, resolution)), None)
    if old is not None and old["t_end"] != t_end:
        raise SystemExit(f"--add: the committed {solver} {resolution} map ran to t_end = {old['t_end']} s, "
                         f"this one would run to {t_end} s; rerun it whole instead")
    run = {k: data["machine"].get(k) for k in ("date", "commit")}
    return old and {**old, "members": [{"run": run, **r} for r in old["members"]]}


def merged(new: dict, old: dict | None) -> dict:
    """`new`'s members added to `old` (a member of the same dt multiple, drop and density
    replaced by the new one)."""
    if old is None:
        return new
    def key(r):
        return r["dt_scale"], r["start"], r["density"]

    fresh = {key(r) for r in new["members"]}
    members = sorted([r for r in old["members"] if key(r) not in fresh] + new["members"], key=key)
    axes = {"dt_scales": "dt_scale", "starts": "start", "densities": "density"}
    return {**new, **{k: sorted({r[f] for r in members}) for k, f in axes.items()}, "members": members}


def table1_margins() -> dict:
    """Per Table 1 test and solver: the margins of the coarse Table 1 sweep (docstring)."""
    out = {}
    for path in sorted((RESULTS / "table1").glob("table1-H*-*-sweep.h5")):
        sw = read_sweep(path)
        extra = sw.result.diagnostics.extra
        for i, name in enumerate(sw.labels):
            rec = {"failed": sw.failed.get(i)}
            if sw.result.solver == "rans":
                rec["cfl_max"] = float(np.nanmax(np.asarray(extra["cfl"])[i]))
                own = pj.plan(pj.from_name(name), "rans", resolution=sw.result.plan.resolution).dt
                rec["dt_sweep"], rec["dt_own"] = sw.result.plan.dt, own
                rec["dt_margin_cfl"] = 0.5 / (rec["cfl_max"] * own / sw.result.plan.dt)  # at the test's own dt
            else:
                mach = np.nanmax(np.asarray(extra["max_speed"])[i]) / sw.result.plan.c0
                rec["mach_max"], rec["mach_headroom"] = float(mach), 0.3 / float(mach)
                rec["density_error_max"] = float(np.nanmax(np.asarray(extra["density_error"])[i]))
            out.setdefault(sw.result.solver, {})[name] = rec
    return out


def chart(maps: list, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    causes = sorted({r["cause"] for m in maps for r in m["members"] if r["cause"]})
    palette = ("tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive", "tab:cyan")
    colours = {"ok": "tab:green", **{c: palette[k % len(palette)] for k, c in enumerate(causes)}}
    scales = sorted({r["dt_scale"] for m in maps for r in m["members"]})
    fig, axs = plt.subplots(len(maps), len(scales), figsize=(3.2 * len(scales), 2.8 * len(maps)), squeeze=False,
                            constrained_layout=True)
    for a, m in enumerate(maps):
        own = sorted({r["dt_scale"] for r in m["members"]})
        for ax in axs[a, len(own):]:
            ax.axis("off")  # a map with fewer multiples than the widest
        for b, s in enumerate(own):
            ax = axs[a, b]
            for r in (r for r in m["members"] if r["dt_scale"] == s):
                key = "ok" if r["ok"] else r["cause"]
                ax.scatter(100 * r["start"], r["density"], s=160, marker="s", color=colours[key])
            ax.set_title(f"{m['solver']} {m['resolution']}, dt x {s:g}", fontsize=9)
            ax.set_xlabel("drop height [cm]")
            ax.set_ylabel("box density [kg/m$^3$]")
            ax.set_yscale("log")
    handles = [plt.Line2D([], [], marker="s", ls="", color=c, label=k) for k, c in colours.items()]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8)
    save_figure(fig, path)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="one drop (+3 cm), the paper's density, dt x 1 and 3, 0.3 s")
    ap.add_argument("--chart-only", action="store_true", help="redraw the chart from stability.json")
    ap.add_argument("--starts", help=f"drop heights [m], comma list (default: {','.join(map(str, STARTS))})")
    ap.add_argument("--dt-scales", help=f"dt multiples, comma list (default: {','.join(map(str, DT_SCALES))})")
    ap.add_argument("--densities", help=f"box densities [kg/m^3], comma list (default: "
                                        f"{','.join(f'{d:g}' for d in DENSITIES)})")
    ap.add_argument("--solvers", default="rans,sph")
    ap.add_argument("--resolutions", default="coarse")
    ap.add_argument("--t-end", type=float, default=0.8, help="simulated time [s] (impact and stop: 0.8)")
    ap.add_argument("--add", action="store_true", help="merge into the committed map of the same solver and "
                                                       "resolution instead of replacing it")
    args = ap.parse_args()
    if args.add and args.quick:
        ap.error("--add merges into the committed maps; --quick writes its own")
    if args.chart_only:
        chart(json.loads((RESULTS / "stability.json").read_text())["maps"], RESULTS / "stability.png")
        return
    starts, densities, scales, t_end = STARTS, DENSITIES, DT_SCALES, args.t_end
    if args.quick:
        starts, densities, scales, t_end = (0.03,), (1330.0,), (1.0, 3.0), 0.3  # the grid stops at x 3 (CFL)
    starts = [float(v) for v in args.starts.split(",")] if args.starts else starts
    scales = [float(v) for v in args.dt_scales.split(",")] if args.dt_scales else scales
    densities = [float(v) for v in args.densities.split(",")] if args.densities else densities
    pairs = [(s, r) for s in args.solvers.split(",") for r in args.resolutions.split(",")]
    kept = {p: committed_map(*p, t_end) for p in pairs} if args.add else {}  # checked before any run
    maps = [merged(stability_map(s, r, scales, starts, densities, t_end), kept.get((s, r))) for s, r in pairs]
    RESULTS.mkdir(parents=True, exist_ok=True)
    old = RESULTS / "stability.json"
    if old.exists() and not args.quick:  # keep the maps of the solvers not rerun
        done = {(m["solver"], m["resolution"]) for m in maps}
        maps = [m for m in json.loads(old.read_text())["maps"] if (m["solver"], m["resolution"]) not in done] + maps
        maps.sort(key=lambda m: (m["solver"] != "rans", m["resolution"]))
    chart(maps, RESULTS / "stability.png")
    write("stability", {"maps": maps, "table1_margins": table1_margins(), "starts": list(starts),
                        "densities": list(densities), "dt_scales": list(scales)})


if __name__ == "__main__":
    main()
