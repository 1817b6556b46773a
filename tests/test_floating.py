"""A floating box must float (issue #33): buoyancy, rest, settling, heave, both solvers.

The cause of #33 on the grid: F_z read the pressure at the centre of the cell a box face
crosses, so in still water it was rho g L (h - z_j), constant within a row, a staircase
with steps of rho g L dz, and a box sat on the cell face nearest its draft. The boxes
placed at rest sit off the faces (depth 0.1215 m: Z_A 1.5 mm above a face at the coarse
dz = 5 mm), where a draft on a face (h = 0.12 m and 300/600/900 kg/m^3, the released
boxes') would hide it. A second defect, a box stopped dead on a face over a sliver of
trapped air (RansSolver.closing_faces), broke the released 600 kg/m^3 box at 0.39 s:
the slow settling tests cover it.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import plungerjax as pj
from plungerjax.heave import archimedes_bottom, floating_scene, heave_cycles
from plungerjax.scene import RHO_WATER, G
from plungerjax.simulate import run
from plungerjax.solver import get_solver

OFF_FACE_DEPTH = 0.1215  # [m] every Z_A of densities 300, 600, 900 is 0.3 of a coarse row above a face
SMALL_TANK = 0.32  # [m] a closed tank of 32 coarse columns, wall to wall (the box still water needs no outlet)


def grid(scene, **switches):
    plan = pj.plan(scene, "rans", friction_model="none", **switches)
    return get_solver("rans", scene, plan), plan, scene.params().astype(jnp.float64)


def test_issue33_buoyancy_in_still_water_is_archimedes_at_every_height():
    """The force the grid step applies to a box held at rest in still water is rho g L
    (h - Z) at every height: inside rows, on faces, predicted up or down. Before the fix:
    rho g L (h - z_j) (the crossing cell's centre), a staircase 4.2% of this box's weight
    high, and 0 for a box rising off a face (the row it opens held no pressure)."""
    depth = 0.12
    scene = floating_scene(600.0, -0.06, depth, flume_length=SMALL_TANK, gauge=0.2, flume_height=0.25)
    solver, plan, params = grid(scene, t_end=0.01)

    @jax.jit
    def force(Z, W):
        p = params.replace(start=Z - depth)
        s = solver.init(p)
        return solver.force_at_rest(eqx.tree_at(lambda q: q.body.w, s, W), p)

    errors = []
    for Z in (0.0540, 0.0551, 0.0575, 0.0590, 0.0599, 0.0600, 0.0612):
        exact = RHO_WATER * G * 0.1 * (depth - Z)
        for W in (0.0, 0.05):  # predicted bottom below / above Z
            errors.append(float(force(jnp.asarray(Z), jnp.asarray(W))) / exact - 1)
    print(f"\nbuoyancy / Archimedes - 1: largest {np.max(np.abs(errors)):.2e}")
    assert np.max(np.abs(errors)) < 1e-8


def test_issue33_a_box_at_rest_at_its_draft_stays_there():
    """A 600 kg/m^3 box placed at rest at its draft (off the faces) stays within 0.2 mm
    for 0.3 s (coarse, float64, the grid of the heave test below; 3 densities over 10 s:
    the slow test below). Before the fix it sank to the face 1.5 mm below within 0.3 s
    (-0.34 mm at 0.13 s, -1.22 at 0.26, -1.46 at 2 s); measured after: 0 (|W| ~ 1e-16 m/s)."""
    d = 600.0
    z_a = archimedes_bottom(d, OFF_FACE_DEPTH)
    scene = floating_scene(d, z_a - OFF_FACE_DEPTH, OFF_FACE_DEPTH, gauge=0.2, flume_height=0.25, t_end=0.3)
    solver, plan, params = grid(scene)
    _, obs, _ = run(solver, params, plan, progress=False)
    drift = np.max(np.abs(np.asarray(obs.z) - z_a))
    print(f"\nat rest: largest |Z - Z_A| over 0.3 s {drift * 1e3:.2e} mm")
    assert drift < 2e-4


@pytest.mark.slow  # 3 x 10 s: ~7 min on 2 busy cores; benchmarks/floating.py runs it too
def test_issue33_boxes_at_rest_at_their_drafts_stay_there_for_10_s():
    """Densities 300, 600, 900 at rest at their drafts (off the faces), closed tank, 10 s,
    coarse float64, the members one after another through one compiled chunk: within
    0.2 mm (measured over 2 s: 0 for all three)."""
    from plungerjax.sweep import sweep

    densities = [300.0, 600.0, 900.0]
    scene = floating_scene(600.0, 0.0, OFF_FACE_DEPTH, flume_length=SMALL_TANK, gauge=0.2, flume_height=0.25,
                           t_end=10.0)
    starts = [archimedes_bottom(d, OFF_FACE_DEPTH) - OFF_FACE_DEPTH for d in densities]
    sw = sweep(scene, "rans", mode="zip", strategy="loop", switches={"friction_model": "none"},
               density=densities, start=starts, progress=False)
    for d, zi in zip(densities, np.asarray(sw.result.body.z)):
        drift = np.max(np.abs(zi - archimedes_bottom(d, OFF_FACE_DEPTH)))
        print(f"\nrho_b = {d:g}: largest |Z - Z_A| over 10 s {drift * 1e3:.2e} mm")
        assert drift < 2e-4


PAPER_GRID_HEAVE_PERIOD = 0.790  # [s] test_issue33_the_heave_period_is_converged (slow) measures it


def small_heave(resolution):
    """A 600 kg/m^3 box released at rest 5 mm above its draft (h = 0.12 m, float64, radiation
    outlet 0.8 m from the wall, 1.5 s): (Z_A, the heave's cycles, t, z, the volume change)."""
    d, depth = 600.0, 0.12
    z_a = archimedes_bottom(d, depth)
    scene = floating_scene(d, z_a - depth + 0.005, depth, gauge=0.2, flume_height=0.25, t_end=1.5,
                           resolution=resolution)
    solver, plan, params = grid(scene)
    _, obs, _ = run(solver, params, plan, progress=False)
    t, z = np.arange(obs.z.size) * plan.output_dt, np.asarray(obs.z)
    vol = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics["outflow_volume"])
    return z_a, heave_cycles(t, z, z_a), t, z, vol[-1] / vol[0] - 1, solver, params


def test_issue33_small_heave_decays_about_the_draft_at_the_converged_period():
    """The small heave (`small_heave`, coarse): the first full cycle (up-crossing to
    up-crossing of Z_A) lasts the paper grid's period within 2% (converged: the slow test
    below) and longer than the period with the grid's own pressure-impulse added mass (the
    free surface held at p = 0, the infinite-frequency limit, at the release height: 0.639 s;
    the added mass grows as the frequency falls), the first three half-cycle amplitudes shrink, the
    mean of the last 0.5 s is within 2% of the draft of Z_A, and the water volume (outflow
    included) is kept to 1e-5. Measured 2026-12-24: 0.787 s (paper grid 0.790), amplitudes
    1.96, 0.88, 0.39 mm; interFoam on the same heave (benchmarks/interfoam_heave.py, 10 x 5
    mm, a 1.6 m tank) 0.780 s, 1.92, 0.91, 0.36 mm. The squeeze-flow estimate of heave.py
    (M_a = rho L^3 / (3 (h - d)), 0.682 s) leaves out the flow outside the gap (its gap is
    0.6 L, not thin) and is 14% short. Z_A is a face of every preset and the box rises off it
    every cycle: before the rising crossing gave the opening cell's volume change to the cell
    below (BoxGrid.below_closed), the box lost 2.4 mm/s of its 10.5 mm/s in that step, and the
    periods were 0.782 / 0.772 s (coarse / paper), the second half-cycle 0.79 / 0.67 mm; before
    the swept-face apertures (falling crossings) the coarse grid gave 0.659 s."""
    from plungerjax.heave import heave_period

    d, depth = 600.0, 0.12
    z_a, cycles, t, z, dvol, solver, params = small_heave("coarse")
    infinite_frequency = heave_period(d, float(solver.added_mass(solver.init(params), params)))
    amplitudes = cycles["amplitudes"][:3]
    tail = z[t >= t[-1] - 0.5]
    print(f"\nperiods {np.round(cycles['periods'], 3)} s (paper grid {PAPER_GRID_HEAVE_PERIOD} s, p = 0 added mass "
          f"{infinite_frequency:.3f} s), half-cycle amplitudes {np.round(amplitudes * 1e3, 3)} mm, "
          f"tail {(tail.mean() - z_a) * 1e3:+.3f} mm, volume {dvol:.1e}")
    assert abs(cycles["periods"][0] / PAPER_GRID_HEAVE_PERIOD - 1) < 0.02
    assert cycles["periods"][0] > infinite_frequency
    assert np.all(np.diff(amplitudes) < 0) and amplitudes[0] < 0.005
    assert abs(tail.mean() - z_a) < 0.02 * (depth - z_a)
    assert abs(dvol) < 1e-5


@pytest.mark.slow  # the paper grid, ~70 s
def test_issue33_the_heave_period_is_converged():
    """The small heave's first period at the paper grid (5 x 2.5 mm) is
    PAPER_GRID_HEAVE_PERIOD (to 0.5%: the value the CI test above holds the coarse grid to)
    and within 2% of the coarse grid's (10 x 5 mm). Measured 2026-12-24: 0.7902 and 0.7866 s
    (interFoam, 10 x 5 mm, 1.6 m tank: 0.7802 s; benchmarks/interfoam_heave.py)."""
    _, paper, *_ = small_heave("paper")
    _, coarse, *_ = small_heave("coarse")
    print(f"\nfirst period: paper grid {paper['periods'][0]:.4f} s, coarse {coarse['periods'][0]:.4f} s")
    assert abs(paper["periods"][0] / PAPER_GRID_HEAVE_PERIOD - 1) < 0.005
    assert abs(coarse["periods"][0] / paper["periods"][0] - 1) < 0.02


def _settled_draft(solver, density, t_end=10.0, tail=2.0):
    """Released 2 cm above still water of 0.12 m (coarse, float64): the draft (local level
    minus Z; the grid's level is h, its outlet takes the displaced water) over the last
    `tail` s, over Archimedes', and the volume change (grid, outflow included)."""
    depth = 0.12
    if solver == "sph":  # a closed tank: the displaced water raises the level the gauge reads
        scene = floating_scene(density, 0.02, depth, flume_length=0.4, gauge=0.2, flume_height=0.3, t_end=t_end)
    else:
        scene = floating_scene(density, 0.02, depth, gauge=0.2, t_end=t_end)
    plan = pj.plan(scene, solver, friction_model="none")
    _, obs, _ = run(get_solver(solver, scene, plan), scene.params().astype(jnp.float64), plan, progress=False)
    level = depth + (np.asarray(obs.eta)[:, 0] if solver == "sph" else 0.0)
    draft = (level - np.asarray(obs.z))[-int(tail / plan.output_dt):]
    vol = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics.get("outflow_volume", 0.0))
    return draft.mean() / (density / 1000 * 0.1) - 1, vol[-1] / vol[0] - 1


@pytest.mark.slow  # fails at 2.48 s of 3 (~2.5 min here)
def test_issue33_a_released_box_whose_top_is_off_the_faces_settles():
    """As test_issue33_a_released_box_settles_at_its_draft (grid, 900 kg/m^3), with the box
    102.5 mm tall in 122.25 mm of water (its draft still on the face at 30 mm): its top
    crosses the faces on its own, not with the bottom, with a 2.3 mm film of water on it
    (the top went 1 cm under at the impact). Over 3 s it must run to the end with the mean
    of its last 0.5 s within 2% of the draft (the 100 mm box: 1.07 mm below, 1.2%).
    Before RansSolver.closing_faces kept to the bottom's side it stopped on the CFL guard at
    2.48 s (1.41 > 0.5): in the step the top passed 130 mm the film cells above it, air by
    their fraction and closing, had the face under them shut, the sliver over the top (V
    0.00086) could empty only through its side faces, and the projection drove it out at
    44 m/s (pressure 1.2 MPa); the 100 mm box crosses top and bottom faces together and
    survived (measured 2026-12-24)."""
    import dataclasses

    density, height = 900.0, 0.1025
    depth = 0.03 + density / RHO_WATER * height
    scene = floating_scene(density, 0.02, depth, gauge=0.2, t_end=3.0)
    scene = scene.replace(box=dataclasses.replace(scene.box, height=height))
    plan = pj.plan(scene, "rans", friction_model="none")
    _, obs, _ = run(get_solver("rans", scene, plan), scene.params().astype(jnp.float64), plan, progress=False)
    tail = np.asarray(obs.z)[-int(0.5 / plan.output_dt):]
    assert abs(tail.mean() - archimedes_bottom(density, depth, height)) < 0.02 * (depth - 0.03)


SPH_DEEP = pytest.mark.xfail(strict=True, reason="measured (coarse, 10 s): the SPH box settles deep, 300 / 600 / "
                             "900 kg/m^3 +8.6% / +3.09% / +14.5% (600: benchmarks/floating.py, 61.9 against 60.0 mm, "
                             "0.23 dp; 300 and 900: this test, 2026-12-24), not a coupling defect of #33's grid; the "
                             "repellent box boundary's standoff is the suspect, not measured yet")


@pytest.mark.slow  # 10 s each: ~6 min a run on 2 busy cores (grid and SPH alike); benchmarks/floating.py
@pytest.mark.parametrize("solver,density", [("rans", 300.0), ("rans", 600.0), ("rans", 900.0),
                                            *(pytest.param("sph", d, marks=SPH_DEEP) for d in (300.0, 600.0, 900.0))])
def test_issue33_a_released_box_settles_at_its_draft(solver, density):
    """Released 2 cm above the water, the box settles at its draft within 2% (mean over
    the last 2 s of 10 s); the grid keeps the water volume (outflow included) to 1e-5.
    Measured (benchmarks/floating.py, coarse, 10 s): grid -0.48 / -0.20 / +0.28% for
    300 / 600 / 900 (this test after 652cd1d: within 2% each); SPH +8.6 / +3.09 / +14.5%
    (strict xfails)."""
    error, volume = _settled_draft(solver, density)
    print(f"\n{solver} rho_b = {density:g}: settled draft / Archimedes - 1 = {error:+.4f}, volume {volume:.1e}")
    assert abs(error) < 0.02
    if solver == "rans":
        assert abs(volume) < 1e-5
