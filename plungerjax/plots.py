"""Figures made from a results file (never from live state)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_result(result, path) -> Path:
    """Box trajectory and gauge records of one run, as a PNG (written atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_b, ax_g) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, constrained_layout=True)
    t = np.asarray(result.body.time)
    ax_b.plot(t, 100 * np.asarray(result.body.z), color="k", label="box bottom")
    if result.scene.water.column is None:
        ax_b.axhline(100 * result.scene.water.depth, color="tab:blue", ls=":", lw=1, label="still-water level")
    if float(result.body.t_stop) >= 0:
        ax_b.axvline(float(result.body.t_stop), color="tab:red", ls="--", lw=1,
                     label=f"stop, t = {float(result.body.t_stop):.3f} s")
    ax_b.set_ylabel("box bottom above flume bottom [cm]")
    ax_b.legend(loc="upper right", fontsize=8)
    for i, x in enumerate(np.asarray(result.gauges.x)):
        ax_g.plot(np.asarray(result.gauges.time), 100 * np.asarray(result.gauges.eta[:, i]), label=f"x = {x:.2f} m")
    ax_g.set_xlabel("time since release [s]")
    ax_g.set_ylabel(r"$\eta$ above SWL [cm]")
    ax_g.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{result.scene.name}: {result.solver} solver, {result.plan.resolution} resolution")
    return _save(fig, path)


def _save(fig, path) -> Path:
    """Write a figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    from .io import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return path


def plot_snapshot(result, path, t: float = 0.32) -> Path:
    """Free surface (F = 1/2), box and pressure at the snapshot nearest t (paper Figs. 2a, 6a, 10a)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = np.asarray(result.field_time)
    k = int(np.argmin(np.abs(times - t)))
    plan = result.plan
    if "F" not in result.fields:
        return _plot_particles(result, path, k)
    F = np.asarray(result.fields["F"][k])
    p = np.asarray(result.fields["p"][k]) if "p" in result.fields else None
    x = (np.arange(plan.nx) + 0.5) * plan.dx
    z = (np.arange(plan.nz) + 0.5) * plan.dz
    fig, ax = plt.subplots(figsize=(9, 3.2), constrained_layout=True)
    if p is not None:
        pm = np.ma.masked_where(F < 0.25, p)
        im = ax.pcolormesh(x, z, pm.T, shading="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, label="pressure [Pa]")
    ax.contour(x, z, F.T, levels=[0.5], colors="k", linewidths=1.2)
    box = result.scene.box
    if box is not None:
        zb = float(np.interp(times[k], np.asarray(result.body.time), np.asarray(result.body.z)))
        ax.add_patch(matplotlib.patches.Rectangle((0, zb), box.length, box.height, color="0.5", alpha=0.8))
    ax.set_xlim(0, min(plan.length, 1.0))
    ax.set_ylim(0, plan.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x from the end wall [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"{result.scene.name}, {result.solver}: t = {times[k]:.2f} s")
    return _save(fig, path)


def _plot_particles(result, path, k) -> Path:
    """The SPH snapshot: water particles coloured by pressure, and the box."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = np.asarray(result.field_time)
    plan = result.plan
    x, z, p = (np.asarray(result.fields[n][k]) for n in ("x", "z", "p"))
    fig, ax = plt.subplots(figsize=(9, 3.2), constrained_layout=True)
    lo, hi = np.percentile(p, [2, 98])
    im = ax.scatter(x, z, c=p, s=2.0, cmap="viridis", vmin=lo, vmax=hi, linewidths=0)
    fig.colorbar(im, ax=ax, label="pressure [Pa]")
    box = result.scene.box
    if box is not None:
        zb = float(np.interp(times[k], np.asarray(result.body.time), np.asarray(result.body.z)))
        ax.add_patch(matplotlib.patches.Rectangle((0, zb), box.length, box.height, color="0.5", alpha=0.8))
    ax.set_xlim(0, min(plan.length, 1.0))
    ax.set_ylim(0, plan.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x from the end wall [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"{result.scene.name}, {result.solver}: t = {times[k]:.2f} s")
    return _save(fig, path)


def plot_sweep(sweeps, path) -> Path:
    """Leading-wave height / depth and arrival time at each gauge against each swept
    parameter; several sweeps (e.g. grid and SPH of the same axes) overlaid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .sweep import UNITS, leading_waves

    sweeps = list(sweeps)
    axes_names = [n for n in sweeps[0].values if len(np.unique(sweeps[0].values[n])) > 1] or list(sweeps[0].values)
    x_g = np.asarray(sweeps[0].result.gauges.x)
    fig, axs = plt.subplots(2, len(axes_names), figsize=(4.2 * len(axes_names), 6.5), squeeze=False,
                            constrained_layout=True)
    markers = ("o", "s", "^", "D")
    for j, name in enumerate(axes_names):
        for k, sw in enumerate(sweeps):
            lw = leading_waves(sw)
            v = np.asarray(sw.values[name])
            order = np.argsort(v, kind="stable")
            for g, x in enumerate(x_g):
                style = dict(marker=markers[k % len(markers)], ms=4, ls="-" if k == 0 else "--", color=f"C{g}",
                             label=f"{sw.result.solver}, x = {x:.2f} m")
                axs[0, j].plot(v[order], lw["height"][order, g], **style)
                axs[1, j].plot(v[order], lw["arrival"][order, g], **style)
        unit = UNITS[name]
        axs[1, j].set_xlabel(f"{name} [{unit}]" if unit != "1" else f"{name} [-]")
        axs[0, j].set_ylabel("leading crest / depth [-]")
        axs[1, j].set_ylabel("arrival time [s]")
        axs[0, j].grid(alpha=0.3)
        axs[1, j].grid(alpha=0.3)
    axs[0, 0].legend(fontsize=7)
    fig.suptitle(f"{sweeps[0].result.scene.name}: sweep of {', '.join(axes_names)} "
                 f"({sweeps[0].result.plan.resolution}, {sweeps[0].n} members)")
    return _save(fig, path)
