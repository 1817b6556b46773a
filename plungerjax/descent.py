"""The optimiser's iteration of a fit (calibrate.py): one evaluation of the misfit and its
gradient, and one step.

L-BFGS (the default): optax's `scale_by_lbfgs` gives the direction, and the step length
comes from Armijo backtracking on the host (`descent_iteration`), every trial evaluated
with its gradient so that the accepted one starts the next iteration; Adam, or any optax
`GradientTransformation`, takes its own update. With `half_widths` the misfit is the
box-filtered one and its gradient the central difference (`central_difference`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import optax

from .errors import SceneError


def tree_norm(tree) -> jax.Array:
    return jnp.sqrt(sum(jnp.sum(jnp.square(a)) for a in jax.tree_util.tree_leaves(tree)))


def optimiser(optimizer, learning_rate):
    if optimizer == "adam":
        return optax.adam(learning_rate)
    if optimizer == "lbfgs":
        return optax.scale_by_lbfgs()  # the direction; the step length from _backtrack
    if isinstance(optimizer, optax.GradientTransformation):
        return optimizer
    raise SceneError("optimizer", optimizer, "'adam', 'lbfgs' or an optax GradientTransformation")


FIRST_STEP = 0.5  # [u] length of L-BFGS's first step, before it has curvature pairs
ARMIJO, BACKTRACKS = 1e-4, 8


def descent_iteration(opt, loss_u, optimizer, half_widths=None):
    """(evaluate(u) -> (J, dJ/du, observations), step(u, state, J, g, it) -> (u, state,
    the new u's evaluation if the step made it, else None)).

    half_widths: None for reverse mode, else u -> {name: h_u}: J and dJ/du are those of
    the box-filtered misfit (`central_difference`; no observations), every trial an evaluation.

    L-BFGS: optax's `scale_by_lbfgs` gives the direction d; the step u + s d is found by
    Armijo backtracking on the host (s = 1, 1/2, ...). Every trial is evaluated with its
    gradient, and the accepted one starts the next iteration: one compiled program for
    the whole fit. (Forward-only trials cost the accepted point's gradient on top, and a
    second compile: the coarse twin's 2-halving step took 45 s that way, 17 s of it the
    forward run's compile, against 25 s with gradients.) After
    BACKTRACKS halvings without a decrease, step returns u = None (the fit stops with
    "line_search": the direction, from a gradient that is not J's trend, e.g. SPH past its
    predictability horizon, lowers J at no step length). (optax's
    `lbfgs` with its zoom line search traces the whole simulation and its gradient into
    the search loop: its update had not compiled after 3.5 min for a 180-step coarse grid
    run, against 60 s for the gradient alone.) Other optimisers: their own update."""
    value_only = jax.jit(lambda u: loss_u(u)[0])
    update = jax.jit(opt.update)
    if half_widths is None:
        vg = jax.jit(jax.value_and_grad(loss_u, has_aux=True))

        def evaluate(u):
            (value, obs), grad = vg(u)
            return value, grad, obs
    else:
        def evaluate(u):
            return (*central_difference(value_only, u, half_widths(u)), None)

    if optimizer != "lbfgs":
        def step(u, state, value, grad, it):
            updates, state = update(grad, state, u)
            return optax.apply_updates(u, updates), state, None

        return evaluate, step

    def step(u, state, value, grad, it):
        d, state = update(grad, state, u)
        d = jax.tree_util.tree_map(lambda a: -a, d)
        if it == 0:  # no curvature yet: a step of FIRST_STEP along -g
            scale = FIRST_STEP / max(float(tree_norm(d)), 1e-30)
            d = jax.tree_util.tree_map(lambda a: a * scale, d)
        slope = float(sum(jnp.vdot(grad[k], d[k]) for k in d))
        if not slope < 0:  # not a descent direction: fall back to the gradient
            d = jax.tree_util.tree_map(lambda g: -g * FIRST_STEP / max(float(tree_norm(grad)), 1e-30), grad)
            slope = float(sum(jnp.vdot(grad[k], d[k]) for k in d))
        s = 1.0
        for k in range(BACKTRACKS):
            trial = jax.tree_util.tree_map(lambda a, b, s=s: a + s * b, u, d)
            known = evaluate(trial)
            v = float(known[0])
            if np.isfinite(v) and v <= float(value) + ARMIJO * s * slope:
                return trial, state, known
            s *= 0.5
        return None, state, None

    return evaluate, step


def central_difference(value_only, u, widths):
    """(J_h, dJ_h/du) from 2 runs a parameter: the central difference is the exact
    derivative of the box-filtered J; the mean of the runs is J_h to O(h^2)."""
    values, grad = [], {}
    for n, h in widths.items():
        plus, minus = (value_only({**u, n: u[n] + s * h}) for s in (1.0, -1.0))
        grad[n] = (plus - minus) / (2 * h)
        values += [plus, minus]
    return sum(values) / len(values), grad
