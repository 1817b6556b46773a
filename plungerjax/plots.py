"""Figures made from a results file (never from live state)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_result(result, path) -> Path:
    """Box trajectory and gauge records of one run, as a PNG (written atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .io import atomic_path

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
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return path
