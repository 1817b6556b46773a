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
        errors.append(float(solver.added_mass(solver.init(params))) / exact - 1)
    print(f"\nadded mass / (rho pi L^2/4) - 1: coarse {errors[0]:+.4f}, paper {errors[1]:+.4f}")
    assert abs(errors[1]) < 0.03 and abs(errors[1]) < abs(errors[0])


def test_impact_exchanges_momentum_with_the_added_mass():
    """The flat bottom slams into the water (Case II, P3, contact at 0.078 s, 0.77 m/s):
    2 ms later the box moves at M W_c / (M + M_a) (momentum shared with the water it set
    moving, M_a from the pressure impulse at contact), plus the 2 ms of net weight;
    within 3% at the paper grid, and closer than at the coarse grid. With the force
    read in the rows the bottom left (the step's start), the impulse was lost: 0.63 m/s."""
    t_c = np.sqrt(2 * 0.03 / G)
    W_c, M = G * t_c, 1330 * 0.1 * 0.1
    errors = []
    for res in ("coarse", "paper"):
        scene = pj.from_name("L10H10P3")
        plan = pj.plan(scene, "rans", resolution=res, precision="float64", t_end=0.08)
        solver = get_solver("rans", scene, plan)
        params = scene.params().astype(jnp.float64)
        touching = solver.init(params.replace(start=jnp.asarray(-0.0003)))
        M_a = float(solver.added_mass(touching))
        state, _, _ = run(solver, params, plan, progress=False)
        expected = (M * W_c + M * G * (float(state.t) - t_c)) / (M + M_a)
        errors.append(-float(state.body.w) / expected - 1)
        print(f"\nimpact, {res}: M_a = {M_a:.2f} kg/m, W = {-float(state.body.w):.4f}, "
              f"momentum sharing {expected:.4f} m/s")
    assert abs(errors[1]) < 0.03 and abs(errors[1]) < abs(errors[0])
