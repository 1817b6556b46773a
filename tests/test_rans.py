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
def test_dam_break_against_martin_moyce(shared_data, n2):
    """Front Z(T) RMS error <= 10% at the coarse preset (fitted gate shift |dT| <= 0.3);
    residual height H(tau) within 0.05; no flotsam; volume conserved."""
    r = v.dam_break(n2, shared_data, "coarse")
    print(f"\ndam break n^2={n2}: front RMS {r['front_rms']:.3f} at dT = {r['shift_dT']:+.2f}")
    assert r["front_rms"] < 0.10
    assert r["height_max_error"] < 0.05
    assert r["connected_fraction"] > 0.999
    assert abs(r["volume_change"]) < 1e-6


# both slow (CI budget: 0.3 took 65 s of a 22-min CI on 2026-12-14); the paper-grid run of
# benchmarks/grid_validation.py holds the same claims
@pytest.mark.parametrize(("eps", "celerity_bound"), [pytest.param(0.1, 0.03, marks=pytest.mark.slow),
                                                     pytest.param(0.3, 0.01, marks=pytest.mark.slow)])
def test_solitary_wave_celerity_and_amplitude(shared_data, eps, celerity_bound):
    """A/h = 0.1 and 0.3 over 10 depths: celerity within 1% of the exact Euler value
    (A/h = 0.1: 3%, its crest is two cells high on the coarse grid; the 1% claim is
    checked at the paper grid in benchmarks/grid_validation.py), crest kept within 3%."""
    r = v.solitary(eps, shared_data, "coarse")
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


def test_a_trapped_bubble_keeps_its_volume_and_the_water_stays_still():
    """Air enclosed by water carries the water's pressure (freesurface.py): still water
    with a bubble stays still. Held at p = 0, the bubble would suck the water in."""
    scene = tank(0.3, 0.1)
    solver, plan, params = make(scene, 0.3)
    state = solver.init(params)
    i0, j0 = int(0.1 / plan.dx), int(0.04 / plan.dz)
    F = state.F.at[i0:i0 + 3, j0:j0 + 4].set(0.0)
    v.start_from(solver, type(state)(**{**state.__dict__, "F": F}))
    state, obs, _ = run(solver, params, plan, progress=False)
    assert float(jnp.max(jnp.abs(state.u))) < 1e-6 and float(jnp.max(jnp.abs(state.w))) < 1e-6
    assert abs(float(jnp.sum(state.F[i0:i0 + 3, j0:j0 + 4]))) < 1e-9  # the void is still empty
