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
