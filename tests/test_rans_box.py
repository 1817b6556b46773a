"""The falling box on the grid: free fall, the paper's cases at the coarse preset, volume."""

import jax.numpy as jnp
import numpy as np
import pytest

import plungerjax as pj
from plungerjax.scene import G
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


@pytest.mark.parametrize("name", ["L10H10M3", "L10H10P3", "L10H18P3"])
def test_the_papers_cases_fall_stop_and_conserve_volume(name):
    """Cases I-III at the coarse preset: the box reaches the bottom and is held, a wave
    leaves toward the gauges, water volume (domain + outflow) conserved to 1e-5."""
    scene, plan, solver, params = case(name, 1.0)
    state, obs, _ = run(solver, params, plan, progress=False)
    z = np.asarray(obs.z)
    assert float(state.body.held) == 1.0 and 0.1 < float(state.body.t_stop) < 0.8
    assert z[-1] < plan.stop_length and z[-1] > 0
    eta = np.asarray(obs.eta)
    assert eta[:, 0].max() > 0.1 * scene.water.depth  # a leading wave passed x = 0.40 m
    vol = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics["outflow_volume"])
    assert abs(vol[-1] / vol[0] - 1) < 1e-5


def _misfit(name, t_end, param, friction_model="excess"):
    scene = pj.from_name(name)
    plan = pj.plan(scene, "rans", resolution="coarse", precision="float64", t_end=t_end,
                   friction_model=friction_model, turbulence="laminar")
    solver = get_solver("rans", scene, plan)
    base = scene.params().astype(jnp.float64)

    def loss(v):
        from plungerjax.simulate import rollout

        _, obs, _ = rollout(solver, base.replace(**{param: v}), plan, checkpoint=True)
        return jnp.mean(obs.eta**2) / scene.water.depth**2 + jnp.mean(obs.z**2)

    return loss, getattr(base, param)


@pytest.mark.parametrize("param,delta,model", [("start", 1e-5, "excess"), ("friction", 1e-3, "coulomb")])
def test_gradient_of_the_gauge_misfit_matches_finite_differences(param, delta, model):
    """Through impact and the bottom stop (Case I, 0.45 s), float64, coarse."""
    import jax

    loss, v0 = _misfit("L10H10M3", 0.45, param, model)
    g = float(jax.grad(loss)(v0))
    fd = float((loss(v0 + delta) - loss(v0 - delta)) / (2 * delta))
    print(f"\nd misfit / d {param}: grad {g:.6e}, central FD {fd:.6e}")
    assert g != 0.0 and abs(g - fd) <= 0.01 * abs(fd)
