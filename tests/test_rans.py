"""The grid solver without the box: still water, hydrostatics, waves, dam break, VOF.

The cases live in plungerjax/validation.py; here they run at the coarse preset and are
asserted. benchmarks/grid_validation.py runs the same code at the paper preset."""

import jax.numpy as jnp
import numpy as np
import pytest

from plungerjax import validation as v
from plungerjax.simulate import run
from plungerjax.validation import setup as make
from plungerjax.validation import tank


def test_still_water_stays_still_and_is_hydrostatic():
    r = v.still_water("coarse")
    assert r["max_speed"] < 1e-6 and r["max_eta"] < 1e-6
    assert r["hydrostatic_error"] < 0.005


def test_standing_wave_frequency():
    """First mode of a closed tank: omega^2 = g k tanh(k h) within 1%."""
    r = v.standing_wave("coarse")
    assert r["crossings"] >= 4
    assert abs(r["omega_ratio"] - 1) < 0.01, r


def test_sloshing_conserves_volume_and_stays_sharp():
    r = v.sloshing("coarse")
    assert abs(r["volume_change"]) < 1e-6
    assert r["clipped"] < 1e-6  # reported apart
    assert r["sharpness"] >= 0.95


@pytest.mark.parametrize("n2", [1, 2])
def test_dam_break_against_martin_moyce(reference_data, n2):
    """Front Z(T) RMS error <= 10% at the coarse preset (fitted gate shift |dT| <= 0.3);
    residual height H(tau) within 0.05; no flotsam; volume conserved."""
    r = v.dam_break(n2, reference_data, "coarse")
    print(f"\ndam break n^2={n2}: front RMS {r['front_rms']:.3f} at dT = {r['shift_dT']:+.2f}")
    assert r["front_rms"] < 0.10
    assert r["height_max_error"] < 0.05
    assert r["connected_fraction"] > 0.999
    assert abs(r["volume_change"]) < 1e-6


def test_front_at_thickness_is_one_reading_on_every_grid():
    """A wedge tongue h = c (X - x): the front at thickness d is X - d / c on a coarse and
    a 4x finer grid alike (linear interpolation is exact on it), where the half-a-cell
    reading moves with the cells; and the end cases (no water, the far wall reached)."""
    X, c, d, length = 0.37, 0.1, 0.005, 0.6  # a tongue 5 mm deep 5 cm behind its tip
    fronts, column = [], []
    for n in (43, 172):
        dx = length / n
        h = np.maximum(c * (X - (np.arange(n) + 0.5) * dx), 0.0)
        fronts.append(v.front_at_thickness(h, dx, d))
        column.append(v.column_front(h, dx, 0.8 * dx))
    np.testing.assert_allclose(fronts, X - d / c, rtol=1e-12)
    assert column[1] - column[0] > 0.02  # the cell-tied reading runs out along the thinning tongue
    assert v.front_at_thickness(np.zeros(10), 0.01, d) == 0.0
    assert v.front_at_thickness(np.full(10, 0.02), 0.01, d) == pytest.approx(0.1)


@pytest.mark.slow  # 35-40 s (two dam breaks), an option beyond the paper's free slip; CI keeps the law-of-the-wall test
def test_bed_friction_slows_the_dam_break_front_toward_martin_moyce(reference_data):
    """Square column at Martin & Moyce's scale (a = 2.25 in), coarse: free slip, the front
    runs ahead as a thin film (RMS 5.4%); the smooth-wall bed's shear slows it (3.7%,
    within 10% coarse; paper grid in benchmarks/grid_validation.py)."""
    free = v.dam_break(1, reference_data, "coarse", a=0.05715)
    bed = v.dam_break(1, reference_data, "coarse", a=0.05715, bottom="smooth-wall")
    print(f"\nfront RMS free slip {free['front_rms']:.4f}, smooth-wall bed {bed['front_rms']:.4f}")
    assert bed["front_rms"] < 0.8 * free["front_rms"] and bed["front_rms"] < 0.10
    assert bed["height_max_error"] < 0.05 and abs(bed["volume_change"]) < 1e-6


# both slow (CI budget: 0.3 took 65 s of a 22-min CI on 2026-12-14); the paper-grid run of
# benchmarks/grid_validation.py holds the same claims
@pytest.mark.parametrize(("eps", "celerity_bound"), [pytest.param(0.1, 0.03, marks=pytest.mark.slow),
                                                     pytest.param(0.3, 0.01, marks=pytest.mark.slow)])
def test_solitary_wave_celerity_and_amplitude(reference_data, eps, celerity_bound):
    """A/h = 0.1 and 0.3 over 10 depths: celerity within 1% of the exact Euler value
    (A/h = 0.1: 3%, its crest is two cells high on the coarse grid; the 1% claim is
    checked at the paper grid in benchmarks/grid_validation.py), crest kept within 3%."""
    r = v.solitary(eps, reference_data, "coarse")
    print(f"\nsolitary A/h={eps} coarse: {r}")
    assert r["travelled_depths"] >= 10
    assert abs(r["celerity_error"]) < celerity_bound
    assert abs(r["crest_ratio"] - 1) < 0.03
    assert abs(r["volume_change"]) < 1e-6


@pytest.mark.slow  # 2 min; benchmarks/grid_validation.py runs it at the paper grid
def test_outlet_passes_a_solitary_wave():
    """Reflection from the radiation outlet under 3% of A: the gauge record of a cropped
    domain with the outlet minus that of a long closed tank (same wave, same grid)."""
    r = v.outlet_reflection("coarse")
    print(f"\noutlet reflection: {r['reflection']:.4f} of A")
    assert r["outlet"] == "radiation" and r["domain_length"] < 1.7
    assert r["reflection"] < 0.03
    assert abs(r["volume_change"]) < 1e-6
    assert r["outflow_volume"] > 0.9 * 0.03 * 0.1 * 1.37  # the wave's mass left


def test_solitary_start_moves_the_surface_faces_with_the_water():
    """The potential-flow start (rans/initial.py): the x-face the crest's surface crosses
    half-way carries the water's velocity, continuous with the face below (the whole-
    face flux counted the dry half as moving at the celerity: ~0.73 m/s against 0.32)."""
    import jax

    from plungerjax.rans.initial import solitary_velocity
    from plungerjax.waves import solitary_celerity, solitary_surface

    A, h, dx, dz = 0.0325, 0.1, 0.01, 0.005  # the crest's surface at 0.1325 m: half-way up row 26
    c = solitary_celerity(A, h)
    u, _ = jax.jit(lambda: solitary_velocity(lambda x: solitary_surface(x, A, h, 1.0), c, h, 200, 32, dx, dz,
                                              jnp.float64, 1e-12))()
    crest = np.asarray(u)[100]  # the face at x = 1.0 m
    assert crest[27] == pytest.approx(float(c))  # dry: extended later (the wave's frame at rest)
    below, half_wet = crest[25], crest[26]
    assert 0.25 < below < 0.4 and abs(half_wet / below - 1) < 0.05


def test_vented_air_is_connected_to_the_atmosphere():
    """Flood fill: a bubble is enclosed, air reaching the top through a channel is vented,
    and a closed face (the box) cuts the connection."""
    from plungerjax.rans.freesurface import vented

    air = np.ones((12, 10), bool)
    air[:, :5] = False
    air[3:6, 1:3] = True  # bubble
    air[8, 2:5] = True  # a channel from the surface down...
    air[8:11, 1] = True  # ...and along the bottom
    v = np.asarray(vented(jnp.asarray(air)))
    assert v[:, 5:].all() and not v[3:6, 1:3].any()
    assert v[8, 2:5].all() and v[8:11, 1].all()
    Az = np.ones((12, 11))
    Az[8, 5] = 0.0  # close the channel's mouth
    v = np.asarray(vented(jnp.asarray(air), Az=jnp.asarray(Az)))
    assert not v[8, 2:5].any() and not v[8:11, 1].any()


def _disc_fraction(x_edges, z_edges, xc, zc, radius, n=16):
    """Fraction of each cell inside a disc (n x n sub-samples per cell)."""
    fx = (np.arange(n) + 0.5) / n
    xs = x_edges[:-1, None] + fx[None, :] * (x_edges[1] - x_edges[0])
    zs = z_edges[:-1, None] + fx[None, :] * (z_edges[1] - z_edges[0])
    inside = (xs[:, None, :, None] - xc) ** 2 + (zs[None, :, None, :] - zc) ** 2 < radius**2
    return inside.mean(axis=(2, 3))


@pytest.mark.slow  # 50-70 s in CI (its own tank and a fine grid); test_vented_air_... keeps enclosed air in CI
def test_a_trapped_bubble_rises_with_its_buoyancy_and_keeps_its_volume():
    """Enclosed air has no weight but the water's inertia (freesurface.py): a disc of it
    starts to rise at g/2 (buoyancy rho g V over its own inertia rho V plus the added
    mass rho V of a disc), not at 0 as neutrally buoyant air would, and not into the
    water (held at p = 0 it would be sucked shut). The water volume stays to round-off."""
    g = 9.81
    scene = tank(0.4, 0.3, height=0.35, gauges=(0.01,))
    solver, plan, params = make(scene, 0.1)
    state = solver.init(params)
    disc = _disc_fraction(np.asarray(solver.x_edges), np.asarray(solver.z_edges), 0.2, 0.15, 0.03)
    state = type(state)(**{**state.__dict__, "F": state.F * (1 - disc)})
    one = solver.step(state, params)
    core = disc > 0.999
    w = np.asarray(0.5 * (one.w[:, 1:] + one.w[:, :-1]))
    acceleration = float(w[core].mean()) / plan.dt
    print(f"\nbubble's initial acceleration: {acceleration / (g / 2):.4f} g/2")
    assert abs(acceleration / (g / 2) - 1) < 0.03  # 0.981 (walls, bottom and surface 4-5 radii away)
    v.start_from(solver, state)
    final, obs, _ = run(solver, params, plan, progress=False)
    air = 1 - np.asarray(final.F)
    zc = (np.arange(plan.nz) + 0.5) * plan.dz
    below = zc[None, :] < 0.3 - 2 * plan.dz
    rise = (air * below * zc[None, :]).sum() / (air * below).sum() - 0.15
    assert rise > 0.01  # 2.0 cm in 0.1 s
    volume = np.asarray(obs.water_volume)
    assert abs(volume[-1] / volume[0] - 1) < 1e-9


def test_vof_donor_slabs_differentiate_as_the_plain_formulas():
    """`vof._donor_slabs` carries its partials into reverse mode (`vof.elementwise_partials`):
    its gradient and its JVP equal those of the undecorated formulas (float64,
    mixed, full, empty and sliver cells, both flips, thin and thick slabs)."""
    import jax

    from plungerjax.rans import vof

    rng = np.random.default_rng(3)
    n = 400
    F = np.concatenate([rng.uniform(0, 1, n - 4), [0.0, 1.0, 1e-12, 1 - 1e-12]])
    args = [jnp.asarray(a) for a in (rng.normal(size=n), rng.normal(size=n), F, rng.uniform(0, 0.5, n),
                                     rng.uniform(0, 0.5, n))]
    weights = [jnp.asarray(rng.normal(size=n)) for _ in range(2)]
    plain = vof._donor_slabs.fun

    def misfit(fn, *a):
        right, left = fn(*a)
        return jnp.sum(weights[0] * right + weights[1] * left)

    # jitted: op by op, the four derivatives compiled ~110 small programs (12 s of a 16 s test)
    ours = jax.jit(jax.grad(lambda *a: misfit(vof._donor_slabs, *a), argnums=tuple(range(5))))(*args)
    ref = jax.jit(jax.grad(lambda *a: misfit(plain, *a), argnums=tuple(range(5))))(*args)
    for g, r in zip(ours, ref):
        assert float(jnp.max(jnp.abs(r))) > 0
        np.testing.assert_allclose(g, r, rtol=1e-12, atol=1e-12 * float(jnp.max(jnp.abs(r))))
    tangents = [jnp.asarray(rng.normal(size=n)) for _ in range(5)]
    t_ours = jax.jit(lambda a, t: jax.jvp(vof._donor_slabs, a, t)[1])(args, tangents)
    t_ref = jax.jit(lambda a, t: jax.jvp(plain, a, t)[1])(args, tangents)
    for a, b in zip(t_ours, t_ref):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)


def test_bed_friction_follows_the_law_of_the_wall():
    """momentum.friction_velocity inverts the smooth-wall log law (z+ from 30 to 3e4) and
    the viscous sublayer (z+ < 11) to 1e-6, continuous where they meet; bed_drag is the
    implicit rate u*^2 / (|u| h_w) with z = h_w / 2."""
    import jax.numpy as jnp

    from plungerjax.rans.momentum import KAPPA, WALL_E, bed_drag, friction_velocity

    nu, z = 1e-6, 1e-3
    us = jnp.geomspace(0.03, 30.0, 9)  # z+ = 30 ... 3e4
    u = us / KAPPA * jnp.log(WALL_E * us * z / nu)
    np.testing.assert_allclose(np.asarray(friction_velocity(u, z, nu)), np.asarray(us), rtol=1e-6)
    lam = jnp.asarray([1e-4, 1e-3, 5e-3])  # u* z / nu = 0.1, 1, 5
    np.testing.assert_allclose(np.asarray(friction_velocity(lam**2 * z / nu, z, nu)), np.asarray(lam), rtol=1e-9)
    meet = 11.06 * nu / z
    a, b = np.asarray(friction_velocity(jnp.asarray([meet**2 * z / nu * (1 - 1e-6), meet**2 * z / nu * (1 + 1e-6)]),
                                        z, nu))
    assert abs(b / a - 1) < 2e-3
    F = jnp.asarray([1.0, 1.0, 0.4, 0.0])
    r = np.asarray(bed_drag(jnp.full(5, 1.0), F, 0.005, nu))
    h_w = np.maximum(np.array([1.0, 1.0, 0.7, 0.2, 0.0]), 0.02) * 0.005
    expect = np.asarray(friction_velocity(jnp.ones(5), jnp.asarray(h_w / 2), nu)) ** 2 / h_w
    np.testing.assert_allclose(r, expect, rtol=1e-12)
    assert r[3] > r[2] > r[0]  # a thin film feels the bed most


@pytest.mark.parametrize("air", ["kept", "vented"])
def test_the_air_switch_keeps_a_trapped_bubble_or_lets_it_collapse(air):
    """The plan's `air` (freesurface.py): "kept", the water over a trapped disc of air rises
    with the disc's buoyancy; "vented" (the void at the atmosphere's pressure, a one-fluid VOF
    without a bubble model), the same water has nothing under it and falls into the void at
    about g (the slab between the surface and the disc is at p = 0 on both sides). One step
    from rest: the sign and size of the water's acceleration just above the disc tell which."""
    g = 9.81
    scene = tank(0.4, 0.3, height=0.35, gauges=(0.01,))
    solver, plan, params = make(scene, 0.01, resolution=(0.01, 0.01), air=air)
    assert plan.air == air
    state = solver.init(params)
    disc = _disc_fraction(np.asarray(solver.x_edges), np.asarray(solver.z_edges), 0.2, 0.15, 0.05)
    state = type(state)(**{**state.__dict__, "F": state.F * (1 - disc)})
    enclosed = float(solver.observe(state, params).diagnostics["enclosed_air"])
    assert abs(enclosed / (np.pi * 0.05**2) - 1) < 0.05  # the disc, read in either mode
    one = solver.step(state, params)
    i = int(0.2 / plan.dx)  # the column through the disc's centre
    top = int(round((0.15 + 0.05) / plan.dz)) + 1  # the first z-face above the disc, in water
    acceleration = float(one.w[i, top + 1]) / plan.dt
    print(f"\nair {air}: water above the disc accelerates at {acceleration / g:+.3f} g")
    if air == "kept":
        assert acceleration > 0.1 * g
    else:
        assert acceleration < -0.5 * g
