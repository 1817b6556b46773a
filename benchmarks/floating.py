"""A floating box (issue #33): released above still water, does it settle at its draft,
with what heave period and damping? Per density, solver and resolution: the heave record,
the draft over the last 2 s against Archimedes', the period of the first cycles against
the squeeze-flow estimate (plungerjax/heave.py) and, on the grid, against its own
pressure-impulse added mass at the draft (RansSolver.added_mass), the amplitude ratio of
successive half-cycles, and the water volume kept (grid: outflow included).

Grid: h = 0.12 m, the radiation outlet 0.55 m beyond a gauge at 0.2 m. SPH: the same
water in a closed 0.4 m tank (validation.sph_floating_box's; an SPH flume long enough for
no reflection over 10 s is 6.7 m), where the displaced water raises the level, so the
draft is read from the gauge's level: draft = h + eta(0.2 m) - Z.

Writes benchmarks/results/floating.json and floating.png.

    python benchmarks/floating.py [--solvers rans,sph] [--resolutions coarse,paper]
        [--densities 300,600,900] [--t-end 10] [--start 0.02] [--quick] [--figure-only]
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np
from _common import RESULTS, comma_list, earlier, save_figure, write

import plungerjax as pj
from plungerjax.heave import archimedes_bottom, floating_scene, heave_cycles, heave_period, squeeze_added_mass
from plungerjax.simulate import run
from plungerjax.solver import get_solver

jax.config.update("jax_enable_x64", True)
DEPTH = 0.12  # [m]
SPH_TANK = 0.4  # [m] closed
TAIL = 2.0  # [s] the settled draft: mean over the run's last TAIL seconds
CYCLES = 2  # periods reported: the first CYCLES full cycles


def scene_for(solver, density, start, t_end, resolution):
    if solver == "sph":
        return floating_scene(density, start, DEPTH, flume_length=SPH_TANK, gauge=0.2, flume_height=0.3,
                              resolution=resolution, t_end=t_end)
    return floating_scene(density, start, DEPTH, gauge=0.2, resolution=resolution, t_end=t_end)


FLOOR = 0.05  # half-cycles below this fraction of the first are the noise floor, not the heave


def oscillation_periods(cycles) -> list:
    """The periods of the heave, up-crossing to up-crossing of the reference level, while
    both half-cycles between them stay above FLOOR x the first half-cycle's amplitude
    (an overdamped box has none: [])."""
    amps, crossings, rising = cycles["amplitudes"], cycles["crossings"], cycles["rising"]
    out = []
    for k in range(len(amps) - 1):  # half-cycles k and k + 1 span crossings k .. k + 2
        if amps[k] < FLOOR * amps[0] or amps[k + 1] < FLOOR * amps[0]:
            break
        if rising[k]:
            out.append(float(crossings[k + 2] - crossings[k]))
    return out


def one(solver, density, start, t_end, resolution) -> dict:
    """One release; the record and its reading (module docstring)."""
    scene = scene_for(solver, density, start, t_end, resolution)
    plan = pj.plan(scene, solver, friction_model="none")
    sol = get_solver(solver, scene, plan)
    params = scene.params().astype(jnp.float64)
    t0 = time.perf_counter()
    _, obs, _ = run(sol, params, plan, progress=False)
    wall = time.perf_counter() - t0
    t = np.arange(obs.z.size) * plan.output_dt
    z = np.asarray(obs.z)
    level = DEPTH + (np.asarray(obs.eta)[:, 0] if solver == "sph" else 0.0)
    draft = level - z
    d_exact = density / 1000.0 * 0.1
    tail = t >= t[-1] - TAIL
    z_a = archimedes_bottom(density, DEPTH)
    cycles = heave_cycles(t, z, z_a if solver == "rans" else float(np.mean(z[tail])))
    amps = cycles["amplitudes"][:8]
    periods = oscillation_periods(cycles)
    m_sq = squeeze_added_mass(density, DEPTH)
    out = {"solver": solver, "resolution": resolution, "density": density, "start_m": start, "t_end_s": t_end,
           "dt_s": plan.dt, "wall_s": wall,
           "draft_exact_m": d_exact, "draft_tail_m": float(np.mean(draft[tail])),
           "draft_error": float(np.mean(draft[tail]) / d_exact - 1), "tail_swing_m": float(np.ptp(z[tail])),
           "periods_s": periods[:CYCLES],
           "added_mass_squeeze_kg_m": m_sq, "period_squeeze_s": heave_period(density, m_sq),
           "half_cycle_amplitudes_m": amps.tolist(),
           "amplitude_ratios": (amps[1:] / amps[:-1]).tolist(),
           "record": {"t": t[::2].tolist(), "z": z[::2].tolist(), "level": (level * np.ones_like(z))[::2].tolist()}}
    if solver == "rans":
        vol = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics["outflow_volume"])
        out["volume_change"] = float(vol[-1] / vol[0] - 1)
        at_draft = sol.init(params.replace(start=jnp.asarray(z_a - DEPTH)))
        m_grid = float(sol.added_mass(at_draft, params))
        out["added_mass_grid_kg_m"] = m_grid
        out["period_grid_added_mass_s"] = heave_period(density, m_grid)
    return out


def table(runs: dict) -> list[str]:
    """The markdown table of the runs (periods re-read from the stored records, 50 Hz,
    through `oscillation_periods`)."""
    lines = ["| solver | preset | rho_b [kg/m^3] | draft, last 2 s, vs Archimedes | z swing, last 2 s [mm] | "
             "first period [s] | squeeze-flow T [s] | T with the grid's M_a [s] | half-cycle amplitude ratios | "
             "volume change |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs.values():
        t, z = np.asarray(r["record"]["t"]), np.asarray(r["record"]["z"])
        ref = archimedes_bottom(r["density"], DEPTH) if r["solver"] == "rans" else float(np.mean(z[t >= t[-1] - TAIL]))
        c = heave_cycles(t, z, ref)
        p = oscillation_periods(c)
        a = c["amplitudes"][:5]
        grid_t = r.get("period_grid_added_mass_s")
        lines.append(f"| {r['solver']} | {r['resolution']} | {r['density']:g} | {r['draft_error'] * 100:+.2f}% | "
                     f"{r['tail_swing_m'] * 1e3:.3f} | {f'{p[0]:.3f}' if p else 'none (overdamped)'} | "
                     f"{r['period_squeeze_s']:.3f} | {f'{grid_t:.3f}' if grid_t else '-'} | "
                     f"{', '.join(f'{x:.2f}' for x in a[1:] / a[:-1])} | "
                     f"{format(r['volume_change'], '.1e') if 'volume_change' in r else '-'} |")
    return lines


def figure(runs: dict, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = sorted({(r["solver"], r["resolution"]) for r in runs.values()})
    fig, axes = plt.subplots(len(groups), 1, figsize=(8, 2.6 * len(groups)), squeeze=False, sharex=True)
    for ax, (solver, res) in zip(axes[:, 0], groups):
        for r in runs.values():
            if (r["solver"], r["resolution"]) != (solver, res):
                continue
            t, z, level = (np.asarray(r["record"][k]) for k in ("t", "z", "level"))
            ax.plot(t, (level - z - r["draft_exact_m"]) * 1e3, lw=0.9, label=f"{r['density']:g} kg/m$^3$")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel("draft - Archimedes [mm]")
        ax.set_title(f"{solver}, {res}", fontsize=9)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    save_figure(fig, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solvers", default="rans,sph")
    ap.add_argument("--resolutions", default="coarse,paper")
    ap.add_argument("--densities", default="300,600,900")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--start", type=float, default=0.02, help="box bottom above the SWL at release [m]")
    ap.add_argument("--quick", action="store_true", help="the grid, coarse, 600 kg/m^3, 3 s")
    ap.add_argument("--figure-only", action="store_true",
                    help="redraw floating.png and print the table from the JSON, run nothing")
    a = ap.parse_args()
    if a.figure_only:
        runs = earlier("floating").get("runs", {})
        figure(runs, RESULTS / "floating.png")
        print("\n".join(table(runs)))
        return
    if a.quick:
        a.solvers, a.resolutions, a.densities, a.t_end = "rans", "coarse", "600", 3.0
    solvers = comma_list(ap, "--solvers", a.solvers, ("rans", "sph"))
    resolutions = comma_list(ap, "--resolutions", a.resolutions, ("coarse", "paper"))
    densities = [float(x) for x in a.densities.split(",")]
    for d in densities:
        if not 0 < d < 1000:
            ap.error(f"--densities: {d:g} kg/m^3; allowed 0 < density < 1000 (a floating box)")
    if not a.t_end > TAIL:
        ap.error(f"--t-end: {a.t_end:g} s; allowed > {TAIL:g} s (the draft is the mean of the last {TAIL:g} s)")
    runs = earlier("floating").get("runs", {})  # a partial rerun keeps the others
    for res in resolutions:
        for solver in solvers:
            for d in densities:
                key = f"{solver}/{res}/{d:g}"
                runs[key] = one(solver, d, a.start, a.t_end, res)
                r = runs[key]
                print(f"{key}: draft error {r['draft_error']:+.4f}, periods {np.round(r['periods_s'], 3)} "
                      f"(squeeze {r['period_squeeze_s']:.3f}), ratios {np.round(r['amplitude_ratios'][:4], 2)}, "
                      f"wall {r['wall_s']:.0f} s", flush=True)
                write("floating", {"depth_m": DEPTH, "tail_s": TAIL, "runs": runs})
    figure(runs, RESULTS / "floating.png")
    print("\n".join(table(runs)))


if __name__ == "__main__":
    main()
