"""Figures made from a results file (never from live state).

Each `plot_*` function draws into the caller's Axes (`ax=`) or a new matplotlib Figure
on its own canvas, returns the Figure, and writes it as a PNG (atomically) when given a
path: matplotlib's backend and pyplot's state are never touched (`_Figures`), so a
notebook keeps its inline display. Labels say the spacing of a run in words ("paper grid (dx 5 mm, dz 2.5 mm)"), and
the gauge comparison draws the paper's reported heights where it gives them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .choices import SOLVERS
from .io import snapshot_index as _snapshot_index
from .paper import PAPER
from .solver import planning


def plot_result(result, path=None, *, ax=None):
    """Box trajectory and gauge records of one run; `ax`: two Axes (box, gauges)."""
    fig, axs = _panels(ax, (2, 1), (7, 6), sharex=True)
    ax_b, ax_g = axs[:, 0]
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
    fig.suptitle(f"{result.scene.name}: {result.solver} solver, {resolution_text(result.plan)}")
    return _finish(fig, path)


def _panels(ax, shape: tuple[int, int], figsize, **kw):
    """(figure, axes of `shape` as a 2-D array): the caller's (`ax`: one Axes or a sequence of
    shape[0] * shape[1] of them, in row order; the figure is theirs) or a new figure's."""
    if ax is None:
        return _pyplot().subplots(*shape, figsize=figsize, squeeze=False, constrained_layout=True, **kw)
    axs = np.asarray(ax, dtype=object)
    if axs.size != shape[0] * shape[1]:
        raise ValueError(f"ax: {axs.size} Axes given, allowed exactly {shape[0] * shape[1]} "
                         f"(this figure draws {shape[0]} x {shape[1]} panels)")
    return axs.flat[0].figure, axs.reshape(shape)


def _finish(fig, path):
    """The figure, written as a PNG to `path` (atomically) when one is given."""
    if path is not None:
        _save(fig, path)
    return fig


def _save(fig, path) -> Path:
    """Write a figure as PNG atomically."""
    from .io import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    return path


def plot_snapshot(result, path=None, t: float = 0.32, *, ax=None):
    """Free surface (F = 1/2), box and pressure at the snapshot nearest t (paper Figs. 2a, 6a, 10a)."""
    times = np.asarray(result.field_time)
    k = int(np.argmin(np.abs(times - t)))
    fig, axs = _panels(ax, (1, 1), (9, 3.2))
    ax = axs[0, 0]
    if "F" not in result.fields:
        return _plot_particles(result, path, k, fig, ax)
    F = np.asarray(result.fields["F"][k])
    x, z = _cell_centres(result.plan)
    if "p" in result.fields:
        pm = np.ma.masked_where(F < 0.25, np.asarray(result.fields["p"][k]))
        im = ax.pcolormesh(x, z, pm.T, shading="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, label="pressure [Pa]")
    ax.contour(x, z, F.T, levels=[0.5], colors="k", linewidths=1.2)
    _draw_box(ax, result, float(times[k]))
    _frame_axes(ax, result, min(result.plan.length, 1.0))
    ax.set_title(f"{result.scene.name}, {result.solver}: t = {times[k]:.2f} s")
    return _finish(fig, path)


def _plot_particles(result, path, k, fig, ax):
    """The SPH snapshot: water particles coloured by pressure, and the box."""
    times = np.asarray(result.field_time)
    x, z, p = (np.asarray(result.fields[n][k]) for n in ("x", "z", "p"))
    lo, hi = np.percentile(p, [2, 98])
    im = ax.scatter(x, z, c=p, s=2.0, cmap="viridis", vmin=lo, vmax=hi, linewidths=0)
    fig.colorbar(im, ax=ax, label="pressure [Pa]")
    _draw_box(ax, result, float(times[k]))
    _frame_axes(ax, result, min(result.plan.length, 1.0))
    ax.set_title(f"{result.scene.name}, {result.solver}: t = {times[k]:.2f} s")
    return _finish(fig, path)


def _lines_along(values: dict, name: str, axes_names) -> list:
    """Member indices of each line along axis `name`: the members that share the values
    of the other swept axes. In a zipped sweep of several axes no two do: one group, drawn
    as points only."""
    others = [n for n in axes_names if n != name]
    keys = [tuple(float(values[o][i]) for o in others) for i in range(len(values[name]))]
    groups: dict = {}
    for i, key in enumerate(keys):
        groups.setdefault(key, []).append(i)
    if others and all(len(m) == 1 for m in groups.values()):
        return [np.arange(len(keys))]
    return [np.asarray(m) for m in groups.values()]


def plot_sweep(sweeps, path=None, *, ax=None):
    """Leading-wave height / depth and arrival time at each gauge against each swept
    parameter; several sweeps (e.g. grid and SPH of the same axes) overlaid. `ax`: 2 x n
    Axes (height row, arrival row; a column per swept parameter)."""
    from .sweep import UNITS, leading_waves

    sweeps = list(sweeps)
    axes_names = [n for n in sweeps[0].values if len(np.unique(sweeps[0].values[n])) > 1] or list(sweeps[0].values)
    x_g = np.asarray(sweeps[0].result.gauges.x)
    fig, axs = _panels(ax, (2, len(axes_names)), (4.2 * len(axes_names), 6.5))
    markers = ("o", "s", "^", "D")
    for j, name in enumerate(axes_names):
        for k, sw in enumerate(sweeps):
            lw = leading_waves(sw)
            v = np.asarray(sw.values[name])
            lines = _lines_along(sw.values, name, axes_names)
            zipped = len(lines) == 1 and len(axes_names) > 1
            for n, members in enumerate(lines):
                order = members[np.argsort(v[members], kind="stable")]
                for g, x in enumerate(x_g):
                    line = ("-" if k == 0 else "--") if len(order) > 1 and not zipped else ""
                    style = dict(marker=markers[k % len(markers)], ms=4, ls=line, color=f"C{g}", lw=1.0,
                                 label=f"{sw.result.solver}, x = {x:.2f} m" if n == 0 else None)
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
    return _finish(fig, path)


# ------------------------------------------------------------ the paper's figures
#
# Each takes the results of one case from one or more solvers (grid and SPH overlaid or
# side by side) and writes one PNG. `paper_figures` writes the whole set for a case.

MODEL_NAMES = {name: planning(name).TITLE for name in SOLVERS}
MODEL_STYLE = dict(zip(SOLVERS, (dict(color="tab:blue", ls="-"), dict(color="tab:orange", ls="--"),
                                 dict(color="tab:green", ls=":"))))  # in the registry's order
FLOW_TIMES = (0.2, 0.4, 0.6, 0.8)  # [s] the paper's pressure/velocity and turbulence figures
SURFACE_TIME = 0.32  # [s] the paper's free-surface snapshots (Figs. 2a, 6a, 10a)
FLOW_WINDOW = 0.6  # [m] the figures show the flume up to this distance from the end wall


class _Figures:
    """Backend-free figures: a matplotlib Figure on its own Agg canvas. Plotting never calls
    matplotlib.use nor touches pyplot's state, so a notebook keeps its inline display."""

    @staticmethod
    def subplots(*args, figsize=None, constrained_layout=False, dpi=None, **kw):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize, dpi=dpi, layout="constrained" if constrained_layout else None)
        FigureCanvasAgg(fig)
        return fig, fig.subplots(*args, **kw)

    @staticmethod
    def close(fig) -> None:  # nothing to release: pyplot never knew the figure
        pass


def _pyplot():
    return _Figures


def resolution_text(plan) -> str:
    """The spacing a run used, in words a reader cannot take for the paper's result:
    'paper grid (dx 5 mm, dz 2.5 mm)', 'coarse particles (dp 8 mm)'."""
    if plan.dp:  # particles (a grid plans dp = 0)
        return f"{plan.resolution} particles (dp {plan.dp * 1e3:.3g} mm)"
    if plan.dx:
        return f"{plan.resolution} grid (dx {plan.dx * 1e3:.3g} mm, dz {plan.dz * 1e3:.3g} mm)"
    return plan.resolution


def _label(result) -> str:
    return f"{MODEL_NAMES.get(result.solver, result.solver)}, {resolution_text(result.plan)}"


def _box_bottom(result, t: float) -> float:
    return float(np.interp(t, np.asarray(result.body.time), np.asarray(result.body.z)))


def _draw_box(ax, result, t: float) -> None:
    import matplotlib.patches

    box = result.scene.box
    if box is not None:
        ax.add_patch(matplotlib.patches.Rectangle((0, _box_bottom(result, t)), box.length, box.height,
                                                  facecolor="0.55", edgecolor="k", lw=0.8, zorder=5))


def _cell_centres(plan):
    return (np.arange(plan.nx) + 0.5) * plan.dx, (np.arange(plan.nz) + 0.5) * plan.dz


def _frame_axes(ax, result, x_max: float) -> None:
    ax.set_xlim(0, x_max)
    ax.set_ylim(0, result.plan.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x from the end wall [m]")
    ax.set_ylabel("z [m]")


def plot_displacement(results, path=None, *, ax=None):
    """Box bottom against time, the models overlaid (paper Figs. 2b, 6b, 10b)."""
    fig, axs = _panels(ax, (1, 1), (7, 3.8))
    ax = axs[0, 0]
    first = results[0]
    for r in results:
        ax.plot(np.asarray(r.body.time), 100 * np.asarray(r.body.z), label=_label(r), **MODEL_STYLE.get(r.solver, {}))
        if float(r.body.t_stop) >= 0:
            ax.axvline(float(r.body.t_stop), lw=0.8, color=MODEL_STYLE.get(r.solver, {}).get("color", "k"), ls=":")
    ax.axhline(100 * first.scene.water.depth, color="0.4", ls=":", lw=1, label="still-water level")
    ax.set_xlabel("time since release [s]")
    ax.set_ylabel("box bottom above the flume bottom [cm]")
    ax.set_title(f"{first.scene.name}: box displacement (dotted verticals: bottom stop)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def plot_gauge_comparison(results, path=None, *, ax=None):
    """eta(t) at each gauge, the models overlaid (paper Figs. 3, 7, 13); `ax`: one Axes a gauge."""
    from .gauges import leading_wave

    x_g = np.asarray(results[0].gauges.x)
    fig, axs = _panels(ax, (len(x_g), 1), (7, 2.6 * len(x_g)), sharex=True)
    for g, x in enumerate(x_g):
        ax = axs[g, 0]
        for r in results:
            t, eta = np.asarray(r.gauges.time), np.asarray(r.gauges.eta[:, g])
            H, _, _ = leading_wave(t, eta, r.scene.water.depth)
            ax.plot(t, 100 * eta, label=f"{_label(r)}: H/h = {H:.2f}", **MODEL_STYLE.get(r.solver, {}))
        reported = PAPER.get(results[0].scene.name, {}).get("H_over_h", {}).get(round(float(x), 2))
        if reported is not None:  # the paper's leading-wave height, as its crest level
            ax.axhline(100 * reported * results[0].scene.water.depth, color="k", ls=":", lw=1,
                       label=f"paper (Yim et al. 2008): H/h = {reported:.2f}")
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylabel(r"$\eta$ [cm]")
        ax.set_title(f"x = {x:.2f} m", fontsize=9, loc="left")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axs[-1, 0].set_xlabel("time since release [s]")
    fig.suptitle(f"{results[0].scene.name}: free-surface elevation at the gauges")
    return _finish(fig, path)


def _draw_surface(ax, r, k, color="tab:blue", x_max: float = 1.0) -> None:
    """Water of one snapshot: the grid's F >= 1/2 region, or the SPH particles."""
    if "F" in r.fields:
        x, z = _cell_centres(r.plan)
        F = np.asarray(r.fields["F"][k])
        ax.contourf(x, z, F.T, levels=[0.5, 1.5], colors=[color], alpha=0.55)
        ax.contour(x, z, F.T, levels=[0.5], colors="k", linewidths=0.8)
    else:
        ax.scatter(np.asarray(r.fields["x"][k]), np.asarray(r.fields["z"][k]), color=color, linewidths=0,
                   s=_particle_size(ax, ax.figure, x_max, r.plan.dp))


def plot_free_surfaces(results, path=None, t: float = SURFACE_TIME, *, ax=None):
    """The free surface and box of each model at t (paper Figs. 2a, 6a, 10a); `ax`: one Axes a model."""
    fig, axs = _panels(ax, (len(results), 1), (9, 2.3 * len(results) + 0.4))
    for ax, r in zip(axs[:, 0], results):
        k = _snapshot_index(r, t)
        if k is None:
            ax.text(0.5, 0.5, f"no snapshot at t = {t} s", transform=ax.transAxes, ha="center")
        else:
            _draw_surface(ax, r, k, color=MODEL_STYLE.get(r.solver, {}).get("color", "tab:blue"),
                          x_max=min(r.plan.length, 1.0))
            _draw_box(ax, r, float(np.asarray(r.field_time)[k]))
        ax.axhline(r.scene.water.depth, color="0.4", ls=":", lw=0.8)
        _frame_axes(ax, r, min(r.plan.length, 1.0))
        ax.set_title(f"{_label(r)}: t = {t:.2f} s", fontsize=9, loc="left")
    fig.suptitle(f"{results[0].scene.name}: free surface and box")
    return _finish(fig, path)


def _binned_velocity(x, z, u, w, spacing, x_max, height):
    """Particle velocities averaged on a lattice of `spacing` (for arrows comparable to the grid's)."""
    nx, nz = int(np.ceil(x_max / spacing)), int(np.ceil(height / spacing))
    i = np.clip((x / spacing).astype(int), 0, nx - 1)
    j = np.clip((z / spacing).astype(int), 0, nz - 1)
    keep = x < x_max
    n = np.zeros((nx, nz))
    su, sw = np.zeros((nx, nz)), np.zeros((nx, nz))
    np.add.at(n, (i[keep], j[keep]), 1)
    np.add.at(su, (i[keep], j[keep]), u[keep])
    np.add.at(sw, (i[keep], j[keep]), w[keep])
    xc, zc = (np.arange(nx) + 0.5) * spacing, (np.arange(nz) + 0.5) * spacing
    with np.errstate(invalid="ignore", divide="ignore"):
        ub, wb = np.where(n > 0, su / n, np.nan), np.where(n > 0, sw / n, np.nan)
    return xc, zc, ub, wb


ARROW_SPACING = 0.02  # [m] velocity arrows on this lattice, both models


def _flow_panel(ax, r, k, norm, cmap, x_max):
    """Pressure (colour) and velocity (arrows) of one snapshot; returns the mappable."""
    f = r.fields
    if "F" in f:
        x, z = _cell_centres(r.plan)
        F = np.asarray(f["F"][k])
        p = np.ma.masked_where(F < 0.5, np.asarray(f["p"][k]))
        im = ax.pcolormesh(x, z, p.T, shading="auto", cmap=cmap, norm=norm)
        ax.contour(x, z, F.T, levels=[0.5], colors="k", linewidths=0.7)
        step_x = max(1, int(round(ARROW_SPACING / r.plan.dx)))
        step_z = max(1, int(round(ARROW_SPACING / r.plan.dz)))
        u = np.where(F >= 0.5, np.asarray(f["u"][k]), np.nan)[::step_x, ::step_z]
        w = np.where(F >= 0.5, np.asarray(f["w"][k]), np.nan)[::step_x, ::step_z]
        X, Z = np.meshgrid(x[::step_x], z[::step_z], indexing="ij")
    else:
        xp, zp = np.asarray(f["x"][k]), np.asarray(f["z"][k])
        size = _particle_size(ax, ax.figure, x_max, r.plan.dp)
        im = ax.scatter(xp, zp, c=np.asarray(f["p"][k]), s=size, cmap=cmap, norm=norm, linewidths=0)
        xc, zc, u, w = _binned_velocity(xp, zp, np.asarray(f["u"][k]), np.asarray(f["w"][k]), ARROW_SPACING,
                                        x_max, r.plan.height)
        X, Z = np.meshgrid(xc, zc, indexing="ij")
    keep = X < x_max
    ax.quiver(X[keep], Z[keep], u[keep], w[keep], angles="xy", scale_units="xy", scale=10.0, width=0.002,
              color="k")
    _draw_box(ax, r, float(np.asarray(r.field_time)[k]))
    return im


def pressure_range(results) -> tuple[float, float]:
    """The pressure colour range [Pa] of a case: 0 to twice the hydrostatic pressure at the
    bottom, 2 rho g h (the slamming peaks under the box go past it: the colour bar says so),
    one scale for every model and time."""
    from .scene import RHO_WATER, G

    return 0.0, 2.0 * RHO_WATER * G * results[0].scene.water.depth


def _particle_size(ax, fig, x_max: float, dp: float) -> float:
    """Marker area [pt^2] of a particle dp wide on these axes."""
    width_pt = ax.get_position().width * fig.get_figwidth() * 72.0
    return max(0.3, (0.9 * dp * width_pt / x_max) ** 2)


def plot_flow(results, path=None, times=FLOW_TIMES, *, ax=None):
    """Pressure contours and velocity vectors at `times`, one column per model, one colour
    scale for the case (paper Figs. 4, 5, 8, 9, 11, 12). Arrows: 0.1 m/s per cm. `ax`:
    len(times) x len(results) Axes."""
    import matplotlib.colors

    norm = matplotlib.colors.Normalize(*pressure_range(results))
    fig, axs = _panels(ax, (len(times), len(results)), (5.2 * len(results), 2.0 * len(times) + 0.8))
    im = None
    for j, r in enumerate(results):
        x_max = min(r.plan.length, FLOW_WINDOW)
        for i, t in enumerate(times):
            ax = axs[i, j]
            k = _snapshot_index(r, t)
            if k is None:
                ax.text(0.5, 0.5, f"no snapshot at t = {t} s", transform=ax.transAxes, ha="center")
            else:
                im = _flow_panel(ax, r, k, norm, "viridis", x_max)
            _frame_axes(ax, r, x_max)
            ax.set_title(f"{_label(r)}: t = {t:.1f} s", fontsize=8, loc="left")
    if im is not None:
        fig.colorbar(im, ax=axs, label="pressure [Pa]", shrink=0.6, extend="max")
    fig.suptitle(f"{results[0].scene.name}: pressure and velocity (arrow 1 cm = 0.1 m/s)")
    return _finish(fig, path)


def turbulence_intensity(k):
    """sqrt(2 k / 3) [m/s]: the rms of one velocity component in isotropic turbulence
    (our reading of the paper's "turbulence intensity (m/s)", Fig. 14)."""
    return np.sqrt(2.0 * np.maximum(np.asarray(k), 0.0) / 3.0)


def plot_turbulence(result, path=None, times=FLOW_TIMES, *, ax=None):
    """Turbulence intensity of the grid model at `times`, one colour scale (paper Fig. 14);
    `ax`: one Axes a time."""
    import matplotlib.colors

    if "k" not in result.fields:
        raise ValueError(f"plot_turbulence: the {result.solver} results carry no k field (grid solver only)")
    x, z = _cell_centres(result.plan)
    ks = [_snapshot_index(result, t) for t in times]
    ti = {k: np.ma.masked_where(np.asarray(result.fields["F"][k]) < 0.5, turbulence_intensity(result.fields["k"][k]))
          for k in ks if k is not None}
    hi = max([float(v.max()) for v in ti.values() if v.count()] + [1e-6])
    norm = matplotlib.colors.Normalize(0.0, hi)
    x_max = min(result.plan.length, FLOW_WINDOW)
    fig, axs = _panels(ax, (len(times), 1), (6.5, 2.0 * len(times) + 0.8))
    im = None
    for ax, t, k in zip(axs[:, 0], times, ks):
        if k is None:
            ax.text(0.5, 0.5, f"no snapshot at t = {t} s", transform=ax.transAxes, ha="center")
        else:
            im = ax.pcolormesh(x, z, ti[k].T, shading="auto", cmap="magma", norm=norm)
            ax.contour(x, z, np.asarray(result.fields["F"][k]).T, levels=[0.5], colors="w", linewidths=0.7)
            _draw_box(ax, result, float(np.asarray(result.field_time)[k]))
        _frame_axes(ax, result, x_max)
        ax.set_title(f"t = {t:.1f} s", fontsize=8, loc="left")
    if im is not None:
        fig.colorbar(im, ax=axs, label=r"turbulence intensity $\sqrt{2k/3}$ [m/s]", shrink=0.6)
    fig.suptitle(f"{result.scene.name}: turbulence intensity, {_label(result)}")
    return _finish(fig, path)


def animate(results, path, fps: int = 8, dpi: int = 70) -> Path:
    """GIF of the free surface and box of each model through the snapshots (written atomically)."""
    from PIL import Image

    from .io import atomic_path

    plt = _pyplot()
    times = np.asarray(results[0].field_time)
    if times.size < 2:
        raise ValueError(f"animate: {results[0].scene.name} has {times.size} snapshot(s); "
                         "run with --frames DT for an animation")
    fig, axs = plt.subplots(len(results), 1, figsize=(8, 2.1 * len(results) + 0.4), squeeze=False,
                            constrained_layout=True, dpi=dpi)
    frames = []
    for t in times:
        for ax, r in zip(axs[:, 0], results):
            ax.clear()
            k = _snapshot_index(r, t)
            if k is not None:
                _draw_surface(ax, r, k, color=MODEL_STYLE.get(r.solver, {}).get("color", "tab:blue"),
                              x_max=min(r.plan.length, 1.0))
                _draw_box(ax, r, float(np.asarray(r.field_time)[k]))
            _frame_axes(ax, r, min(r.plan.length, 1.0))
            ax.set_title(f"{_label(r)}: t = {t:.2f} s", fontsize=8, loc="left")
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[..., :3]).convert("P", palette=Image.Palette.ADAPTIVE, colors=64))
    plt.close(fig)
    path = Path(path)
    with atomic_path(path) as tmp:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:], duration=int(1000 / fps),
                       loop=0, optimize=True)
    return path


def _n_frames(result) -> int:
    """Snapshots besides the paper's figure times (frames asked for with --frames)."""
    paper = np.asarray((*FLOW_TIMES, SURFACE_TIME))
    times = np.asarray(result.field_time)
    return int(sum(np.min(np.abs(paper - t)) > 1e-6 for t in times))


def paper_figures(results, out, animation: bool = True) -> list[Path]:
    """Every figure of the paper for one case from the results of one or more models:
    displacement, gauges, free surface at 0.32 s, pressure/velocity, turbulence (grid),
    and the animation (when the runs carry frames). Returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = sorted(results, key=lambda r: SOLVERS.index(r.solver))
    names = {r.scene.name for r in results}
    if len(names) != 1:
        raise ValueError(f"paper_figures: results of one case expected, got {sorted(names)}")
    name = names.pop()
    paths = []

    def written(plot, data, stem):
        paths.append(out / f"{stem}.png")
        plot(data, paths[-1])

    written(plot_displacement, results, f"{name}-displacement")
    written(plot_gauge_comparison, results, f"{name}-gauges")
    with_fields = [r for r in results if r.fields]
    if with_fields:
        written(plot_free_surfaces, with_fields, f"{name}-surface")
        written(plot_flow, with_fields, f"{name}-flow")
        for r in with_fields:
            if "k" in r.fields:
                written(plot_turbulence, r, f"{name}-turbulence")
        if animation and all(_n_frames(r) >= 4 for r in with_fields):
            paths.append(animate(with_fields, out / f"{name}.gif"))
    return paths
