r"""The misfit between a run and records, and what records can tell of the parameters.

The gauge misfit (`misfit`)

$$ J = \frac{\sum_g w_g \, \overline{(\eta_g(t_k) - r_g(t_k + \tau))^2}}{\sum_g w_g} \quad [\mathrm{cm}^2] $$

over the output times t_k inside the window, with the records r_g interpolated linearly
to the shifted times (differentiable in the offset tau: the record's clock reads
t + tau when the simulation's reads t). A record of the box's bottom (`BodyTarget`) adds
residuals at its own samples. `make_target`, `make_body_target` check records against a
run and build the targets (errors name the record and what is wrong);
`standard_errors` gives the Gauss-Newton standard errors the residuals allow
(calibrate.py's identifiability and its fitted values' uncertainty).
"""

from __future__ import annotations

import math
import os

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .errors import RecordError, SceneError

LOSS_SCALE = 1e-4  # [m^2]: the misfit is reported in cm^2


class Target(eqx.Module):
    """Records on the simulation's side: times (n_r,), eta (n_r, n_g) [m], per-gauge
    weights (n_g,), and the window mask over the simulation's output times."""

    time: jax.Array
    eta: jax.Array
    weights: jax.Array
    mask: jax.Array  # (n_out + 1,) 1 inside the window


def interpolate_records(target: Target, t) -> jax.Array:
    """Records at times t (n_t,) -> (n_t, n_g), linear, differentiable in t."""
    return jax.vmap(lambda col: jnp.interp(t, target.time, col), in_axes=1, out_axes=1)(target.eta)


def weighted_residuals(sim_time, sim_eta, target: Target, offset) -> jax.Array:
    """The misfit's residuals [m], (n_out + 1, n_g): eta - r inside the window, each gauge
    scaled by sqrt(w_g / mean w), so that their sum of squares is n_window n_g J (J in m^2)."""
    rec = interpolate_records(target, sim_time + offset)
    scale = jnp.sqrt(target.weights / jnp.mean(target.weights))
    return (sim_eta - rec) * scale[None, :] * target.mask[:, None]


def misfit(sim_time, sim_eta, target: Target, offset) -> jax.Array:
    """J in cm^2 (module docstring): weighted mean square gauge misfit over the window."""
    r = weighted_residuals(sim_time, sim_eta, target, offset)
    return jnp.sum(r * r) / (jnp.sum(target.mask) * r.shape[1]) / LOSS_SCALE


class BodyTarget(eqx.Module):
    """A record of the box's bottom: its times (n_b,) and z (n_b,) [m], the mask of the
    samples inside the window (and the run, for every offset), and the record's noise [m].
    The residuals are taken at the record's own samples, the simulation interpolated to
    them: a box record is sparse (e.g. 25 Hz) and the box accelerates, so the record
    interpolated to the simulation's times would be off by g dt^2 / 8 (2 mm at 25 Hz)."""

    time: jax.Array
    z: jax.Array
    mask: jax.Array  # (n_b,) 1 inside the window
    sigma: float = eqx.field(static=True)


def body_residuals(sim_time, sim_z, body: BodyTarget, offset) -> jax.Array:
    """z(t_j - tau) - z_j [m] at the record's samples inside the window (the record's
    clock reads t + tau when the simulation's reads t)."""
    return (jnp.interp(body.time - offset, sim_time, sim_z) - body.z) * body.mask


def normalised_residuals(sim_time, obs, target: Target | None, body: BodyTarget | None, offset,
                         gauge_sigma: float | None) -> jax.Array:
    """Every residual over its record's noise (dimensionless): the gauges' (weighted as in
    `weighted_residuals`) over gauge_sigma, then the box's over its sigma."""
    parts = []
    if target is not None:
        parts.append(weighted_residuals(sim_time, obs.eta, target, offset).ravel() / gauge_sigma)
    if body is not None:
        parts.append(body_residuals(sim_time, obs.z, body, offset) / body.sigma)
    return jnp.concatenate(parts)


def residual_count(target: Target | None, body: BodyTarget | None) -> int:
    n = 0
    if target is not None:
        n += int(np.asarray(target.mask).sum()) * int(np.count_nonzero(np.asarray(target.weights)))
    if body is not None:
        n += int(np.asarray(body.mask).sum())
    return n


def make_body_target(body, sim_time: np.ndarray, window, offset_bounds, sigma: float, flume_height: float,
                     dtype=jnp.float64) -> BodyTarget:
    """Check a box record (a `Trajectory`: time, z of the box bottom [m]) against the run
    and build the BodyTarget; errors name the record and what is wrong."""
    from .trajectory import Trajectory

    source = str(body) if isinstance(body, (str, os.PathLike)) else "body records"
    # Trajectory's own checks: finite, 1D, increasing times
    body = Trajectory.read(body) if isinstance(body, (str, os.PathLike)) else \
        Trajectory.from_arrays(body.time, body.z, source)
    t_rec, z_rec = np.asarray(body.time, float), np.asarray(body.z, float)
    if z_rec.max() > flume_height or z_rec.min() < -0.01:
        raise RecordError(source, f"box bottom z from {z_rec.min():g} to {z_rec.max():g}: expected metres above the "
                                  f"flume bottom, 0 to {flume_height:g} m (millimetres? divide by 1000)")
    if not (isinstance(sigma, (int, float)) and sigma > 0 and math.isfinite(sigma)):
        raise SceneError("body_noise", sigma, "> 0 m (the box record's noise sigma: it weights the record)")
    lo_off, hi_off = offset_bounds
    t0, t1 = (float(sim_time[0]), float(sim_time[-1])) if window is None else map(float, window)
    # record samples whose simulated times t_j - tau stay inside the run and the window for every offset
    mask = ((t_rec - hi_off >= max(t0, float(sim_time[0])) - 1e-9)
            & (t_rec - lo_off <= min(t1, float(sim_time[-1])) + 1e-9))
    if mask.sum() < 2:
        raise RecordError(source, f"the box record covers t = {t_rec[0]:g} to {t_rec[-1]:g} s; the window is {t0:g} "
                                  f"to {t1:g} s: no overlap of two or more output times")
    return BodyTarget(time=jnp.asarray(t_rec, dtype), z=jnp.asarray(z_rec, dtype), mask=jnp.asarray(mask, dtype),
                      sigma=float(sigma))


def make_target(records, sim_time: np.ndarray, window, offset_bounds, weights=None, dtype=jnp.float64) -> Target:
    """Check the records against the run and build the Target; errors name what is wrong."""
    t_rec = np.asarray(records.time, float)
    lo_off, hi_off = offset_bounds
    t0, t1 = (float(sim_time[0]), float(sim_time[-1])) if window is None else map(float, window)
    if not t1 > t0:
        raise SceneError("window", (t0, t1), "T0 < T1 [s]")
    # simulated times whose shifted record times stay inside the record for every offset
    lo = max(t0, float(sim_time[0]), t_rec[0] - lo_off)
    hi = min(t1, float(sim_time[-1]), t_rec[-1] - hi_off)
    mask = (sim_time >= lo - 1e-9) & (sim_time <= hi + 1e-9)
    if hi <= lo or mask.sum() < 2:
        raise RecordError(records.source or "records",
                          f"records cover t = {t_rec[0]:g} to {t_rec[-1]:g} s; the window is {t0:g} to {t1:g} s and "
                          f"the run {sim_time[0]:g} to {sim_time[-1]:g} s (offsets {lo_off:g} to {hi_off:g} s): "
                          "no overlap of two or more output times")
    n_g = records.eta.shape[1]
    w = np.ones(n_g) if weights is None else np.asarray(weights, float)
    if w.shape != (n_g,) or np.any(w < 0) or not np.any(w > 0) or not np.all(np.isfinite(w)):
        raise SceneError("weights", list(np.atleast_1d(w)), f"{n_g} non-negative numbers, not all 0")
    return Target(time=jnp.asarray(t_rec, dtype), eta=jnp.asarray(records.eta, dtype),
                  weights=jnp.asarray(w, dtype), mask=jnp.asarray(mask, dtype))


def standard_errors(residuals, p: dict, target: Target | int, noise: float | None = None,
                    widths: dict | None = None) -> tuple[dict, float]:
    """Gauss-Newton (Cramer-Rao) standard errors of fitted parameters p {name: value}:
    Cov = sigma^2 (A^T A)^-1, A = d r / d p the Jacobian of the residuals r(p) (metres,
    `weighted_residuals`) at p, by forward mode (one pass per parameter). sigma: the
    records' noise [m]; None: the residual RMS with n - n_p degrees of freedom (n the
    residuals inside the window; `target` may be that count). widths: {name: h} to take A by central differences of
    half-width h instead (the Jacobian of the box-filtered residuals). Returns
    ({name: sigma_name}, sigma). A parameter the records do not depend on has an infinite
    error."""
    r = jax.jit(residuals)  # one compile for every call below (unjitted, a run would go op by op)
    if widths is None:
        jac = jax.jit(jax.jacfwd(residuals))(p)
    else:
        jac = {n: (r({**p, n: p[n] + h}) - r({**p, n: p[n] - h})) / (2 * h) for n, h in widths.items()}
    names = list(p)
    a = np.stack([np.asarray(jac[n], float).ravel() for n in names], axis=1)
    n_res = target if isinstance(target, int) else residual_count(target, None)
    if noise is None:
        res = np.asarray(r(p), float).ravel()
        noise = float(np.sqrt(np.sum(res**2) / max(n_res - len(names), 1)))
    return dict(zip(names, _errors_from_jacobian(a, noise), strict=True)), noise


def _errors_from_jacobian(a: np.ndarray, noise: float) -> list[float]:
    """sqrt(diag(sigma^2 (A^T A)^-1)); inf for a parameter the residuals do not depend on
    (a zero column) and for all where A^T A is singular (parameters that trade off exactly)."""
    fisher = a.T @ a
    if np.any(np.diag(fisher) == 0.0) or np.linalg.cond(fisher) > 1e14:
        zero = np.diag(fisher) == 0.0
        if not zero.all() and np.linalg.cond(fisher[np.ix_(~zero, ~zero)]) <= 1e14:
            sub = _errors_from_jacobian(a[:, ~zero], noise)
            it = iter(sub)
            return [math.inf if z else next(it) for z in zero]
        return [math.inf] * a.shape[1]
    cov = noise**2 * np.linalg.inv(fisher)
    return [float(np.sqrt(max(cov[i, i], 0.0))) for i in range(a.shape[1])]
