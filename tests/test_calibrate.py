"""Calibration (plungerjax/calibrate.py): transforms, the misfit, errors, coarse twins."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import plungerjax as pj
from plungerjax import validation as v
from plungerjax.calibrate import (
    BOUNDS,
    calibrate,
    canonical_params,
    to_physical,
    to_unbounded,
    write_calibration,
)
from plungerjax.errors import RecordError, SceneError
from plungerjax.misfit import make_target, misfit
from plungerjax.records import Records
from plungerjax.scene import Column


# -- pieces ------------------------------------------------------------------------------
@pytest.mark.parametrize("name, value", [("friction", 0.66), ("alpha", 0.07), ("offset", -0.02)])
def test_transform_round_trip_stays_in_bounds(name, value):
    jax.config.update("jax_enable_x64", True)
    u = to_unbounded(name, jnp.asarray(value), BOUNDS[name])
    assert float(to_physical(name, u, BOUNDS[name])) == pytest.approx(value, rel=1e-12)
    lo, hi = BOUNDS[name]
    for far in (-50.0, 50.0):
        assert lo <= float(to_physical(name, jnp.asarray(far), BOUNDS[name])) <= hi


def _records(t, eta, x=(0.4,)):
    return Records(time=jnp.asarray(t), eta=jnp.asarray(eta), x=jnp.asarray(x), source="test")


def test_misfit_recovers_a_known_clock_offset_gradient():
    """A record that is the simulated sine shifted by tau: J(tau) is 0 at tau and its
    derivative there matches central differences of the interpolated record."""
    jax.config.update("jax_enable_x64", True)
    t_sim = np.arange(0, 1.0001, 0.01)
    t_rec = np.arange(-0.1, 1.1, 0.002)
    tau = 0.02
    eta_rec = 0.01 * np.sin(2 * np.pi * (t_rec - tau))[:, None]  # record clock = sim clock + tau
    sim = jnp.asarray(0.01 * np.sin(2 * np.pi * t_sim))[:, None]
    target = make_target(_records(t_rec, eta_rec), t_sim, None, (-0.05, 0.05))
    j = lambda off: misfit(jnp.asarray(t_sim), sim, target, off)
    assert float(j(tau)) < 1e-4 * float(j(0.0))
    g = float(jax.grad(j)(0.0))
    fd = float(j(1e-4) - j(-1e-4)) / 2e-4
    assert g < 0 and abs(g / fd - 1) < 0.02


def test_central_difference_is_the_derivative_of_the_box_filtered_misfit():
    """gradient="central": (J(u + h) - J(u - h)) / 2h is exactly d/du of the filtered
    J_h(u) = (1/2h) int J over [u - h, u + h]; the mean of the two values is J_h to O(h^2)."""
    from plungerjax.descent import central_difference as _central

    h, a = 0.2, 0.3

    def antiderivative(x):
        return -jnp.cos(3 * x) / 3 + x**5 / 5  # of J = sin(3x) + x^4

    def filtered(x):
        return (antiderivative(x + h) - antiderivative(x - h)) / (2 * h)

    value, grad = _central(lambda u: jnp.sin(3 * u["a"]) + u["a"] ** 4, {"a": jnp.asarray(a)}, {"a": h})
    assert float(grad["a"]) == pytest.approx(float(jax.grad(filtered)(a)), rel=1e-12)
    assert abs(float(value) - float(filtered(a))) <= h**2 / 3 * 12  # trapezoid error, |J''| <= 12 on [0.1, 0.5]


def test_standard_errors_of_a_linear_fit_are_the_textbook_ones():
    """Residuals linear in the parameters, r = a k + b - y: sigma^2 (A^T A)^-1 with sigma
    the residual RMS over n - 2 degrees of freedom (noise=None), by both Jacobians."""
    from plungerjax.misfit import Target, standard_errors

    t = jnp.linspace(0.0, 1.0, 11)
    y = 2.0 * t + 1.0 + 0.01 * jnp.cos(7.0 * t)
    target = Target(time=t, eta=y[:, None], weights=jnp.ones(1), mask=jnp.ones(11))

    def residuals(p):
        return (p["a"] * t + p["b"] - y)[:, None]

    p = {"a": jnp.asarray(2.0), "b": jnp.asarray(1.0)}
    design = np.stack([np.asarray(t), np.ones(11)], axis=1)
    sigma = np.sqrt(np.sum(np.asarray(residuals(p)) ** 2) / 9)
    expected = sigma * np.sqrt(np.diag(np.linalg.inv(design.T @ design)))
    for widths in (None, {"a": 0.1, "b": 0.1}):
        err, noise = standard_errors(residuals, p, target, None, widths)
        assert noise == pytest.approx(sigma, rel=1e-12)
        assert [err["a"], err["b"]] == pytest.approx(list(expected), rel=1e-9)


def test_records_outside_the_window_and_bad_params_are_refused():
    t_sim = np.arange(0, 1.0001, 0.01)
    with pytest.raises(RecordError, match="no overlap"):
        make_target(_records([5.0, 6.0, 7.0], np.zeros((3, 1))), t_sim, None, (0.0, 0.0))
    with pytest.raises(SceneError, match="weights"):
        make_target(_records(t_sim, np.zeros((t_sim.size, 1))), t_sim, None, (0.0, 0.0), weights=[-1.0])
    with pytest.raises(SceneError, match="param"):
        canonical_params("mu,viscosity")
    scene = pj.from_name("L10H10P3")
    rec = _records(t_sim, np.zeros((t_sim.size, 2)), x=(0.4, 0.85))
    plan = pj.plan(scene, "rans", resolution="coarse", t_end=0.1)
    with pytest.raises(SceneError, match="alpha.*sph solver"):
        calibrate(scene, "rans", rec, "alpha", plan=plan)
    sph_plan = pj.plan(scene, "sph", resolution="coarse", t_end=0.1, box_motion="prescribed")
    with pytest.raises(SceneError, match="friction.*dynamic box"):
        calibrate(scene, "sph", rec, "mu", plan=sph_plan)
    with pytest.raises(RecordError, match="the scene's"):
        calibrate(scene, "rans", _records(t_sim, np.zeros((t_sim.size, 1)), x=(0.3,)), "mu", plan=plan)
    bad = _records(t_sim, np.where(t_sim[:, None] > 0.5, np.nan, 0.0) * np.ones((1, 2)), x=(0.4, 0.85))
    with pytest.raises(RecordError, match="NaN"):
        calibrate(scene, "rans", bad, "mu", plan=plan)
    with pytest.raises(SceneError, match="start.friction"):
        calibrate(scene, "rans", rec, "mu", start={"mu": 5.0}, plan=plan)


# -- twins (coarse, short, at most 5 iterations) -------------------------------------------
def _twin_scene(start, gauge, t_end, height=0.45):
    return pj.Scene(name="twin", flume=pj.Flume(length=0.5, height=height), water=pj.Water(depth=0.1),
                    box=pj.Box(length=0.1, start=start), gauges=pj.Gauges((gauge,)),
                    run=pj.RunSettings(t_end=t_end, resolution="coarse", precision="float64"))


def _twin(solver, scene, param, truth, start, tmp_path=None, **kw):
    from plungerjax.simulate import simulate

    jax.config.update("jax_enable_x64", True)
    plan = pj.plan(scene, solver)
    ref = simulate(scene, solver, scene.params().replace(**{param: truth}), plan, progress=False)
    rec = Records(time=ref.gauges.time, eta=ref.gauges.eta, x=ref.gauges.x, source="twin")
    fit = calibrate(scene, solver, rec, (param,), start={param: start}, plan=plan, max_iter=5, progress=True, **kw)
    h = fit.history
    print(f"\n{solver} twin: {param} {h[param]}, loss {h['loss']}, stopped {fit.stopped}")
    assert h["loss"][-1] <= 0.1 * h["loss"][0]  # an order of magnitude
    assert abs(fit.values[param] - truth) <= 0.2 * abs(start - truth)  # most of the way
    if tmp_path is not None:
        import h5py

        path = write_calibration(fit, tmp_path / "twin-calibration.h5")
        with h5py.File(path) as f:
            assert float(f[f"fit/{param}"][()]) == pytest.approx(fit.values[param])
            assert f["history/loss"].shape == f[f"history/grad_{param}"].shape == (fit.iterations + 1,)
            assert "run/gauges/eta" in f
        # the fitted run is the last evaluation's own forward pass: the same as a plain run at the fitted value
        plain = simulate(scene, solver, scene.params().replace(**{param: fit.values[param]}), plan, progress=False)
        np.testing.assert_allclose(np.asarray(fit.result.gauges.eta), np.asarray(plain.gauges.eta), rtol=0, atol=1e-12)
    return fit


@pytest.mark.slow  # CI checks the grid's reverse mode in mu against central differences (test_rans_box.py)
def test_grid_twin_recovers_friction(tmp_path):
    """Grid, box starting 3 cm under the SWL (friction acts from the release), gauge at
    0.25 m, 0.2 s: records with mu = 0.66, start at 0.2."""
    _twin("rans", _twin_scene(-0.03, 0.25, 0.2), "friction", 0.66, 0.2, tmp_path)


def test_sph_twin_recovers_alpha_in_the_dam_break():
    """SPH, dam break n^2 = 1 (10 x 10 cm column), gauge at 0.15 m, 0.15 s, coarse,
    float64: records with alpha = 0.07, start at 0.02. In this window the misfit falls
    monotonically towards the truth from both sides and reverse mode equals central
    differences (calibrate/landscape.py); over 0.3 s the same flow is chaotic (below)."""
    scene = v.tank(0.6, 0.0, height=0.4, gauges=(0.15,), column=Column(0.1, 0.1))
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=0.15, resolution="coarse", precision="float64"))
    fit = _twin("sph", scene, "alpha", 0.07, 0.02, uncertainty=1e-3)
    # the standard error for 1 mm records is the Gauss-Newton bound sigma / |d eta / d alpha|,
    # here with the derivative by central differences of two plain runs
    from plungerjax.simulate import simulate

    a, d, plan = fit.values["alpha"], 1e-5, pj.plan(scene, "sph")
    up, down = (np.asarray(simulate(scene, "sph", scene.params().replace(alpha=a + s * d), plan,
                                    progress=False).gauges.eta) for s in (1, -1))
    expected = 1e-3 / np.sqrt(np.sum(((up - down) / (2 * d)) ** 2))
    print(f"standard error of alpha for 1 mm records: {fit.standard_error['alpha']:.4g} (differences {expected:.4g})")
    assert fit.noise == 1e-3
    assert fit.standard_error["alpha"] == pytest.approx(expected, rel=0.01)


def test_sph_twin_with_the_box_filtered_gradient(tmp_path):
    """The same twin by gradient="central" (two forward runs an evaluation, no reverse
    pass): the mode for windows where SPH is chaotic (calibrate/landscape.py; the paper-
    spacing study is calibrate/twins.py --study sph-alpha-box --gradient central)."""
    scene = v.tank(0.6, 0.0, height=0.4, gauges=(0.15,), column=Column(0.1, 0.1))
    scene = scene.replace(run=dataclasses.replace(scene.run, t_end=0.15, resolution="coarse", precision="float64"))
    _twin("sph", scene, "alpha", 0.07, 0.02, tmp_path, gradient="central", smoothing=0.05)


@pytest.mark.slow  # 71 s on one core; CI has the dam-break twins above
def test_sph_twin_recovers_alpha_through_the_box_impact():
    """SPH, aerial start, gauge at 0.2 m, 0.2 s: records with alpha = 0.07, start at 0.02.

    Past the predictability horizon (~0.14 s here, calibrate/landscape.py): the misfit is
    not monotone in alpha (J(0.03) = 5.3e-4 < J(0.04) = 1.2e-3 cm^2) and at alpha = 0.02
    reverse mode gives -10.1 where central differences give -0.49 (step 1e-3). Measured:
    the fit still reaches 0.0699 in 4 iterations, because L-BFGS's secant step from
    alpha = 0.0398 lands at 0.077, inside the truth's basin (about +-0.01 wide at this
    spacing, where runs stay correlated). At the paper spacing the reverse gradient has
    the wrong sign at 0.02 and the fit stops at its first line search; gradient="central"
    recovers 0.0702 there (calibrate/twins.py --study sph-alpha-box)."""
    _twin("sph", _twin_scene(0.01, 0.2, 0.2, height=0.3), "alpha", 0.07, 0.02)


# -- box records and identifiability (the still-water box: friction acts, runs are cheap) ---
def _box_twin_scene(t_end=0.4):
    scene = pj.from_name("L10H18P3")
    return scene.replace(run=dataclasses.replace(scene.run, t_end=t_end, resolution="coarse", precision="float64"))


def _box_record(scene, plan, mu, sigma, rate=25.0, seed=0):
    """The box bottom at mu, sampled at `rate` Hz with Gaussian noise sigma [m]."""
    from plungerjax.simulate import simulate
    from plungerjax.trajectory import Trajectory

    ref = simulate(scene, "hydrostatic", scene.params().replace(friction=mu), plan, progress=False)
    t = np.arange(0.0, scene.run.t_end + 1e-9, 1.0 / rate)
    z = np.interp(t, np.asarray(ref.body.time), np.asarray(ref.body.z))
    z = z + sigma * np.random.default_rng(seed).standard_normal(t.size)
    return Trajectory.from_arrays(t, z, "twin box record")


def _deep_scene(depth=0.30, t_end=0.6):
    return pj.Scene(name="deep", flume=pj.Flume(length=1.0, height=depth + 0.2), water=pj.Water(depth=depth),
                    box=pj.Box(length=0.1, start=0.03), gauges=pj.Gauges((0.4,)),
                    run=pj.RunSettings(t_end=t_end, resolution="coarse", precision="float64"))


def test_a_box_record_pins_the_side_wall_friction(capsys):
    """The paper's box falling through 0.30 m of still water (side-wall friction grows with
    the depth), a record of its bottom at mu = 0.66 (1 mm noise, 25 Hz): before fitting, the
    standard error of mu at the start 0.2 is under the default limit (half of 0.2); the fit
    from 0.2 recovers mu within 5% and within three standard errors, at a misfit of the
    noise's size (chi^2 per residual ~ 1)."""
    jax.config.update("jax_enable_x64", True)
    scene = _deep_scene()
    plan = pj.plan(scene, "hydrostatic", friction_model="sidewall")
    body = _box_record(scene, plan, 0.66, 1e-3)
    from plungerjax.calibrate import identifiability

    ident = identifiability(scene, "hydrostatic", None, "mu", start={"mu": 0.2}, plan=plan, body_records=body,
                            body_noise=1e-3, progress=False)
    assert 0 < ident.standard_error["friction"] < ident.max_standard_error["friction"] == 0.5 * 0.2
    fit = calibrate(scene, "hydrostatic", None, "mu", start={"mu": 0.2}, plan=plan, body_records=body,
                    body_noise=1e-3, max_iter=15, progress=True)
    mu, se = fit.values["friction"], fit.standard_error["friction"]
    assert abs(mu - 0.66) <= 0.05 * 0.66 and abs(mu - 0.66) <= 3 * se
    assert fit.loss_units == "chi^2 per residual" and 0.3 < fit.loss < 3.0
    assert "identifiability" in capsys.readouterr().err


def test_records_that_cannot_pin_a_parameter_are_refused_before_fitting():
    """Case III's still-water box (side-wall friction) is down by 0.25 s: its record cannot
    pin mu from 0.2 and the fit refuses with the number. The excess model presses it on no
    wall: mu changes nothing, its standard error is infinite, the fit refuses (forced, the
    zero gradient is the error). A box record in millimetres, one without its noise, and
    gauge records without theirs beside a box record are clear errors."""
    jax.config.update("jax_enable_x64", True)
    scene = _box_twin_scene()
    plan = pj.plan(scene, "hydrostatic", friction_model="sidewall")
    body = _box_record(scene, plan, 0.66, 1e-3)
    # Case III's still-water box reaches the bottom by 0.25 s: 1 mm at 25 Hz gives mu +- 0.2 from 0.2
    with pytest.raises(SceneError, match=r"standard_error.friction = 0.19.*<= 0.1"):
        calibrate(scene, "hydrostatic", None, "mu", start={"mu": 0.2}, plan=plan, body_records=body, body_noise=1e-3,
                  progress=False)
    excess = pj.plan(scene, "hydrostatic")
    with pytest.raises(SceneError, match="standard_error.friction.*cannot pin friction"):
        calibrate(scene, "hydrostatic", None, "mu", plan=excess, body_records=body, body_noise=1e-3, progress=False)
    with pytest.raises(SceneError, match="gradient is exactly 0"):
        calibrate(scene, "hydrostatic", None, "mu", plan=excess, body_records=body, body_noise=1e-3, progress=False,
                  force=True)
    from plungerjax.trajectory import Trajectory

    mm = Trajectory.from_arrays(np.asarray(body.time), np.asarray(body.z) * 1e3, "box_mm.csv")
    with pytest.raises(RecordError, match="box bottom z from .* to 210.*millimetres"):
        calibrate(scene, "hydrostatic", None, "mu", plan=plan, body_records=mm, body_noise=1e-3, progress=False)
    with pytest.raises(SceneError, match="body_noise"):
        calibrate(scene, "hydrostatic", None, "mu", plan=plan, body_records=body, progress=False)
    t = np.asarray(body.time)
    gauges = Records(time=t, eta=np.zeros((t.size, 2)), x=scene.gauges.x, source="g")
    with pytest.raises(SceneError, match="noise.*weighs them"):
        calibrate(scene, "hydrostatic", gauges, "mu", plan=plan, body_records=body, body_noise=1e-3, progress=False)


def test_a_fit_stops_where_the_run_trips_a_guard():
    """A run past its guards is not fitted: at three times the planned step the twin's CFL
    reaches ~0.6 (limit 0.5) while every value stays finite, which the misfit alone never
    saw; the loss is NaN there, so the fit stops with the parameters (a line search
    steps back from such a trial instead). Central differences: forward runs only, cheap."""
    jax.config.update("jax_enable_x64", True)
    scene = _twin_scene(0.03, 0.25, 0.2)
    plan = pj.plan(scene, "rans", dt_scale=3.0)
    t = np.arange(0, 0.2001, 0.01)
    with pytest.raises(SceneError, match="tripped a guard at these parameters: friction = 0.2"):
        calibrate(scene, "rans", _records(t, np.zeros((t.size, 1)), x=(0.25,)), "mu", start={"mu": 0.2},
                  plan=plan, max_iter=1, progress=False, gradient="central")
