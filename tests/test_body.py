import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import read_reference_table
from jax import lax

import plungerjax as pj
from plungerjax.body import BodyModel, body_init, body_step, box_mass, ramp, still_water_forces
from plungerjax.protocol import FluidForce
from plungerjax.scene import G

MODEL = BodyModel(height=0.10, stop_length=0.0025, friction_model="excess")
PARAMS = pj.from_name("L10H10P3").params()


def trajectory(z0, force_fn, n, dt, params=PARAMS, model=MODEL, w0=0.0):
    """z, w, forces over n steps; force_fn(state) -> FluidForce."""

    def step(carry, k):
        s = carry
        s, f = body_step(s, force_fn(s), params, model, dt, (k + 1) * dt)
        return s, (s.z, s.w, f.friction, f.normal)

    s0 = body_init(z0, jnp.float64)
    s0 = eqx.tree_at(lambda b: b.w, s0, jnp.asarray(w0, jnp.float64))
    s, out = lax.scan(step, s0, jnp.arange(n))
    return s, out


def no_fluid(_):
    return FluidForce.constant(0.0)


def test_free_fall_in_air_is_exact():
    dt, n, z0 = 5e-4, 500, 0.40  # falls 0.31 m, stays above the bottom
    _, (z, w, *_) = trajectory(z0, no_fluid, n, dt)
    t = dt * np.arange(1, n + 1)
    assert np.max(np.abs(np.asarray(z) - (z0 - 0.5 * G * t**2))) < 1e-10
    assert np.max(np.abs(np.asarray(w) + G * (t - 0.5 * dt))) < 1e-10  # the mean over each step


def test_free_fall_matches_the_reference_contact_time(reference_data):
    rows = read_reference_table(reference_data / "plunger_yim2008_configs_derived_checks.csv")
    rows = rows[rows["zb0_m"] > 0]
    assert rows.size > 0
    dt = 1e-4
    for r in rows.rows()[:3]:
        z0 = r["h_m"] + r["zb0_m"]
        _, (z, w, *_) = trajectory(z0, no_fluid, 1200, dt)
        z, w = np.asarray(z), np.asarray(w)
        k = int(np.argmax(z < r["h_m"]))  # first step below the SWL
        t_cross = dt * k + dt * (z[k - 1] - r["h_m"]) / (z[k - 1] - z[k])  # linear between steps
        assert t_cross == pytest.approx(r["t_contact_s"], abs=2e-5)
        assert -w[k] == pytest.approx(r["v_contact_m_s"], abs=2e-3)


def test_implicit_added_mass_is_stable_and_exact():
    """F = -m_a (W' - W)/dt (added mass m_a = 100 M): (M + m_a) dW/dt = -M g, no blow-up."""
    dt, m = 5e-4, float(box_mass(PARAMS, MODEL))
    m_a = 100 * m

    def added_mass(s):
        span = s.kick * dt  # the first update is a half step
        return FluidForce(fz0=m_a * s.w / span, fz1=-m_a / span, fx0=jnp.asarray(0.0),
                          fx1=jnp.asarray(0.0), fx_hydro=jnp.asarray(0.0))

    _, (z, w, *_) = trajectory(0.3, added_mass, 400, dt)
    t = dt * np.arange(1, 401)
    a = G * m / (m + m_a)
    assert np.allclose(np.asarray(w), -a * (t - 0.5 * dt), rtol=1e-10, atol=1e-13)
    assert np.allclose(np.asarray(z), 0.3 - 0.5 * a * t**2, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("ratio", [0.01, 0.13, 1.0, 10.0])
def test_impact_on_an_added_mass_is_inelastic(ratio):
    """A box moving at W hits water whose reaction is the pressure impulse of the velocity
    it imposes: F(W') = -m_a W'/dt (water at rest, no gravity in the balance: a unit
    check of the coupling). Momentum is shared, M W = (M + m_a) W', for every mass ratio
    M/m_a, the light box included (the trapezoidal step gave W' = W (M - m_a/2)/(M + m_a/2):
    a reversal, a bounce, for M < m_a/2)."""
    dt, m = 5e-4, float(box_mass(PARAMS, MODEL))
    m_a, w0 = m / ratio, -0.77
    s = body_init(0.3, jnp.float64)
    s = eqx.tree_at(lambda b: (b.w, b.kick), s, (jnp.asarray(w0), jnp.asarray(1.0)))
    force = FluidForce(fz0=jnp.asarray(m * G), fz1=jnp.asarray(-m_a / dt), fx0=jnp.asarray(0.0),
                       fx1=jnp.asarray(0.0), fx_hydro=jnp.asarray(0.0))  # fz0 balances the weight
    s1, _ = body_step(s, force, PARAMS, MODEL, dt, dt)
    assert float(s1.w) == pytest.approx(m * w0 / (m + m_a), rel=1e-12)
    assert float(s1.w) < 0  # never reverses


def test_friction_opposes_motion_and_never_adds_energy():
    """Weight balanced by the fluid, a normal force on the wall: friction only brakes."""
    dt, m = 5e-4, float(box_mass(PARAMS, MODEL))
    for w0 in (-0.8, -0.05, 0.3):
        force = lambda s: FluidForce.constant(fz=m * G, fx=40.0, fx_hydro=0.0)  # noqa: E731
        _, (z, w, fric, normal) = trajectory(0.3, force, 800, dt, w0=w0)
        w = np.asarray(w)
        assert np.all(np.sign(w[np.abs(w) > 1e-12]) == np.sign(w0))  # never reverses
        assert np.all(np.diff(np.abs(w)) <= 1e-15)  # kinetic energy never grows
        assert np.all(np.asarray(fric) * w >= 0)  # friction power -F_f W <= 0
        assert abs(w[-1]) < abs(w0)
    ws, fxs, fhs = jax.random.normal(jax.random.PRNGKey(0), (3, 200)) * jnp.array([[1.0], [50.0], [20.0]])

    @jax.vmap
    def one(w, fx, fh):
        s = body_init(0.3, jnp.float64)
        s = eqx.tree_at(lambda b: b.w, s, w)
        s1, f = body_step(s, FluidForce.constant(fz=m * G, fx=fx, fx_hydro=fh), PARAMS, MODEL, dt, dt)
        return f.normal, f.friction * s1.w

    normal, power = one(ws, fxs, fhs)
    assert np.all(np.asarray(normal) >= 0) and np.all(np.asarray(power) >= 0)


def test_excess_model_presses_only_with_excess_pressure():
    fz, fx = still_water_forces(jnp.asarray(0.02), 0.10, 0.10, 0.10)
    s = body_init(0.02, jnp.float64)
    _, f = body_step(s, FluidForce.constant(fz=fz, fx=fx, fx_hydro=fx), PARAMS, MODEL, 5e-4, 5e-4)
    assert float(f.normal) == 0.0  # still water: no excess, no friction
    coulomb = BodyModel(0.10, 0.0025, "coulomb")
    _, f = body_step(s, FluidForce.constant(fz=fz, fx=fx, fx_hydro=fx), PARAMS, coulomb, 5e-4, 5e-4)
    assert float(f.normal) == pytest.approx(float(fx) - 0.5e-3 * float(box_mass(PARAMS, MODEL)) * G)


def test_still_water_forces_are_archimedes_and_hydrostatic():
    fz, fx = still_water_forces(jnp.asarray(0.04), 0.10, 0.10, 0.10)  # 6 cm submerged
    assert float(fz) == pytest.approx(1000 * G * 0.10 * 0.06)
    assert float(fx) == pytest.approx(0.5 * 1000 * G * 0.06**2)
    fz, fx = still_water_forces(jnp.asarray(0.02), 0.18, 0.10, 0.10)  # fully submerged
    assert float(fz) == pytest.approx(1000 * G * 0.10 * 0.10)
    assert float(fx) == pytest.approx(0.5 * 1000 * G * (0.16**2 - 0.06**2))


def test_floating_box_rests_at_the_archimedes_draft():
    p = PARAMS.replace(density=500.0)
    draft = 500.0 / 1000.0 * 0.10
    force = lambda s: FluidForce.constant(*still_water_forces(s.z, 0.10, 0.10, 0.10)[:1], 0.0)  # noqa: E731
    s, (z, w, *_) = trajectory(0.10 - draft, force, 2000, 5e-4, params=p)
    assert np.max(np.abs(np.asarray(z) - (0.10 - draft))) < 1e-12


def test_stop_holds_the_box_and_records_the_time():
    dt, z0 = 2.5e-4, 0.05
    s, (z, w, *_) = trajectory(z0, no_fluid, 4000, dt)
    t_expected = np.sqrt(2 * (z0 - MODEL.stop_length) / G)
    assert float(s.held) == 1.0
    assert abs(float(s.t_stop) - t_expected) <= dt
    z, w = np.asarray(z), np.asarray(w)
    after = np.arange(z.size) * dt > t_expected + 0.05
    assert np.all(z > 0.5 * MODEL.stop_length) and np.all(z[after] < MODEL.stop_length)  # held above the bottom
    speed = np.abs(w[after])
    assert np.all(np.diff(speed) <= 1e-15) and speed[-1] < 2e-4  # the creep into the hold decays


def test_stop_holds_against_an_upward_force():
    """Once down, the box stays down even when the fluid pushes up with twice its weight."""
    dt, m = 2.5e-4, float(box_mass(PARAMS, MODEL))

    def force(s):  # no force while falling, then 2 M g upward once the box is held
        return FluidForce.constant(fz=jnp.where(s.z_min < 0.55 * MODEL.stop_length, 2 * m * G, 0.0))

    s, (z, w, *_) = trajectory(0.03, force, 6000, dt)
    z = np.asarray(z)
    assert float(s.held) == 1.0 and z.max() < 0.03 + 1e-12
    assert np.all(z[2000:] < MODEL.stop_length) and z[-1] - z[3000] < 1e-5


def _z_end(params, force, n=800, dt=5e-4, z0=0.06):
    def step(s, k):
        s, _ = body_step(s, force(s), params, MODEL, dt, (k + 1) * dt)
        return s, None

    return lax.scan(step, body_init(z0, jnp.float64), jnp.arange(n))[0].z


@pytest.mark.parametrize("name,delta", [("friction", 1e-5), ("density", 1e-2), ("start", 1e-7)])
def test_gradients_through_friction_and_stop_match_finite_differences(name, delta):
    """z after 0.4 s (the stop included) against the friction coefficient and the box mass."""
    m = float(box_mass(PARAMS, MODEL))
    force = lambda s: FluidForce.constant(fz=0.3 * m * G + 0 * s.z, fx=60.0, fx_hydro=0.0)  # noqa: E731

    def f(v):
        p = PARAMS.replace(**{name: v})
        return _z_end(p, force, z0=0.06 + (p.start - 0.03) if name == "start" else 0.06)

    v0 = getattr(PARAMS, name)
    g = jax.grad(f)(v0)
    fd = (f(v0 + delta) - f(v0 - delta)) / (2 * delta)
    assert abs(float(g) - float(fd)) <= 1e-5 * abs(float(fd)) + 1e-12
    assert abs(float(g)) > 0


def test_ramp_is_c1():
    x = jnp.linspace(-1, 2, 3001)
    r, dr = ramp(x, 0.5), jax.vmap(jax.grad(lambda v: ramp(v, 0.5)))(x)
    assert float(r[0]) == 0.0 and np.all(np.abs(np.diff(np.asarray(dr))) < 2.1e-3)


SIDEWALL = BodyModel(height=0.10, stop_length=0.0025, friction_model="sidewall", flume_width=0.30)


def _sidewall_stop_depth(params, width=0.30, rho=1000.0, H=0.10):
    """Depth of the bottom where a box released at rest at the surface of deep still water
    stops under the side walls' friction (always at full strength while it moves down): the
    work of weight less buoyancy less friction, integrated from the surface, is zero.
    Per metre of width, with d the bottom's depth and k = mu (2 L / W) rho g / 2:
    d < H: F = M g - rho g L d - k d^2;  d > H: F = (M - rho L H) g - k H (2 d - H)."""
    L, M, mu = params.length, params.density * params.length * H, params.friction
    k = mu * (2 * L / width) * rho * G / 2
    work_h = M * G * H - rho * G * L * H**2 / 2 - k * H**3 / 3  # surface to full submergence
    a, b = -k * H, (M - rho * L * H) * G + k * H**2  # F = a 2 d + b beyond: work a (d^2 - H^2) + b (d - H)
    c = work_h - a * H**2 - b * H
    return (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)


def test_sidewall_friction_stops_a_deep_box_where_its_work_balances_the_fall():
    """Still water 1 m deep, the box released at rest at the surface: the side walls'
    friction stops it at the depth where friction's work equals the weight's less the
    buoyancy's (analytic, 0.312 m for the paper's box and mu = 0.66), after which it creeps
    (the smooth sign's regularisation, |w| < w_eps); without friction it sinks on."""
    depth, dt = 1.0, 5e-4
    d_stop = _sidewall_stop_depth(PARAMS)
    assert d_stop == pytest.approx(0.312, abs=1e-3)

    def force(s):
        fz, fx = still_water_forces(s.z, depth, 0.10, 0.10)
        return FluidForce.constant(fz=fz, fx=fx, fx_hydro=fx)

    s, (z, w, fric, normal) = trajectory(depth, force, 1600, dt, model=SIDEWALL)  # 0.8 s
    d, w = depth - np.asarray(z), np.asarray(w)
    before = still_water_forces(z[-2], depth, 0.10, 0.10)[1]  # the last step's force: at its start
    assert float(normal[-1]) == pytest.approx(2 * 0.10 / 0.30 * float(before), rel=1e-12)
    assert abs(d[-1] - d_stop) < 2e-3  # stopped where the work balances (plus the creep)
    assert np.all(np.abs(w[-400:]) < 0.01)  # the last 0.2 s at under w_eps: a creep, not a fall
    _, (z_none, *_) = trajectory(depth, force, 1600, dt, model=BodyModel(0.10, 0.0025, "none"))
    assert depth - float(z_none[-1]) > 2 * d_stop


@pytest.mark.parametrize("name,delta", [("friction", 1e-5), ("length", 1e-6)])
def test_sidewall_gradients_match_finite_differences(name, delta):
    """z after 0.4 s in still water, sidewall friction: d/d mu and d/d L (the contact and
    the mass grow with L) against central differences; both nonzero. (Released at the
    surface, the box's z(mu) curves sharply (the buoyancy is only C^0 where the top
    submerges): there central differences converge to the same gradient only at
    delta ~ 1e-6; from 1 cm below the surface they agree at delta = 1e-5.)"""
    depth = 0.30

    def force(s):
        fz, fx = still_water_forces(s.z, depth, 0.10, 0.10)
        return FluidForce.constant(fz=fz, fx=fx, fx_hydro=fx)

    def f(v):
        p = PARAMS.replace(**{name: v})

        def step(s, k):
            s, _ = body_step(s, force(s), p, SIDEWALL, 5e-4, (k + 1) * 5e-4)
            return s, None

        return lax.scan(step, body_init(depth - 0.01, jnp.float64), jnp.arange(800))[0].z

    v0 = getattr(PARAMS, name)
    g = jax.grad(f)(v0)
    fd = (f(v0 + delta) - f(v0 - delta)) / (2 * delta)
    assert abs(float(g) - float(fd)) <= 1e-5 * abs(float(fd)) + 1e-12
    assert abs(float(g)) > 0
