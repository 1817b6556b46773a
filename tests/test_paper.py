"""The paper's numbers and figures from results files (plungerjax/paper.py, plots.py)."""

import json

import jax.numpy as jnp
import numpy as np
import pytest

import plungerjax as pj
from plungerjax.cli import main
from plungerjax.io import BodySeries, Diagnostics, GaugeSeries, Result
from plungerjax.paper import figure_scene, flow_numbers, run_case
from plungerjax.scene import G


def _descent(scene, speed):
    """A box falling freely to the water, then at `speed` to the bottom (a synthetic record)."""
    plan = pj.plan(scene, "hydrostatic", resolution="coarse")
    t = np.arange(0, 1.0, 0.001)
    z0, h = scene.water.depth + scene.box.start, scene.water.depth
    t_in = np.sqrt(2 * scene.box.start / G)
    z = np.where(t < t_in, z0 - G * t**2 / 2, np.maximum(h - speed * (t - t_in), 0.0))
    w = np.where(t < t_in, -G * t, np.where(z > 0, -speed, 0.0))
    t_stop = t_in + h / speed
    j = lambda a: jnp.asarray(a)
    body = BodySeries(time=j(t), z=j(z), w=j(w), forces=j(np.zeros((t.size, 4))), t_stop=j(t_stop))
    gauges = GaugeSeries(time=j(t), eta=j(np.zeros((t.size, 2))), x=j([0.4, 0.85]))
    return Result(gauges=gauges, body=body, diagnostics=Diagnostics(time=j(t), water_volume=j(t * 0), extra={}),
                  fields={}, field_time=j([]), scene=scene, plan=plan, solver="hydrostatic")


def test_reynolds_and_froude_of_a_known_descent():
    """Re = V L / nu and Fr = V / sqrt(g h) with V the mean speed through the water: for a
    box that meets the water at the free-fall time and then sinks at 0.4 m/s."""
    scene = pj.from_name("L10H10P3")
    n = flow_numbers(_descent(scene, 0.4))
    assert n["entry_time"] == pytest.approx(np.sqrt(2 * 0.03 / G), abs=1e-3)
    assert n["mean_speed_in_water"] == pytest.approx(0.4, rel=2e-3)
    assert n["reynolds"] == pytest.approx(0.4 * 0.1 / 1e-6, rel=2e-3)
    assert n["froude"] == pytest.approx(0.4 / np.sqrt(G * 0.1), rel=2e-3)
    assert n["entry_speed"] == pytest.approx(np.sqrt(2 * G * 0.03), rel=0.02)


def test_a_box_held_above_the_bottom_is_at_rest_when_it_stops_moving():
    """No bottom stop (t_stop = -1, as an SPH box on trapped particles): the rest time is
    when its speed falls under 1 cm/s for good, and Re, Fr use it."""
    from plungerjax.paper import rest_time

    scene = pj.from_name("L10H10P3")
    r = _descent(scene, 0.4)
    z = np.maximum(np.asarray(r.body.z), 0.009)
    w = np.where(z > 0.009, np.asarray(r.body.w), 0.0)
    t_hold = float(np.asarray(r.body.time)[np.argmax(z <= 0.009)])
    body = r.body.__class__(time=r.body.time, z=jnp.asarray(z), w=jnp.asarray(w), forces=r.body.forces,
                            t_stop=jnp.asarray(-1.0))
    held = eqx_replace(r, body=body)
    assert rest_time(held) == pytest.approx(t_hold, abs=2e-3)
    assert flow_numbers(held)["mean_speed_in_water"] == pytest.approx((0.1 - 0.009) / (t_hold - np.sqrt(0.06 / G)),
                                                                      rel=5e-3)


def eqx_replace(result, **fields):
    import equinox as eqx

    return eqx.tree_at(lambda r: [getattr(r, k) for k in fields], result, list(fields.values()))


def test_frames_add_snapshots_and_bad_frames_are_refused():
    s = figure_scene("II", "coarse", 0.4, frames=0.1)
    assert s.run.snapshots == (0.0, 0.1, 0.2, 0.3, 0.32, 0.4)
    with pytest.raises(pj.SceneError, match="frames"):
        figure_scene("II", "coarse", 0.4, frames=0.0)


@pytest.mark.slow  # 77 s: beyond CI's budget since 2026-12-14 (the notebooks run the same face forces)
def test_grid_face_forces_balance_the_solvers_fluid_force_and_figures_are_written(tmp_path, capsys):
    """Case II, coarse grid, 0.24 s (box in mid-water): the bottom-minus-top pressure force
    of the per-face integrals is the fluid force the solver applied in that step (2%: the
    solver's is the secant over the step); then
    `plungerjax figures` writes every figure, the animation and the numbers."""
    out = tmp_path / "res"
    r = run_case("L10H10P3", "rans", resolution="coarse", t_end=0.24, frames=0.08, out=out)
    h5 = out / "L10H10P3-rans.h5"
    written = h5.stat().st_mtime_ns
    again = run_case("L10H10P3", "rans", resolution="coarse", t_end=0.24, frames=0.08, out=out)
    assert h5.stat().st_mtime_ns == written and again.plan == r.plan  # the same run: read back, not rerun
    from plungerjax.paper import face_forces

    f = face_forces(r, t=0.24)
    k = int(np.argmin(np.abs(np.asarray(r.body.time) - 0.24)))
    fluid = float(r.body.forces[k, 0])
    print(f"faces {f}, solver fluid force {fluid:.2f} N/m")
    assert fluid > 30.0  # the box is decelerating in the water
    assert (f["bottom"]["normal"] - f["top"]["normal"]) == pytest.approx(fluid, rel=0.02)
    assert abs(f["front"]["normal"]) < f["bottom"]["normal"]
    assert main(["figures", str(out / "L10H10P3-rans.h5"), "--out", str(tmp_path / "fig")]) == 0
    names = {p.name for p in (tmp_path / "fig").iterdir()}
    for stem in ("displacement", "gauges", "surface", "flow", "turbulence"):
        assert f"L10H10P3-{stem}.png" in names
    assert "L10H10P3.gif" in names and "L10H10P3-numbers.md" in names
    numbers = json.loads((tmp_path / "fig" / "L10H10P3-numbers.json").read_text())
    assert numbers[0]["solver"] == "rans" and numbers[0]["gauges"]["0.4"]["arrival_time"] > 0
    assert main(["figures", str(tmp_path / "missing.h5")]) == 1
    assert "FILE" in capsys.readouterr().err


def test_figures_leave_the_backend_alone_and_cannot_be_misread(tmp_path):
    """Plotting never switches matplotlib's backend (a notebook keeps its inline display);
    a label names the spacing in words, not a bare preset a reader could take for the
    paper's result; the gauge comparison draws the paper's reported heights."""
    import matplotlib

    import plungerjax as pj
    from plungerjax import plots

    before = matplotlib.get_backend()
    scene = pj.from_name("L10H10P3")
    result = pj.simulate(scene, "hydrostatic", plan=pj.plan(scene, "hydrostatic", resolution="coarse", t_end=0.2),
                         progress=False)
    fig_path = tmp_path / "g.png"
    plots.plot_gauge_comparison([result], fig_path)
    assert fig_path.stat().st_size > 10_000 and matplotlib.get_backend() == before
    assert plots.resolution_text(pj.plan(scene, "rans", resolution="paper")) == "paper grid (dx 5 mm, dz 2.5 mm)"
    assert plots.resolution_text(pj.plan(scene, "sph", resolution="paper")) == "paper particles (dp 4 mm)"
    import matplotlib.pyplot as plt

    fig, axs = plots._pyplot().subplots(1, 1)
    assert fig not in map(plt.figure, plt.get_fignums())  # pyplot never knew the figure


def test_plots_draw_into_the_callers_axes_and_return_the_figure(tmp_path):
    """A plot function given `ax=` draws into the caller's figure (other panels left alone)
    and returns it, writing no file unless given a path; the wrong number of Axes is a
    clear error; the calibration history plot follows the same contract."""
    import matplotlib
    from matplotlib.figure import Figure

    import plungerjax as pj
    from plungerjax import plots
    from plungerjax.calibrate import Calibration, plot_history

    before = matplotlib.get_backend()
    scene = pj.from_name("L10H10P3")
    result = pj.simulate(scene, "hydrostatic", plan=pj.plan(scene, "hydrostatic", resolution="coarse", t_end=0.1),
                         progress=False)
    mine = Figure(figsize=(8, 6))
    axs = mine.subplots(2, 2)
    assert plots.plot_gauge_comparison([result], ax=axs[:, 0]) is mine
    assert plots.plot_displacement([result], ax=axs[0, 1]) is mine
    assert len(axs[0, 0].lines) >= 2 and axs[0, 1].lines and not axs[1, 1].lines
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match=r"ax: 1 Axes given, allowed exactly 2"):
        plots.plot_result(result, ax=axs[1, 1])
    fig = plots.plot_result(result, tmp_path / "r.png")
    assert isinstance(fig, Figure) and (tmp_path / "r.png").stat().st_size > 10_000
    fit = Calibration(values={"friction": 0.4}, history={"loss": [2.0, 1.0], "friction": [0.2, 0.4]},
                      gradient={"friction": 0.0}, result=result, loss=1.0, iterations=1, wall_s=0.0, stopped="test")
    fig = plot_history(fit, truth={"friction": 0.66})
    assert isinstance(fig, Figure) and len(fig.axes) == 2 and matplotlib.get_backend() == before
