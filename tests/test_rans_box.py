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

