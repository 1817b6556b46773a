"""k-epsilon with the nonlinear algebraic Reynolds stress (Eqs. 4-7)."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest
from test_rans import make, tank

from plungerjax.rans import turbulence as turb
from plungerjax.scene import Column
from plungerjax.simulate import run

C = turb.Coefficients(strain_dependent=False)


def uniform_shear(S=2.0, nx=8, nz=8, dx=0.01, dz=0.005):
    z = (jnp.arange(nz) + 0.5) * dz
    u = jnp.broadcast_to(S * z[None, :], (nx + 1, nz))
    w = jnp.zeros((nx, nz + 1))
    return turb.velocity_gradient(u, w, dx, dz)


def test_uniform_shear_gives_the_normal_stress_anisotropy_of_eq4():
    S, k, eps = 2.0, 1e-3, 5e-4
    G = uniform_shear(S)
    kk, ee = jnp.full((8, 8), k), jnp.full((8, 8), eps)
    r_xx, r_zz, r_xz, nu_t = turb.reynolds_stress(kk, ee, G, C)
    inner = (slice(1, -1), slice(1, -1))  # away from the free-slip corners
    # u'u' - w'w' = -(k^3/eps^2) S^2 (C2 - C3): C1 drops out, G G = 0 in plane shear
    expected = -(k**3 / eps**2) * S**2 * (C.C2 - C.C3)
    assert expected > 0
    np.testing.assert_allclose(np.asarray(r_xx - r_zz)[inner], expected, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(r_xz)[inner], -C.Cd * k**2 / eps * S, rtol=1e-12)
    assert float(nu_t[0, 0]) == pytest.approx(C.Cd * k**2 / eps)
    linear = dataclasses.replace(C, C1=0.0, C2=0.0, C3=0.0)
    r_xx, r_zz, r_xz, _ = turb.reynolds_stress(kk, ee, G, linear)
    assert float(jnp.max(jnp.abs((r_xx - r_zz)[inner]))) == 0.0
    np.testing.assert_allclose(np.asarray(r_xz)[inner], -C.Cd * k**2 / eps * S, rtol=1e-12)  # Eq. (5)


def test_strain_dependent_coefficients_reduce_to_the_constants():
    G = uniform_shear(0.0)
    one = jnp.ones((8, 8))
    Cd, C1, C2, C3 = turb.coefficients_at(1e-3 * one, 1e-3 * one, G, turb.Coefficients())
    assert float(Cd[0, 0]) == pytest.approx(2 / 3 / 7.4) and float(C1[0, 0]) == pytest.approx(1 / 185.2)
    assert float(C2[0, 0]) == pytest.approx(-1 / 58.5) and float(C3[0, 0]) == pytest.approx(1 / 370.4)
    # realizability: shear (D_max) weakens the nonlinear terms, normal strain (S_max) the eddy viscosity
    _, _, C2_s, _ = turb.coefficients_at(1e-3 * one, 1e-3 * one, uniform_shear(50.0), turb.Coefficients())
    assert abs(float(C2_s[3, 3])) < abs(float(C2[3, 3]))
    a = 5.0  # extensional flow u = a x, w = -a z
    u = jnp.broadcast_to((a * jnp.arange(9) * 0.01)[:, None], (9, 8))
    w = jnp.broadcast_to((-a * jnp.arange(9) * 0.005)[None, :], (8, 9))
    Cd_e, *_ = turb.coefficients_at(1e-3 * one, 1e-3 * one, turb.velocity_gradient(u, w, 0.01, 0.005),
                                    turb.Coefficients())
    assert float(Cd_e[3, 3]) == pytest.approx((2 / 3) / (7.4 + a))


def test_decaying_homogeneous_turbulence_follows_the_analytic_decay():
    """dk/dt = -eps, deps/dt = -C2eps eps^2/k: k = k0 (1 + (C2eps-1) eps0 t/k0)^(-1/(C2eps-1)),
    through the solver's transport step (advection, diffusion, implicit sinks)."""
    scene = tank(0.4, 0.19, height=0.2)
    solver, plan, params = make(scene, 1.0, turbulence="k-epsilon")
    assert solver.turbulent
    k0, e0 = 1e-3, 2e-3
    s0 = solver.init(params)
    s0 = type(s0)(**{**s0.__dict__, "k": jnp.full_like(s0.k, k0), "eps": jnp.full_like(s0.eps, e0)})
    solver.init = lambda p, s=s0: s
    state, obs, _ = run(solver, params, plan, progress=False)
    c2 = solver.coefficients.C2eps
    t = plan.t_end
    k_exact = k0 * (1 + (c2 - 1) * e0 * t / k0) ** (-1 / (c2 - 1))
    e_exact = e0 * (1 + (c2 - 1) * e0 * t / k0) ** (-c2 / (c2 - 1))
    centre = (plan.nx // 2, 4)
    assert float(state.k[centre]) == pytest.approx(k_exact, rel=0.01)
    assert float(state.eps[centre]) == pytest.approx(e_exact, rel=0.01)
    assert float(jnp.max(jnp.abs(state.u))) < 1e-6  # homogeneous turbulence drives no mean flow


def test_k_and_eps_stay_positive_in_the_dam_break():
    scene = tank(0.6, 0.0, height=0.4, gauges=(0.55,), column=Column(0.1, 0.2))
    solver, plan, params = make(scene, 0.24, turbulence="k-epsilon")  # before the front meets the far wall
    state, obs, _ = run(solver, params, plan, progress=False)
    wet = state.F >= 0.5
    assert float(jnp.min(state.k)) > 0 and float(jnp.min(state.eps)) > 0
    assert np.all(np.isfinite(np.asarray(state.k))) and float(jnp.max(jnp.where(wet, state.k, 0))) > 1e-6
    vol = np.asarray(obs.water_volume)
    assert abs(vol[-1] / vol[0] - 1) < 1e-6
