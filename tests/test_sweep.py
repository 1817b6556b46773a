"""Sweeps (plungerjax/sweep.py): members equal single runs, sharding, files, errors."""

import json
import os
import subprocess
import sys

import jax
import numpy as np
import pytest

import plungerjax as pj
from plungerjax.errors import SceneError
from plungerjax.simulate import simulate
from plungerjax.sweep import canonical_axes, members, parse_values, read_sweep, sweep


# -- the members -----------------------------------------------------------------------
def test_product_and_zip_of_axes():
    axes = canonical_axes({"drop_height": [0.0, 0.03], "mu": [0.3, 0.5, 0.66]})
    prod = members(axes, "product")
    assert list(prod) == ["start", "friction"] and len(prod["start"]) == 6
    assert set(zip(prod["start"], prod["friction"])) == {(s, m) for s in (0.0, 0.03) for m in (0.3, 0.5, 0.66)}
    with pytest.raises(SceneError, match="equal length"):
        members(axes, "zip")
    z = members(canonical_axes({"start": [0.0, 0.03], "mu": [0.3, 0.5]}), "zip")
    assert list(zip(z["start"], z["friction"])) == [(0.0, 0.3), (0.03, 0.5)]


@pytest.mark.parametrize("axes, match", [
    ({"height": [1.0]}, "sweep axis"), ({"mu": []}, "non-empty"), ({"mu": [0.1, float("nan")]}, "finite"),
    ({"mu": [0.1], "friction": [0.2]}, "given once"), ({}, "at least one"),
    ({"density": [1000.0, 0.0]}, "sweep.density = 0.0: allowed > 0"), ({"alpha": [-0.1]}, ">= 0"),
])
def test_bad_axes_name_the_axis(axes, match):
    with pytest.raises(SceneError, match=match):
        canonical_axes(axes)


def test_value_specs():
    np.testing.assert_allclose(parse_values("-0.03:0.06:10", "drop-height"), np.linspace(-0.03, 0.06, 10))
    np.testing.assert_allclose(parse_values("0.06,0.10,0.18", "depth"), [0.06, 0.10, 0.18])
    for bad in ("1:2", "a,b", "0:1:0"):
        with pytest.raises(SceneError, match="START:STOP:COUNT"):
            parse_values(bad, "depth")


def test_invalid_members_are_refused_before_any_run():
    scene = pj.from_name("L10H10P3")
    with pytest.raises(SceneError, match="sweep member 1: box.start"):
        sweep(scene, "rans", resolution="coarse", t_end=0.01, start=[0.0, -0.2])
    with pytest.raises(SceneError, match="sweep.length = -0.05: allowed > 0"):
        sweep(scene, "sph", resolution="coarse", t_end=0.01, box_length=[0.1, -0.05])
    with pytest.raises(SceneError, match="sweep member 0: box.length"):  # longer than the flume
        sweep(scene, "rans", resolution="coarse", t_end=0.01, length=[50.0])
    with pytest.raises(SceneError, match=r"sweep member 1: length = 0.055.*5.5 cells must be whole"):
        sweep(scene, "rans", resolution="coarse", t_end=0.01, length=[0.1, 0.055])  # front inside a column


# -- members equal single runs -------------------------------------------------------------
def _compare_with_single_runs(sw, scene, solver, indices):
    """Each member against a single run of its own scene and parameters with the
    sweep's plan (SPH: its own particles, unpadded)."""
    from plungerjax.sweep import _geometry, member_scene

    for i in indices:
        p = scene.params().replace(**{k: v[i] for k, v in sw.values.items()})
        own = member_scene(scene, **_geometry(sw.values, i))
        single = simulate(own, solver, p, sw.result.plan, progress=False)
        d_eta = np.max(np.abs(np.asarray(single.gauges.eta) - np.asarray(sw.result.gauges.eta[i])))
        d_z = np.max(np.abs(np.asarray(single.body.z) - np.asarray(sw.result.body.z[i])))
        print(f"\n{solver} member {i}: |d eta| {d_eta:.3g} m, |d z| {d_z:.3g} m")
        assert d_eta <= 1e-10 and d_z <= 1e-10
        assert np.max(np.abs(np.asarray(single.gauges.eta))) > 1e-5  # a wave was made


def test_grid_sweep_members_equal_single_runs(tmp_path):
    """Float64, coarse, 0.08 s (the box enters the water at 0.05 s): depth, start and box
    length zipped (0.05 and 0.10 m: another cut-cell footprint on the same grid), each
    member against a single run of its own scene with the sweep's (envelope) plan, to
    1e-10 m (measured 6e-11 and 6e-12 m: the CG stops at a relative 1e-10)."""
    jax.config.update("jax_enable_x64", True)
    scene = pj.from_name("L10H10P3")
    sw = sweep(scene, "rans", mode="zip", resolution="coarse", precision="float64", t_end=0.08, out=tmp_path,
               depth=[0.10, 0.12], start=[0.02, 0.03], length=[0.05, 0.10])
    assert sw.result.gauges.eta.shape[:1] == (2,) and not sw.failed
    assert sw.result.plan.u_max == pj.plan(pj.from_name("L10H10P3").replace(
        water=pj.Water(depth=0.12)), "rans", resolution="coarse").u_max  # the envelope: deepest, highest
    _compare_with_single_runs(sw, scene, "rans", [0, 1])
    back = read_sweep(tmp_path / "L10H10P3-rans-sweep.h5")
    np.testing.assert_array_equal(back.values["depth"], [0.10, 0.12])
    np.testing.assert_array_equal(np.asarray(back.result.gauges.eta), np.asarray(sw.result.gauges.eta))
    assert np.asarray(back.result.body.t_stop).shape == (2,)


def test_sph_sweep_members_equal_single_runs():
    """Float64, coarse, 0.04 s, a 0.5 m flume: start, alpha, depth and box length zipped;
    member 1 (8 cm of water, a 5 cm box starting submerged) has fewer water and box
    particles than the envelope and runs padded with inactive ones; each member against a
    single run of its own, unpadded scene to 1e-10 m."""
    jax.config.update("jax_enable_x64", True)
    scene = pj.Scene(name="short", flume=pj.Flume(length=0.5, height=0.3), water=pj.Water(depth=0.1),
                     box=pj.Box(length=0.1, start=0.01), gauges=pj.Gauges((0.2,)))
    sw = sweep(scene, "sph", mode="zip", resolution="coarse", precision="float64", t_end=0.04,
               start=[0.01, -0.01], alpha=[0.05, 0.1], depth=[0.10, 0.08], length=[0.10, 0.05])
    _compare_with_single_runs(sw, scene, "sph", [0, 1])
    assert float(sw.result.body.z[1, -1]) < 0.07  # the submerged box sank


_SHARDED = r"""
import json, sys
import jax
jax.config.update("jax_enable_x64", True)
import numpy as np
import plungerjax as pj
from plungerjax.sweep import sweep
assert len(jax.devices()) == 2, jax.devices()
scene = pj.from_name("L10H10P3")
kw = dict(resolution="coarse", precision="float64", t_end=0.3, start=[0.0, 0.01, 0.02], mu=[0.66])
a = sweep(scene, "hydrostatic", n_devices=2, **kw)
assert a.devices == 2, a.devices
b = sweep(scene, "hydrostatic", n_devices=1, **kw)
print(json.dumps({"d": float(np.max(np.abs(np.asarray(a.result.gauges.eta) - np.asarray(b.result.gauges.eta)))),
                  "dz": float(np.max(np.abs(np.asarray(a.result.body.z) - np.asarray(b.result.body.z)))),
                  "n": a.n, "moved": float(np.max(np.abs(np.asarray(a.result.body.z[:, -1] - a.result.body.z[:, 0]))))}))
"""


def test_sharded_sweep_equals_unsharded():
    """Two host devices (XLA_FLAGS, in a fresh process): 3 members padded to 4, sharded.
    The sharding is the driver's, the same for every solver; the hydrostatic solver keeps
    the fresh process's compile short."""
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2", JAX_PLATFORMS="cpu")
    out = subprocess.run([sys.executable, "-c", _SHARDED], env=env, capture_output=True, text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["n"] == 3 and r["d"] <= 1e-12 and r["dz"] <= 1e-12 and r["moved"] > 0.01


def test_sweep_figure_overlays_two_sweeps(tmp_path):
    """The hydrostatic solver (no waves: leading-wave height NaN); a figure with two
    sweeps overlaid."""
    from plungerjax.plots import plot_sweep
    from plungerjax.sweep import leading_waves

    scene = pj.from_name("L10H10P3")
    kw = dict(resolution="coarse", t_end=0.3)
    a = sweep(scene, "hydrostatic", start=[0.0, 0.02, 0.03], **kw)
    b = sweep(scene, "hydrostatic", start=[0.0, 0.03], density=[1330.0], **kw)
    png = tmp_path / "sweep.png"
    fig = plot_sweep([a, b], png)
    assert png.stat().st_size > 10_000 and fig.axes[0].lines
    assert leading_waves(a)["height"].shape == (3, 2)


def test_a_member_past_a_guard_is_reported_and_masked():
    """The driver's batch (toy oscillator): a member with negative damping grows past the
    guard |x| <= 10; it is reported with the step, time and cause, and masked to NaN."""
    import jax.numpy as jnp
    from toy import Oscillator, ToyParams, toy_plan

    from plungerjax.progress import ProgressBar
    from plungerjax.sweep import _mask_failed, _run_batch

    jax.config.update("jax_enable_x64", True)
    plan = toy_plan(n_steps=4000)
    params = ToyParams(damping=jnp.asarray([0.3, -3.0]), stiffness=jnp.asarray([4.0, 4.0]))
    obs, failed = _run_batch(Oscillator(plan), params, plan, None, ProgressBar(1.0, enabled=False), 0.0)
    assert list(failed) == [1] and "|x|" in failed[1] and "step" in failed[1]
    masked = _mask_failed(obs, failed)
    assert np.all(np.isnan(masked.z[1])) and np.all(np.isfinite(masked.z[0]))


def test_loop_strategy_equals_vmap():
    """strategy="loop" (one compiled chunk, members in turn) gives the vmapped result."""
    jax.config.update("jax_enable_x64", True)
    scene = pj.from_name("L10H10P3")
    kw = dict(resolution="coarse", precision="float64", t_end=0.3, start=[0.0, 0.03], density=[800.0, 1330.0])
    a = sweep(scene, "hydrostatic", **kw)
    b = sweep(scene, "hydrostatic", strategy="loop", **kw)
    np.testing.assert_allclose(np.asarray(b.result.body.z), np.asarray(a.result.body.z), rtol=0, atol=1e-12)
    assert b.n == 4


def test_a_sweep_over_density_plans_for_its_heaviest_box():
    """The speed bound grows with box density above the paper's 1330 kg/m^3
    (plan.speed_bound; the stability map's 3000 kg/m^3 boxes broke the CFL guard at the
    planned dt when it did not), and a density sweep's shared plan takes its heaviest
    member's bound (density is a parameter, not geometry)."""
    import dataclasses

    from plungerjax.plan import speed_bound

    scene = pj.from_name("L10H10P3")
    heavy = scene.replace(box=dataclasses.replace(scene.box, density=3000.0))
    light = scene.replace(box=dataclasses.replace(scene.box, density=500.0))
    assert speed_bound(heavy) == pytest.approx(speed_bound(scene) * (3000 / 1330) ** 0.75)
    assert speed_bound(light) == speed_bound(scene)
    sw = sweep(scene, "hydrostatic", resolution="coarse", t_end=0.05, density=[500.0, 3000.0], progress=False)
    assert sw.result.plan.u_max == pytest.approx(speed_bound(heavy))
