"""The falling box on the grid: free fall, the paper's cases at the coarse preset, volume."""

import jax.numpy as jnp
import numpy as np
import pytest

import plungerjax as pj
from plungerjax.scene import RHO_WATER, G
from plungerjax.simulate import run
from plungerjax.solver import get_solver


def case(name, t_end, **kw):
    scene = pj.from_name(name)
    plan = pj.plan(scene, "rans", resolution="coarse", precision="float64", t_end=t_end, **kw)
    solver = get_solver("rans", scene, plan)
    return scene, plan, solver, scene.params().astype(jnp.float64)


def test_free_fall_before_contact():
    scene, plan, solver, params = case("L10H10P3", 0.07)
    _, obs, _ = run(solver, params, plan, progress=False)
    t = np.arange(obs.z.size) * plan.output_dt
    z0 = scene.box_bottom0()
    assert np.max(np.abs(np.asarray(obs.z) - (z0 - 0.5 * G * t**2))) < 1e-10
    assert np.max(np.abs(obs.eta)) < 1e-9  # no water moved yet


@pytest.mark.parametrize("name", [pytest.param("L10H10M3", marks=pytest.mark.slow), "L10H10P3",
                                  pytest.param("L10H18P3", marks=pytest.mark.slow)])
def test_the_papers_cases_fall_stop_and_conserve_volume(name):
    """Cases I-III at the coarse preset: the box reaches the bottom and is held, a wave
    leaves toward the gauges, water volume (domain + outflow) conserved to 1e-5."""
    scene, plan, solver, params = case(name, 0.7)
    state, obs, _ = run(solver, params, plan, progress=False)
    z = np.asarray(obs.z)
    assert float(state.body.held) == 1.0 and 0.1 < float(state.body.t_stop) < 0.7
    assert z[-1] < plan.stop_length and z[-1] > 0
    eta = np.asarray(obs.eta)
    assert eta[:, 0].max() > 0.1 * scene.water.depth  # a leading wave passed x = 0.40 m
    vol = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics["outflow_volume"])
    assert abs(vol[-1] / vol[0] - 1) < 1e-5



@pytest.mark.slow  # 55 s (it solves at the paper grid too): beyond CI's budget since 2026-12-14
def test_added_mass_of_a_box_touching_deep_water():
    """Pressure impulse of a box whose bottom just touches deep water: rho pi L^2 / 4
    (half a flat plate on a free surface, its image in the end wall the other half),
    within 3% at the paper grid and converging from the coarse one."""
    L = 0.1
    scene = pj.Scene(name="deep", flume=pj.Flume(length=2.0, height=1.2), water=pj.Water(depth=1.0),
                     box=pj.Box(length=L, height=0.1, start=-0.0003), gauges=pj.Gauges(x=(1.4,)))
    exact = 1000 * np.pi * L**2 / 4
    errors = []
    for res in ("coarse", "paper"):
        plan = pj.plan(scene, "rans", resolution=res, precision="float64", t_end=0.01, outlet="wall")
        solver = get_solver("rans", scene, plan)
        params = scene.params().astype(jnp.float64)
        errors.append(float(solver.added_mass(solver.init(params), params)) / exact - 1)
    print(f"\nadded mass / (rho pi L^2/4) - 1: coarse {errors[0]:+.4f}, paper {errors[1]:+.4f}")
    assert abs(errors[1]) < 0.03 and abs(errors[1]) < abs(errors[0])


@pytest.mark.slow  # paper grid, ~45 s: beyond CI's budget
def test_impact_exchanges_momentum_with_the_added_mass():
    """The flat bottom slams into the water (Case II, P3, contact at 0.078 s, 0.77 m/s):
    2 ms later the box moves at M W_c / (M + M_a) (momentum shared with the water it set
    moving, M_a from the pressure impulse at contact) plus the 2 ms of net weight.
    With the force read in the rows the bottom left (the step's start) the impulse was
    lost: 0.63 m/s, +37%. Bound 10%: what is shared depends on where in a step the
    contact falls. With the trapezoidal coupling: 0.450 at dt = 2.56e-4 s, 0.490 at
    2.5e-4 s, 0.500 at 5e-4 s (paper grid), 0.478 at the coarse grid; with the staggered
    (inelastic) body step: 0.486 against 0.459 (+6%) at dt = 2.5e-4 s."""
    t_c = np.sqrt(2 * 0.03 / G)
    W_c, M = G * t_c, 1330 * 0.1 * 0.1
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "rans", resolution="paper", precision="float64", t_end=0.08)
    plan = plan.replace(dt=plan.dt / 2, steps_per_output=2 * plan.steps_per_output, n_steps=2 * plan.n_steps)
    solver = get_solver("rans", scene, plan)
    params = scene.params().astype(jnp.float64)
    touching = solver.init(params.replace(start=jnp.asarray(-0.0003)))
    M_a = float(solver.added_mass(touching, params))
    state, _, _ = run(solver, params, plan, progress=False)
    expected = (M * W_c + M * G * (float(state.t) - t_c)) / (M + M_a)
    print(f"\nimpact: M_a = {M_a:.2f} kg/m, W = {-float(state.body.w):.4f}, momentum sharing {expected:.4f} m/s")
    assert abs(-float(state.body.w) / expected - 1) < 0.10


T_FLOAT = 2.5  # [s] heave periods ~0.5 s: several, and the radiated waves gone


@pytest.mark.slow  # 95 s for both: beyond CI's budget; `pytest -m slow` runs it
@pytest.mark.parametrize("density", [500.0, 100.0])
def test_a_floating_box_settles_at_the_archimedes_draft(density):
    """A light box (no friction) dropped from 3 cm above the water heaves, radiates its
    energy away and floats at the draft rho_b / rho_w x H: the mean over the last 0.5 s
    within 2% (rho_b = 100: the added-mass stress test, M_a ~ 10 M). Measured: 0.05000
    and 0.01000 m. Before the staggered body step and the sliver merging: 500 rested at
    0.0601 m (the emptied sliver under the box read p = 0), 100 bounced off the water
    (trapezoidal coupling) and later broke the CFL guard."""
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "rans", resolution="coarse", precision="float64", t_end=T_FLOAT, friction_model="none")
    solver = get_solver("rans", scene, plan)
    params = scene.params().astype(jnp.float64).replace(density=jnp.asarray(density))
    _, obs, _ = run(solver, params, plan, progress=False)
    z = np.asarray(obs.z)
    draft = scene.water.depth - z
    expected = density / 1000 * 0.1
    late = draft[-int(0.5 / plan.output_dt):]
    print(f"\nfloating box rho_b = {density}: draft {late.mean():.5f} m (Archimedes {expected:.5f}), "
          f"swing {np.ptp(late):.5f} m")
    assert np.all(np.isfinite(z))
    assert abs(late.mean() / expected - 1) < 0.02
    assert np.ptp(late) < 0.2 * expected  # settling, not blowing up



# CI checks the grid's reverse mode here over 0.1 s (the box slides along the wall from its
# release); the longer windows are slow (CI budget; the grid twin of test_calibrate.py and the
# walkthrough notebook fit mu through the same reverse mode in the slow suite)
@pytest.mark.parametrize("t_end", [0.1, pytest.param(0.2, marks=pytest.mark.slow),
                                   pytest.param(0.45, marks=pytest.mark.slow)])
def test_gauge_misfit_gradient_in_friction_matches_finite_differences(t_end):
    """d(misfit)/d(mu) through the grid solver with the box (Case I, coarse, float64,
    laminar, Coulomb friction so that the front face presses the wall from the start):
    reverse mode (checkpointed rollout) against central differences within 1%, and
    nonzero; over the release (0.1 s, CI), the fall (0.2 s) and a window that includes the
    bottom stop (0.45 s: 135 s). Measured 2026-12-16: -0.0412533 against -0.0412531 (0.2 s),
    -8.55488 against -8.55488 (0.45 s).

    Not claimed here: d/d(start). The misfit is not smooth in the drop height at the
    scales a central difference needs (1e-6 to 1e-4 m give 32300, 15400, 24300 in Case II
    against a reverse-mode 18800): the box crossing the grid switches cells between air
    and water (the F >= V/2 pressure mask) at times that move with the start."""
    import jax

    from plungerjax.simulate import rollout

    scene = pj.from_name("L10H10M3")
    plan = pj.plan(scene, "rans", resolution="coarse", precision="float64", t_end=t_end,
                   friction_model="coulomb", turbulence="laminar")
    solver = get_solver("rans", scene, plan)
    p0 = scene.params().astype(jnp.float64)

    @jax.jit
    def gauges(p):
        state, obs, _ = rollout(solver, p, plan)
        return obs.eta[:, 0], state.body.t_stop

    eta0, t_stop = gauges(p0)
    if t_end > 0.4:
        assert 0 < float(t_stop) < 0.4  # the window includes the stop
    target = 0.8 * eta0  # a "measured" record of a smaller wave

    def misfit(mu):
        return jnp.mean((gauges(p0.replace(friction=mu))[0] - target) ** 2) / 1e-6  # [cm^2]

    ad = float(jax.grad(misfit)(p0.friction))
    # steps of 1e-3 in mu are outside the linear range here (-4.63 against -4.318 at 1e-4,
    # 1e-5 and 1e-6): the difference is taken where it has converged
    delta = 1e-5
    fd = float(misfit(p0.friction + delta) - misfit(p0.friction - delta)) / (2 * delta)
    print(f"\nd misfit / d mu: reverse mode {ad:.6g}, central difference {fd:.6g}")
    assert abs(ad) > 0.1 * float(misfit(p0.friction))  # nonzero: a real sensitivity
    assert abs(ad / fd - 1) < 0.01


def steady_box_force(speed, t_end):
    """Case I's box (3 cm under the surface) driven at a constant `speed` [m/s, up positive]
    through still water from rest (coarse, float64, friction none, every step recorded):
    (z, force, the crossing steps: those whose bottom ends in another row), plan."""
    import dataclasses

    from plungerjax.trajectory import Trajectory

    scene = pj.from_name("L10H10M3")
    dt = pj.plan(scene, "rans", resolution="coarse", t_end=t_end).dt
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution="coarse", output_rate=1 / dt))
    plan = pj.plan(scene, "rans", precision="float64", box_motion="prescribed", friction_model="none")
    z0, t = scene.box_bottom0(), np.array([0.0, 1.0])
    solver = get_solver("rans", scene, plan, trajectory=Trajectory.from_arrays(t, z0 + speed * t, "steady"))
    _, obs, _ = run(solver, scene.params().astype(jnp.float64), plan, progress=False)
    z, force = np.asarray(obs.z), np.asarray(obs.forces)[:, 0]
    assert np.allclose(np.diff(z[1:]), speed * plan.dt)
    rows = np.floor(z / plan.dz + 1e-9)
    crossing = [i for i in np.flatnonzero(np.diff(rows) != 0) + 1 if 3 <= i < len(z) - 2]
    return z, force, crossing, plan


@pytest.mark.xfail(strict=True, raises=AssertionError, reason="open (#40 item 3): the advection across the box's "
                   "bottom reads the faces inside the box (u = 0) as water, so the downward transport under a falling "
                   "bottom slows the row it crosses by about dt w u / dz a step: u* = 0.2753 for 0.3 here "
                   "(2026-12-24). Free-slip ghosts "
                   "(branch issue40-free-slip-ghosts) remove it and take the force deficit along a prescribed entry "
                   "from 5-6% to 3-4% below interFoam's, but shorten the small heave's period 5% (paper grid 0.772 -> "
                   "0.732 s) and part the coarse grid's from it by 2.8%, all of it at the heave's one rising crossing "
                   "of a face (the two heaves agree to 0.02 mm until then; the box then loses 4.4 mm/s in 0.02 s "
                   "against 2.4 on main before the rising-crossing fix; to be remeasured with it): not on main until "
                   "the heave is judged again")
def test_the_squeeze_flow_under_a_falling_box_keeps_its_speed_in_the_predictor():
    """A uniform flow (u, w) = (0.3, -0.37) m/s under Case I's box falling at 0.37 m/s, its bottom
    half-way through a row (coarse, float64): the momentum predictor's advection leaves the
    horizontal speed of the row the bottom crosses as it leaves the rows below, since the
    box's bottom is a free-slip wall (no shear across it). A sink of w u / dz in that one row
    is w u per metre of bottom at any grid spacing (benchmarks/interfoam_steady.py)."""
    import equinox as eqx

    from plungerjax.trajectory import Trajectory

    scene = pj.from_name("L10H10M3")
    plan = pj.plan(scene, "rans", resolution="coarse", precision="float64", box_motion="prescribed",
                   friction_model="none", t_end=0.01)
    W, U, Z = -0.37, 0.3, scene.box_bottom0() - 0.5 * plan.dz
    t = np.array([0.0, 1.0])
    solver = get_solver("rans", scene, plan, trajectory=Trajectory.from_arrays(t, Z + W * t, "steady"))
    params = scene.params().astype(jnp.float64)
    s = solver.init(params)
    s = eqx.tree_at(lambda q: (q.u, q.w, q.body.w), s, (jnp.full_like(s.u, U), jnp.full_like(s.w, W),
                                                         jnp.asarray(W, s.body.w.dtype)))
    geometry = solver.geometry(s.body.z, solver.box_at(params))
    predicted = solver.predicted_cells(s, params, geometry)
    zero = (jnp.zeros_like(s.u), jnp.zeros_like(s.w))
    u, _ = solver.predictor(s, params, geometry, predicted, *zero)
    j = int(np.floor(Z / plan.dz))  # the row the bottom crosses
    front = int(round(scene.box.length / plan.dx))
    inner = slice(3, front - 2)  # away from the end wall and the front
    assert 0.4 < float(geometry[1][5, j]) < 0.6  # the row is cut half-way
    np.testing.assert_allclose(np.asarray(u[inner, j - 2:j + 1]), U, rtol=0, atol=1e-12)


@pytest.mark.xfail(strict=True, raises=AssertionError, reason="open (#40 item 3): a cut-cell sawtooth at each row "
                   "crossing (coarse, 0.37 m/s): the force jumps 8-24% up in the two steps after the bottom enters a "
                   "row and sags through it (2026-12-24; with the free-slip ghosts of branch issue40-free-slip-ghosts "
                   "it climbs 2-3% a step through a row and drops 7-11% one or two steps after the next). "
                   "benchmarks/interfoam_steady.py compares its window means with interFoam")
def test_a_steady_descent_feels_a_smooth_force():
    """Driven down at 0.37 m/s through still water (`steady_box_force`, 0.1 s), the force grows
    smoothly (the squeeze flow's rho W^2 L^3 / g^2 and the rising buoyancy): no step changes it
    by more than 3% after the start-up (0.02 s)."""
    z, force, _, plan = steady_box_force(-0.37, 0.1)
    start = int(round(0.02 / plan.dt))
    change = np.abs(np.diff(force[start:])) / np.abs(force[start + 1:])
    assert change.max() < 0.03, (change.max(), start + int(np.argmax(change)))


def test_a_box_crossing_a_grid_row_feels_no_dip_in_the_water_force():
    """Driven down at 0.37 m/s (`steady_box_force`, 0.1 s): the force at a step whose bottom
    crosses a grid face lies between its neighbours' (to 1%), as a smooth motion's must.
    Before the swept-face apertures (BoxGrid.faces_over_step) the projection slowed the
    water in the face to the sliver's share of the box's speed within the step, and the
    force dipped by 20-40 N/m (a quarter to a third) at every crossing: measured 59.8
    between 81.1 and 87.4."""
    _, force, crossing, _ = steady_box_force(-0.37, 0.1)
    assert len(crossing) >= 5
    for i in crossing:
        lo, hi = sorted((force[i - 1], force[i + 1]))
        assert lo - 0.01 * abs(lo) <= force[i] <= hi + 0.01 * abs(hi), (i, force[i - 1:i + 2])


def test_a_box_rising_off_a_grid_row_feels_no_impulse():
    """Driven up at 0.23 m/s (`steady_box_force`, 0.1 s): from one step to the next around
    each crossing (the crossing step and the two after) the force changes by less than one
    row's buoyancy, rho g L dz (4.9 N/m), as it does within a row. Before the opening cell
    gave its volume change to the open cell below (BoxGrid.below_closed, faces_for_flux) it
    stayed empty in the crossing step and the next steps made the flow up with an impulse:
    +1772 then -1149 N/m between 21.8 and 21.5."""
    z, force, crossing, plan = steady_box_force(0.23, 0.1)
    assert len(crossing) >= 3
    row_buoyancy = RHO_WATER * G * 0.1 * plan.dz
    for i in crossing:
        jumps = np.abs(np.diff(force[i - 1:i + 3]))
        assert np.all(jumps < row_buoyancy), (i, force[i - 1:i + 3])


def test_sliver_merging_is_conservative_continuous_and_fills_the_sliver():
    """A sliver under the box (0 < V < V_MERGE) mixes its water with the cell below:
    total water exact, no change at V = V_MERGE (continuous in the box position), and a
    nearly closed sliver that had turned to air takes the water fraction of the pair."""
    from plungerjax.rans.vof import V_MERGE, merge_slivers

    rng = np.random.default_rng(3)
    V = np.ones((6, 5))
    V[:, 3] = [0.0005, 0.01, 0.05, V_MERGE, 0.5, 1e-12]  # the row the box bottom crosses
    V[:, 4] = 0.0  # inside the box
    F = rng.uniform(0, 1, V.shape) * V
    F[:, 3] = 0.0  # the slivers emptied (the failure this guards against)
    out = np.asarray(merge_slivers(jnp.asarray(F), jnp.asarray(V)))
    assert abs(out.sum() - F.sum()) < 1e-14
    assert np.all(out >= -1e-15) and np.all(out <= V + 1e-15)
    np.testing.assert_array_equal(out[:, :3 - 1], F[:, :3 - 1])  # rows below the pair untouched
    np.testing.assert_array_equal(out[3:, 2:4], F[3:, 2:4])  # V >= V_MERGE and solid: untouched
    joint = (F[0, 2] + F[0, 3]) / (V[0, 2] + V[0, 3])
    assert out[0, 3] / V[0, 3] == pytest.approx(joint, rel=2e-2)  # nearly closed: fully mixed
    assert out[0, 2] / V[0, 2] == pytest.approx(joint, rel=2e-2)
    eps = 1e-7  # continuity at the threshold
    Ve = V.copy()
    Ve[3, 3] = V_MERGE - eps
    out_e = np.asarray(merge_slivers(jnp.asarray(F), jnp.asarray(Ve)))
    assert np.max(np.abs(out_e - out)) < 1e-9


def test_a_box_prescribed_from_the_dynamic_run_gives_the_dynamic_run(tmp_path):
    """Case II, coarse, float64: the grid's box driven along its own dynamic trajectory,
    read back from a time,z CSV sampled at the outputs (0.01 s), follows it exactly, keeps
    the water volume to 1e-5, and reproduces the dynamic run's gauges (same motion, same
    water) to a small fraction of h: what is left is the table's linear interpolation
    between samples (the impact's velocity jump spread over 0.01 s)."""
    from plungerjax.trajectory import Trajectory

    scene, plan, solver, params = case("L10H10P3", 0.5)
    dyn_state, dyn, _ = run(solver, params, plan, progress=False)
    t = np.arange(dyn.z.size) * plan.output_dt
    path = tmp_path / "trajectory.csv"
    path.write_text("time,z\n" + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(t, np.asarray(dyn.z))))
    pplan = plan.replace(box_motion="prescribed")
    with pytest.raises(pj.errors.SceneError, match="trajectory"):
        get_solver("rans", scene, pplan)
    psolver = get_solver("rans", scene, pplan, trajectory=Trajectory.read(path))
    state, obs, _ = run(psolver, params, pplan, progress=False)
    assert np.max(np.abs(np.asarray(obs.z) - np.asarray(dyn.z))) < 1e-12
    assert float(state.body.held) == 1.0 and abs(float(state.body.t_stop) - float(dyn_state.body.t_stop)) < 0.011
    vol = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics["outflow_volume"])
    assert abs(vol[-1] / vol[0] - 1) < 1e-5
    diff = np.abs(np.asarray(obs.eta) - np.asarray(dyn.eta))
    print(f"\nprescribed vs dynamic: gauges differ by {diff.max(0) * 1000} mm (crests {np.asarray(dyn.eta).max(0) * 1000} mm)")
    assert np.max(diff) < 0.005 * scene.water.depth  # measured 0.11 mm of a 45 mm crest
