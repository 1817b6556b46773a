"""Calibration by gradient descent against gauge records (optax through the scan).

`calibrate(scene, solver, records, params=("friction",))` fits the box friction
coefficient mu (`friction`; grid and SPH with a dynamic box), SPH's artificial viscosity
alpha (`alpha`) and, optionally, a clock offset between the records and the simulation
(`offset`), by minimising the gauge misfit

$$ J = \\frac{\\sum_g w_g \\, \\overline{(\\eta_g(t_k) - r_g(t_k + \\tau))^2}}{\\sum_g w_g} \\quad [\\mathrm{cm}^2] $$

over the output times t_k inside the window, with the records r_g interpolated linearly
to the shifted times (differentiable in the offset tau: the record's clock reads
t + tau when the simulation's reads t).

Transformed space. Each parameter p in [lo, hi] is optimised as an unbounded u with
p = lo (hi/lo)^sigmoid(u) (log-uniform: mu, alpha, positive and spanning decades) or
p = lo + (hi - lo) sigmoid(u) (the offset, of either sign), so no step leaves the
physical range. Optimisers: L-BFGS (`"lbfgs"`, the default: optax's `scale_by_lbfgs`
direction with an Armijo backtracking line search: the unit step with its gradient,
which the next iteration reuses when the step is accepted, shorter ones forward runs only;
see `_iteration`), optax's Adam (`"adam"`, `learning_rate` in u), or any optax
`GradientTransformation`. Stops on the gradient norm in u
(`gtol`), the relative loss change (`rtol`) or `max_iter`; one progress line per
iteration.

The gradient is reverse mode through the checkpointed rollout (simulate.py). Without a
path from a parameter to the gauges (mu with a prescribed box or no friction model,
alpha on the grid) the call fails before any work, naming the parameter.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

from .errors import RecordError, SceneError

PARAMS = ("friction", "alpha", "offset")
ALIASES = {"mu": "friction", "tau": "offset"}
BOUNDS = {"friction": (0.01, 2.0), "alpha": (0.002, 0.5), "offset": (-0.05, 0.05)}  # [-], [-], [s]
LOG_SCALED = {"friction": True, "alpha": True, "offset": False}
LOSS_SCALE = 1e-4  # [m^2]: the misfit is reported in cm^2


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


# ------------------------------------------------------------------------ the misfit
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


def misfit(sim_time, sim_eta, target: Target, offset) -> jax.Array:
    """J in cm^2 (module docstring): weighted mean square gauge misfit over the window."""
    rec = interpolate_records(target, sim_time + offset)
    sq = (sim_eta - rec) ** 2 * target.mask[:, None]
    per_gauge = sq.sum(axis=0) / target.mask.sum()
    return jnp.sum(target.weights * per_gauge) / jnp.sum(target.weights) / LOSS_SCALE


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


# ------------------------------------------------------------------------ the fit
@dataclass
class Calibration:
    """What `calibrate` returns. values: fitted {name: value}; history: per iteration
    {"loss", name, "grad_" + name} (gradients in the physical parameters, cm^2 per unit);
    gradient: the final gradient {name: dJ/dp}; result: the fitted run (a Result);
    iterations, wall time [s], reason it stopped."""

    values: dict
    history: dict
    gradient: dict
    result: object
    loss: float
    iterations: int
    wall_s: float
    stopped: str
    start: dict = field(default_factory=dict)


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
        if plan.box_motion == "prescribed":
            raise SceneError("param", "friction", "a dynamic box (box_motion = 'prescribed' ignores mu)")
        if plan.friction_model == "none":
            raise SceneError("param", "friction", "a friction model other than 'none'")
    if "alpha" in names and solver != "sph":
        raise SceneError("param", "alpha", f"the sph solver (alpha is SPH's artificial viscosity; solver = {solver!r})")


def calibrate(scene, solver: str, records, params=("friction",), *, start: dict | None = None,
              bounds: dict | None = None, plan=None, optimizer="lbfgs", learning_rate: float = 0.3,
              max_iter: int = 30, gtol: float = 1e-4, rtol: float = 1e-9, window=None, weights=None,
              progress: bool | None = None, trajectory=None, base_params=None,
              checkpoint=True) -> Calibration:
    """Fit `params` of `scene` run by `solver` to gauge `records` (io.Records); see the
    module docstring. start: {name: initial value} (default: the scene's, offset 0);
    bounds: {name: (lo, hi)} (default BOUNDS); plan: default `plan(scene, solver)`.
    checkpoint: reverse mode's scheme (`simulate.checkpoint_scheme`), or "planned" for
    the interval `simulate.checkpoint_interval` plans from measured memory (two extra
    compiles; what runs with many steps per output, SPH at the paper spacing, need)."""
    from .io import Result
    from .plan import plan as make_plan
    from .simulate import checkpoint_interval, rollout
    from .solver import get_solver

    names = canonical_params(params)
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
    if not set(np.round(np.asarray(records.x, float), 6)) >= set(np.round(np.asarray(scene.gauges.x, float), 6)):
        raise RecordError(records.source or "records", f"gauges at x = {list(np.asarray(records.x))} m; "
                                                       f"the scene's: {list(scene.gauges.x)}")
    if not np.all(np.isfinite(np.asarray(records.eta))):
        raise RecordError(records.source or "records", "NaN/Inf in eta")
    sol = get_solver(solver, scene, plan, trajectory=trajectory)
    sim_time = np.arange(plan.n_outputs + 1) * plan.output_dt
    target = make_target(records, sim_time, window, bounds.get("offset", (0.0, 0.0)), weights, dtype)
    sim_time_j = jnp.asarray(sim_time, dtype)

    def physical(u):
        return {n: to_physical(n, u[n], bounds[n]) for n in names}

    if checkpoint == "planned":
        checkpoint = checkpoint_interval(sol, base, plan)

    def run(p):
        q = base.replace(**{n: p[n] for n in names if n != "offset"})
        _, obs, _ = rollout(sol, q, plan, checkpoint=checkpoint)
        return obs

    def loss_u(u):
        p = physical(u)
        obs = run(p)
        return misfit(sim_time_j, obs.eta, target, p.get("offset", jnp.zeros((), dtype))), obs

    u = {n: to_unbounded(n, jnp.asarray(p0[n], dtype), bounds[n]) for n in names}
    opt = _optimizer(optimizer, learning_rate)
    opt_state = opt.init(u)
    evaluate, step = _iteration(opt, loss_u, optimizer)
    history = {"loss": [], **{n: [] for n in names}, **{"grad_" + n: [] for n in names}}
    t0 = _time.perf_counter()
    show = sys.stderr.isatty() if progress is None else progress
    stopped, prev, g0, known = "max_iter", None, None, None
    for it in range(max_iter + 1):
        value, grad, obs = evaluate(u) if known is None else known
        p = {n: float(v) for n, v in physical(u).items()}
        g_phys = _physical_gradient(u, grad, names, bounds)
        if not np.isfinite(float(value)):
            raise SceneError("loss", float(value), "finite (the run diverged at these parameters: "
                             + ", ".join(f"{n} = {v:g}" for n, v in p.items()) + ")")
        history["loss"].append(float(value))
        for n in names:
            history[n].append(p[n])
            history["grad_" + n].append(g_phys[n])
        gnorm = float(_tree_norm(grad))
        if it == 0:
            g0 = gnorm
            for n in names:
                if g_phys[n] == 0.0:
                    raise SceneError("param", n, "a parameter the gauges depend on (its gradient is exactly 0 "
                                     "in this window)")
        if show:
            line = " ".join(f"{n}={p[n]:.6g}" for n in names)
            print(f"calibrate: iter {it:3d}  loss {float(value):.6g} cm^2  |grad|/|grad0| {gnorm / g0:.3g}  {line}"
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
        u, opt_state, known = step(u, opt_state, value, grad, it)
    wall = _time.perf_counter() - t0
    fitted = {n: history[n][-1] for n in names}
    result = Result.from_observations(obs, scene, plan, solver)  # the run of the last evaluation, at `fitted`
    return Calibration(values=fitted, history={k: np.asarray(v) for k, v in history.items()},
                       gradient={n: history["grad_" + n][-1] for n in names}, result=result,
                       loss=history["loss"][-1], iterations=len(history["loss"]) - 1, wall_s=wall,
                       stopped=stopped, start=p0)


def _tree_norm(tree) -> jax.Array:
    return jnp.sqrt(sum(jnp.sum(jnp.square(a)) for a in jax.tree_util.tree_leaves(tree)))


def _physical_gradient(u, grad, names, bounds) -> dict:
    """dJ/dp = dJ/du / (dp/du)."""
    out = {}
    for n in names:
        dpdu = jax.grad(lambda v, n=n: to_physical(n, v, bounds[n]))(u[n])
        out[n] = float(grad[n] / dpdu)
    return out


def _optimizer(optimizer, learning_rate):
    if optimizer == "adam":
        return optax.adam(learning_rate)
    if optimizer == "lbfgs":
        return optax.scale_by_lbfgs()  # the direction; the step length from _backtrack
    if isinstance(optimizer, optax.GradientTransformation):
        return optimizer
    raise SceneError("optimizer", optimizer, "'adam', 'lbfgs' or an optax GradientTransformation")


FIRST_STEP = 0.5  # [u] length of L-BFGS's first step, before it has curvature pairs
ARMIJO, BACKTRACKS = 1e-4, 8


def _iteration(opt, loss_u, optimizer):
    """(evaluate(u) -> (J, dJ/du, observations), step(u, state, J, g, it) -> (u, state,
    the new u's evaluation if the step made it, else None)).

    L-BFGS: optax's `scale_by_lbfgs` gives the direction d; the step u + s d is found by
    Armijo backtracking on the host (s = 1, 1/2, ...). The unit step is tried with its
    gradient: L-BFGS's unit step is usually accepted, and then the next iteration starts
    from that evaluation (one gradient an iteration, no forward run; the forward run is
    compiled only if a step is ever halved). Shorter trials are forward runs. (optax's
    `lbfgs` with its zoom line search traces the whole simulation and its gradient into
    the search loop: its update had not compiled after 3.5 min for a 180-step coarse grid
    run, against 60 s for the gradient alone.) Other optimisers: their own update."""
    vg = jax.jit(jax.value_and_grad(loss_u, has_aux=True))
    value_only = jax.jit(lambda u: loss_u(u)[0])
    update = jax.jit(opt.update)

    def evaluate(u):
        (value, obs), grad = vg(u)
        return value, grad, obs

    if optimizer != "lbfgs":
        def step(u, state, value, grad, it):
            updates, state = update(grad, state, u)
            return optax.apply_updates(u, updates), state, None

        return evaluate, step

    def step(u, state, value, grad, it):
        d, state = update(grad, state, u)
        d = jax.tree_util.tree_map(lambda a: -a, d)
        if it == 0:  # no curvature yet: a step of FIRST_STEP along -g
            scale = FIRST_STEP / max(float(_tree_norm(d)), 1e-30)
            d = jax.tree_util.tree_map(lambda a: a * scale, d)
        slope = float(sum(jnp.vdot(grad[k], d[k]) for k in d))
        if not slope < 0:  # not a descent direction: fall back to the gradient
            d = jax.tree_util.tree_map(lambda g: -g * FIRST_STEP / max(float(_tree_norm(grad)), 1e-30), grad)
            slope = float(sum(jnp.vdot(grad[k], d[k]) for k in d))
        s = 1.0
        for k in range(BACKTRACKS):
            trial = jax.tree_util.tree_map(lambda a, b, s=s: a + s * b, u, d)
            known = evaluate(trial) if k == 0 else None
            v = float(known[0] if known else value_only(trial))
            if np.isfinite(v) and v <= float(value) + ARMIJO * s * slope:
                return trial, state, known
            s *= 0.5
        return trial, state, None

    return evaluate, step


def write_calibration(fit: Calibration, path):
    """`/fit/<name>` (scalars), `/history/loss`, `/history/<name>`, `/history/grad_<name>`,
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
        g.attrs.update(loss=fit.loss, iterations=fit.iterations, wall_s=fit.wall_s, stopped=fit.stopped)
        h = f.create_group("history")
        for k, v in fit.history.items():
            h.create_dataset(k, data=np.asarray(v))
        h["loss"].attrs["units"] = "cm^2"
        write_result_into(f.create_group("run"), fit.result)
    return path


def plot_history(fit: Calibration, path, truth: dict | None = None):
    """Loss (log) and each parameter against iteration, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plots import _save

    names = list(fit.values)
    fig, axs = plt.subplots(1, 1 + len(names), figsize=(4 * (1 + len(names)), 3.4), constrained_layout=True)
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
    return _save(fig, path)
