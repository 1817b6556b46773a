"""Calibration by gradient descent against gauge records (optax through the scan).

`calibrate(scene, solver, records, params=("friction",))` fits the box friction
coefficient mu (`friction`; grid and SPH with a dynamic box), SPH's artificial viscosity
alpha (`alpha`) and, optionally, a clock offset between the records and the simulation
(`offset`), by minimising the gauge misfit J (misfit.py: the weighted mean square difference
between the run's gauges and the records, shifted by the offset, over a window), with a
record of the box's bottom beside it where one is given (`body_records`).

Transformed space. Each parameter p in [lo, hi] is optimised as an unbounded u with
p = lo (hi/lo)^sigmoid(u) (log-uniform: mu, alpha, positive and spanning decades) or
p = lo + (hi - lo) sigmoid(u) (the offset, of either sign), so no step leaves the
physical range. Optimisers: L-BFGS (`"lbfgs"`, the default: optax's `scale_by_lbfgs`
direction with an Armijo backtracking line search: the unit step with its gradient,
which the next iteration reuses when the step is accepted, shorter ones forward runs only;
see descent.py), optax's Adam (`"adam"`, `learning_rate` in u), or any optax
`GradientTransformation`. Stops on the gradient norm in u
(`gtol`), the relative loss change (`rtol`), `max_iter`, or a line search that finds no
decrease ("line_search"); one progress line per iteration.

The gradient is reverse mode through the checkpointed rollout (simulate.py), the exact
local derivative (`gradient="reverse"`). Where the flow is chaotic at the particle scale
(SPH beyond a window's predictability horizon: calibrate/landscape.py measures it) that
derivative grows exponentially with the window and no longer shows the loss's trend;
`gradient="central"` then minimises the box-filtered misfit
J_h(p) = (1/2h) int_{p-h}^{p+h} J, whose derivative is exactly the central difference
(J(p + h) - J(p - h)) / 2h: two forward runs a parameter, h a relative half-width
(`smoothing`, taken at the current point; for the offset `smoothing` x 0.01 s), and the
loss reported the mean of the runs (J_h to O(h^2)). Without a path from a parameter to
the gauges (mu with a prescribed box or no friction model, alpha on the grid) the call
fails before any work, naming the parameter.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from .choices import SOLVERS, BoxMotion, FrictionModel
from .descent import descent_iteration, optimiser, tree_norm
from .errors import RecordError, SceneError
from .misfit import (
    make_body_target,
    make_target,
    misfit,
    normalised_residuals,
    residual_count,
    standard_errors,
    weighted_residuals,
)
from .solver import planning

PARAMS = ("friction", "alpha", "offset")
PARAMS_OF_SOLVERS = {"friction": "mu is the box-wall friction", "alpha": "alpha is SPH's artificial viscosity"}
# the parameters a solver reads (its planning's FITTED); offset is the records' time shift
ALIASES = {"mu": "friction", "tau": "offset"}
BOUNDS = {"friction": (0.01, 2.0), "alpha": (0.002, 0.5), "offset": (-0.05, 0.05)}  # [-], [-], [s]
LOG_SCALED = {"friction": True, "alpha": True, "offset": False}


# ------------------------------------------------------------------ transformed space
def to_unbounded(name: str, value, bounds) -> jax.Array:
    lo, hi = bounds
    if LOG_SCALED[name]:
        s = (jnp.log(value) - math.log(lo)) / (math.log(hi) - math.log(lo))
    else:
        s = (value - lo) / (hi - lo)
    s = jnp.clip(s, 1e-6, 1 - 1e-6)
    return jnp.log(s) - jnp.log1p(-s)  # logit


def to_physical(name: str, u, bounds) -> jax.Array:
    lo, hi = bounds
    s = jax.nn.sigmoid(u)
    if LOG_SCALED[name]:
        return jnp.exp(math.log(lo) + s * (math.log(hi) - math.log(lo)))
    return lo + s * (hi - lo)


# ------------------------------------------------------------------------ the fit
@dataclass
class Calibration:
    """What `calibrate` returns. values: fitted {name: value}; history: per iteration
    {"loss", name, "grad_" + name} (gradients in the physical parameters, cm^2 per unit);
    gradient: the final gradient {name: dJ/dp}; result: the fitted run (a Result);
    iterations, wall time [s], reason it stopped ("gtol", "rtol", "max_iter" or
    "line_search": no step along the last direction lowered J); with `uncertainty`, the
    standard errors (`standard_errors`) and the noise they assume. With
    gradient="central" the losses are those of the box-filtered misfit."""

    values: dict
    history: dict
    gradient: dict
    result: object
    loss: float
    iterations: int
    wall_s: float
    stopped: str
    start: dict = field(default_factory=dict)
    standard_error: dict | None = None  # {name: sigma} (`uncertainty`), in the parameters' units
    noise: float | None = None  # [m] the record noise sigma the standard errors assume
    body_noise: float | None = None  # [m] the box record's noise (body_records)
    loss_units: str = "cm^2"  # "chi^2 per residual" with a box record
    identifiability: Identifiability | None = None  # the standard errors at the start, where the noise is known


def default_max_standard_error(name: str, start: float) -> float:
    """Half the parameter's start value (the offset: 0.01 s)."""
    return 0.01 if name == "offset" else 0.5 * abs(start)


@dataclass
class Identifiability:
    """What the records can tell before any fit: the Gauss-Newton standard errors at the
    start values, for the records' noise, and the largest each parameter may have."""

    start: dict
    standard_error: dict
    max_standard_error: dict
    n_residuals: int
    gauge_noise: float | None
    body_noise: float | None

    def describe(self) -> str:
        noise = ", ".join(f"{k} {v * 1e3:g} mm" for k, v in (("gauges", self.gauge_noise), ("box", self.body_noise))
                          if v is not None)
        rows = [f"  {n} = {self.start[n]:.6g}: standard error +- {e:.3g} (at most {self.max_standard_error[n]:.3g})"
                + ("" if e <= self.max_standard_error[n] else "  <- not identifiable from these records")
                for n, e in self.standard_error.items()]
        return f"identifiability ({self.n_residuals} residuals; noise {noise}):\n" + "\n".join(rows)

    def refuse(self) -> None:
        for n, e in self.standard_error.items():
            if not e <= self.max_standard_error[n]:
                raise SceneError(f"standard_error.{n}", round(e, 6),
                                 f"<= {self.max_standard_error[n]:.3g} (max_standard_error): these records cannot pin "
                                 f"{n} near {self.start[n]:g}; add records (the box's: body_records) or force the fit")


def canonical_params(names) -> list[str]:
    out = []
    for n in (names.split(",") if isinstance(names, str) else names):
        key = ALIASES.get(n.strip(), n.strip())
        if key not in PARAMS:
            raise SceneError("param", n, f"one of {', '.join(PARAMS)} (aliases: mu, tau)")
        if key not in out:
            out.append(key)
    if not out:
        raise SceneError("param", names, "at least one parameter")
    return out


def check_gradient_paths(names, solver: str, plan, scene) -> None:
    """Refuse a parameter the solver mode gives no path to the gauges."""
    if "friction" in names:
        if scene.box is None:
            raise SceneError("param", "friction", "a scene with a box (mu is the box-wall friction)")
        if plan.box_motion == BoxMotion.PRESCRIBED:
            raise SceneError("param", "friction", "a dynamic box (box_motion = 'prescribed' ignores mu)")
        if plan.friction_model == FrictionModel.NONE:
            raise SceneError("param", "friction", "a friction model other than 'none'")
    for n in names:
        if n in PARAMS_OF_SOLVERS and n not in planning(solver).FITTED:
            readers = [s for s in SOLVERS if n in planning(s).FITTED]
            raise SceneError("param", n, f"the {' or '.join(readers)} solver ({PARAMS_OF_SOLVERS[n]}; "
                             f"solver = '{solver}')")


def calibrate(scene, solver: str, records, params=("friction",), *, start: dict | None = None,
              bounds: dict | None = None, plan=None, optimizer="lbfgs", learning_rate: float = 0.3,
              max_iter: int = 30, gtol: float = 1e-4, rtol: float = 1e-9, window=None, weights=None,
              progress: bool | None = None, trajectory=None, base_params=None,
              checkpoint=True, uncertainty: bool | float = False, gradient: str = "reverse",
              smoothing: float = 0.1, body_records=None, body_noise: float | None = None,
              max_standard_error: dict | None = None, force: bool = False, dry_run: bool = False):
    """Fit `params` of `scene` run by `solver` to gauge `records` (records.Records); see the
    module docstring. start: {name: initial value} (default: the scene's, offset 0);
    bounds: {name: (lo, hi)} (default BOUNDS); plan: default `plan(scene, solver)`.
    checkpoint: reverse mode's scheme (`simulate.checkpoint_scheme`), or "planned" for
    the interval `simulate.checkpoint_interval` plans from the state's and one step's
    residuals' sizes (two traces, nothing compiled; what runs with many steps per output,
    SPH at the paper spacing, need).
    uncertainty: also the fitted parameters' standard errors (`standard_errors`), for a
    record noise of `uncertainty` metres, or (True) the fit's residual RMS; one more
    compile (forward mode through the run; with `gradient="central"`, the Jacobian by
    central differences of the same half-widths).
    gradient: "reverse" (the exact derivative) or "central" (the box-filtered misfit's, of
    relative half-width `smoothing`; offset: `smoothing` x 0.01 s; module docstring).
    body_records: a record of the box bottom (a `Trajectory`: time, z [m]), alone
    (records=None) or with the gauges, its noise `body_noise` [m] (then the gauges' noise
    is `uncertainty`, required with both); the clock offset is shared.
    Identifiability: wherever every record's noise is known, the standard errors at the
    start are computed before any fit (`identifiability`); a parameter whose error exceeds
    max_standard_error[name] (default: half its start value; offset 0.01 s) is refused with
    a SceneError naming it and the number, unless `force`. dry_run: return that
    `Identifiability` and fit nothing."""
    from .driver import guard_limits, within_guards
    from .io import Result
    from .plan import plan as make_plan
    from .simulate import checkpoint_interval, rollout
    from .solver import get_solver

    names = canonical_params(params)
    if gradient not in ("reverse", "central"):
        raise SceneError("gradient", gradient, "'reverse' (exact) or 'central' (box-filtered misfit)")
    if not 0 < smoothing < 0.5:
        raise SceneError("smoothing", smoothing, "0 < h < 0.5 (relative half-width)")
    plan = make_plan(scene, solver) if plan is None else plan
    check_gradient_paths(names, solver, plan, scene)
    if plan.precision == "float64" and not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
    dtype = plan.dtype
    bounds = {n: tuple(map(float, (bounds or {}).get(n, BOUNDS[n]))) for n in names}
    for n, (lo, hi) in bounds.items():
        if not (lo < hi and (lo > 0 or not LOG_SCALED[n])):
            raise SceneError(f"bounds.{n}", (lo, hi), "lo < hi" + (", lo > 0" if LOG_SCALED[n] else ""))
    base = (scene.params() if base_params is None else base_params).astype(dtype)
    start = {ALIASES.get(k, k): float(v) for k, v in (start or {}).items()}
    for k in start:
        if k not in names:
            raise SceneError("start", k, f"one of the fitted parameters {names}")
    p0 = {n: start.get(n, 0.0 if n == "offset" else float(getattr(base, n))) for n in names}
    for n, v in p0.items():
        lo, hi = bounds[n]
        if not lo < v < hi:
            raise SceneError(f"start.{n}", v, f"inside the bounds ({lo:g}, {hi:g})")
    if records is None and body_records is None:
        raise SceneError("records", None, "gauge records, a box record (body_records), or both")
    if records is not None:
        if not set(np.round(np.asarray(records.x, float), 6)) >= set(np.round(np.asarray(scene.gauges.x, float), 6)):
            raise RecordError(records.source or "records", f"gauges at x = {list(np.asarray(records.x))} m; "
                                                           f"the scene's: {list(scene.gauges.x)}")
        if not np.all(np.isfinite(np.asarray(records.eta))):
            raise RecordError(records.source or "records", "NaN/Inf in eta")
    gauge_sigma = None if isinstance(uncertainty, bool) else float(uncertainty)
    if gauge_sigma is not None and not (gauge_sigma > 0 and math.isfinite(gauge_sigma)):
        raise SceneError("noise", gauge_sigma, "> 0 m (the gauge records' noise sigma)")
    if body_records is not None and records is not None and gauge_sigma is None:
        raise SceneError("noise", None, "> 0 m: the gauge records' noise sigma, which weighs them against the box "
                                        "record's (body_noise)")
    sol = get_solver(solver, scene, plan, trajectory=trajectory)
    sim_time = np.arange(plan.n_outputs + 1) * plan.output_dt
    offsets = bounds.get("offset", (0.0, 0.0))
    target = None if records is None else make_target(records, sim_time, window, offsets, weights, dtype)
    body = None if body_records is None else make_body_target(body_records, sim_time, window, offsets, body_noise,
                                                              scene.flume.height, dtype)
    n_res = residual_count(target, body)
    sim_time_j = jnp.asarray(sim_time, dtype)

    def physical(u):
        return {n: to_physical(n, u[n], bounds[n]) for n in names}

    if checkpoint == "planned":
        checkpoint = checkpoint_interval(sol, base, plan)

    guards = guard_limits(sol, base)

    def run(p):  # (observations, whether the run kept within its guards)
        q = base.replace(**{n: p[n] for n in names if n != "offset"})
        _, obs, (finite, values) = rollout(sol, q, plan, checkpoint=checkpoint)
        return obs, within_guards(finite, values, guards)

    def offset_of(p):
        return p.get("offset", jnp.zeros((), dtype))

    def loss_of(obs, p):
        if body is None:  # the gauges alone: J in cm^2
            return misfit(sim_time_j, obs.eta, target, offset_of(p))
        r = normalised_residuals(sim_time_j, obs, target, body, offset_of(p), gauge_sigma)
        return jnp.sum(r * r) / n_res  # chi^2 per residual

    def loss_u(u):  # NaN where a guard tripped: the fit stops there, a line search steps back
        p = physical(u)
        obs, ok = run(p)
        return jnp.where(ok, loss_of(obs, p), jnp.nan), obs

    def chi(p):  # every residual over its noise
        return normalised_residuals(sim_time_j, run(p)[0], target, body, offset_of(p), gauge_sigma)

    def widths_at(values):  # central differences' half-widths (gradient="central") or None (forward mode)
        return None if gradient == "reverse" else {n: smoothing * (values[n] if LOG_SCALED[n] else 0.01)
                                                    for n in names}

    limits_given = {ALIASES.get(k, k): float(v) for k, v in (max_standard_error or {}).items()}
    for k, v in limits_given.items():
        if k not in names or not v > 0:
            raise SceneError(f"max_standard_error.{k}", v, f"> 0, for one of the fitted parameters {names}")
    ident = None
    if body is not None or gauge_sigma is not None:
        p_start = {n: jnp.asarray(p0[n], dtype) for n in names}
        se0, _ = standard_errors(chi, p_start, n_res, 1.0, widths_at(p0))
        limits = {n: limits_given.get(n, default_max_standard_error(n, p0[n])) for n in names}
        ident = Identifiability(start=p0, standard_error=se0, max_standard_error=limits, n_residuals=n_res,
                                gauge_noise=gauge_sigma, body_noise=None if body is None else body.sigma)
        if progress is not False:
            print(ident.describe(), file=sys.stderr, flush=True)
        if dry_run:
            return ident
        if not force:
            ident.refuse()
    elif dry_run:
        raise SceneError("noise", None, "> 0 m: the records' noise, which the standard errors need (dry run)")

    u = {n: to_unbounded(n, jnp.asarray(p0[n], dtype), bounds[n]) for n in names}
    opt = optimiser(optimizer, learning_rate)
    opt_state = opt.init(u)

    def half_widths(u):  # [u] the half-width h of each parameter, mapped to the optimiser's space
        return {n: _half_width(n, u[n], bounds[n], smoothing) for n in names}

    evaluate, step = descent_iteration(opt, loss_u, optimizer, half_widths if gradient == "central" else None)
    history = {"loss": [], **{n: [] for n in names}, **{"grad_" + n: [] for n in names}}
    t0 = _time.perf_counter()
    show = sys.stderr.isatty() if progress is None else progress
    units = "cm^2" if body is None else "chi^2 per residual"
    stopped, prev, g0, known = "max_iter", None, None, None
    for it in range(max_iter + 1):
        value, grad, obs = evaluate(u) if known is None else known
        p = {n: float(v) for n, v in physical(u).items()}
        g_phys = _physical_gradient(u, grad, names, bounds)
        if not np.isfinite(float(value)):
            raise SceneError("loss", float(value), "finite (the run diverged or tripped a guard at these parameters: "
                             + ", ".join(f"{n} = {v:g}" for n, v in p.items()) + ")")
        history["loss"].append(float(value))
        for n in names:
            history[n].append(p[n])
            history["grad_" + n].append(g_phys[n])
        gnorm = float(tree_norm(grad))
        if it == 0:
            g0 = gnorm
            for n in names:
                if g_phys[n] == 0.0:
                    raise SceneError("param", n, "a parameter the gauges depend on (its gradient is exactly 0 "
                                     "in this window)")
        if show:
            line = " ".join(f"{n}={p[n]:.6g}" for n in names)
            print(f"calibrate: iter {it:3d}  loss {float(value):.6g} {units}  |grad|/|grad0| {gnorm / g0:.3g}  {line}"
                  f"  ({_time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
        if gnorm <= gtol * g0:
            stopped = "gtol"
            break
        if prev is not None and abs(prev - float(value)) <= rtol * max(abs(prev), 1e-30):
            stopped = "rtol"
            break
        if it == max_iter:
            break
        prev = float(value)
        trial, opt_state, known = step(u, opt_state, value, grad, it)
        if trial is None:  # no step along the direction lowers J: the gradient is not its trend here
            stopped = "line_search"
            break
        u = trial
    fitted = {n: history[n][-1] for n in names}
    if obs is None:  # central differences ran beside the fitted values, not at them
        obs = jax.jit(run)(physical(u))[0]
    result = Result.from_observations(obs, scene, plan, solver)  # the run at `fitted`
    stderr, noise = None, None
    if body is not None:  # every record's noise is known: chi's errors
        stderr, _ = standard_errors(chi, physical(u), n_res, 1.0, widths_at(fitted))
        noise = gauge_sigma
    elif uncertainty is not False:
        def scaled_residuals(p):
            return weighted_residuals(sim_time_j, run(p)[0].eta, target, offset_of(p))

        stderr, noise = standard_errors(scaled_residuals, physical(u), target, gauge_sigma, widths_at(fitted))
    wall = _time.perf_counter() - t0
    return Calibration(values=fitted, history={k: np.asarray(v) for k, v in history.items()},
                       gradient={n: history["grad_" + n][-1] for n in names}, result=result,
                       loss=history["loss"][-1], iterations=len(history["loss"]) - 1, wall_s=wall,
                       stopped=stopped, start=p0, standard_error=stderr, noise=noise,
                       body_noise=None if body is None else body.sigma,
                       loss_units=units, identifiability=ident)


def identifiability(scene, solver: str, records, params=("friction",), **kw) -> Identifiability:
    """The standard errors each parameter would get from these records and their noise
    (`uncertainty` for the gauges, `body_noise` for a box record), at the start values,
    before any fit: `calibrate(..., dry_run=True)`."""
    return calibrate(scene, solver, records, params, dry_run=True, **kw)


def _physical_gradient(u, grad, names, bounds) -> dict:
    """dJ/dp = dJ/du / (dp/du)."""
    out = {}
    for n in names:
        dpdu = jax.grad(lambda v, n=n: to_physical(n, v, bounds[n]))(u[n])
        out[n] = float(grad[n] / dpdu)
    return out


def _half_width(name, u, bounds, smoothing) -> jax.Array:
    """h in the optimiser's space u for a relative half-width `smoothing` of a log-scaled
    parameter (of `smoothing` x 0.01 s for the offset)."""
    dpdu = jax.grad(lambda v: to_physical(name, v, bounds))(u)
    h_phys = smoothing * (to_physical(name, u, bounds) if LOG_SCALED[name] else 0.01)
    return h_phys / dpdu


def write_calibration(fit: Calibration, path):
    """`/fit/<name>` (scalars; attribute `standard_error` with `uncertainty`, and `/fit`'s
    `noise_m`), `/history/loss`, `/history/<name>`, `/history/grad_<name>`,
    and the fitted run under `/run/...` (the results layout); atomic. Returns the path."""
    from pathlib import Path

    import h5py

    from .io import atomic_path, write_result_into

    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        g = f.create_group("fit")
        for n, v in fit.values.items():
            g.create_dataset(n, data=float(v))
            g.attrs[f"start_{n}"] = float(fit.start.get(n, float("nan")))
            if fit.standard_error is not None:
                g[n].attrs["standard_error"] = fit.standard_error[n]
        if fit.noise is not None:
            g.attrs["noise_m"] = fit.noise
        if fit.body_noise is not None:
            g.attrs["body_noise_m"] = fit.body_noise
        g.attrs.update(loss=fit.loss, iterations=fit.iterations, wall_s=fit.wall_s, stopped=fit.stopped)
        h = f.create_group("history")
        for k, v in fit.history.items():
            h.create_dataset(k, data=np.asarray(v))
        h["loss"].attrs["units"] = fit.loss_units
        write_result_into(f.create_group("run"), fit.result)
    return path


def plot_history(fit: Calibration, path=None, truth: dict | None = None, *, ax=None):
    """Loss (log) and each parameter against iteration; `ax`: 1 + len(parameters) Axes.
    Returns the Figure (a PNG at `path` when given), as `plungerjax.plots` does."""
    from .plots import _finish, _panels

    names = list(fit.values)
    fig, axs = _panels(ax, (1, 1 + len(names)), (4 * (1 + len(names)), 3.4))
    axs = axs[0]
    it = np.arange(len(fit.history["loss"]))
    axs[0].semilogy(it, fit.history["loss"], "o-k", ms=3)
    axs[0].set_xlabel("iteration")
    axs[0].set_ylabel("misfit [cm$^2$]")
    for ax, n in zip(axs[1:], names):
        ax.plot(it, fit.history[n], "o-", ms=3)
        if truth and n in truth:
            ax.axhline(truth[n], color="tab:red", ls="--", lw=1, label=f"truth {truth[n]:g}")
            ax.legend(fontsize=8)
        ax.set_xlabel("iteration")
        ax.set_ylabel(n)
    fig.suptitle(f"{fit.result.scene.name}: calibration ({fit.result.solver}), stopped by {fit.stopped}")
    return _finish(fig, path)
