"""Running a case: `step(state, params)` scanned in chunks, observed, guarded.

Two ways through the same step:

- `run`: the host loop for one case, through `driver.chunks` (the chunk loop `sweep`'s
  batches share). Between chunks it checks the guards (NaN/Inf in the state, and the
  solver's limits, recorded at every output), takes field snapshots and, if asked, writes
  a state checkpoint from which `resume=True` continues with identical results.
- `rollout`: one pure, traceable function for `jax.grad`, `jax.vmap` and `jax.jit`.
  Reverse mode is checkpointed (`checkpoint_scheme`): by default the state at every output
  is saved and each output's steps are recomputed once in the backward pass (one state
  per output instead of one per step, plus one output's residuals); where n_outputs
  states would not fit in SAVED_STATES_BUDGET, scans are nested (segments of sqrt(n)
  outputs, both levels checkpointed: about 2 sqrt(n_outputs) states, one more forward
  pass). `checkpoint_interval` plans the steps between saved states from memory sizes read
  at trace time (saved states against one stretch's residuals), for runs whose outputs
  span many steps.

`simulate(scene, solver, params, plan)` picks `run` for concrete params and `rollout`
when it is being traced (under grad, vmap or jit), and returns a `Result` either way.
"""

from __future__ import annotations

import math
import os
import sys
import time as _time
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .driver import (
    advance,
    check_guards,
    chunk_lengths,
    chunk_program,
    chunks,
    guard_limits,
    record,
    start,
    within_guards,
)
from .progress import LOG, ProgressBar

SAVED_STATES_BUDGET = 2**30  # [bytes] one saved state per output up to this, else nested segments
GRADIENT_MEMORY_BUDGET = 6 * 2**30  # [bytes] what `checkpoint_interval` plans a gradient into


def state_bytes(state) -> int:
    return sum(x.size * x.dtype.itemsize for x in jax.tree_util.tree_leaves(state))


def checkpoint_scheme(state, n_outputs: int, checkpoint, steps_per_output: int = 1):
    """How `rollout` checkpoints reverse mode: "none"; an int b, the steps between saved
    states (one level: each stretch of b steps is recomputed once in the backward pass,
    with its residuals; b at most steps_per_output, or a multiple of it); "outputs", the
    same with b = steps_per_output; or "nested" (two levels: segments of sqrt(n) outputs,
    whose outputs' states are recomputed too: one more forward pass, ~2 sqrt(n) states).
    True or "auto" takes "outputs" while n_outputs states fit in SAVED_STATES_BUDGET.
    `checkpoint_interval` plans b from traced memory sizes."""
    if checkpoint is False or checkpoint == "none":
        return "none"
    if checkpoint == "outputs":
        return steps_per_output
    if checkpoint == "nested":
        return "nested"
    if isinstance(checkpoint, int) and not isinstance(checkpoint, bool):
        if checkpoint < 1 or (checkpoint > steps_per_output and checkpoint % steps_per_output):
            raise ValueError(f"checkpoint: {checkpoint} steps, expected at most steps_per_output = "
                             f"{steps_per_output} or a multiple of it")
        return checkpoint
    if checkpoint not in (True, "auto"):
        raise ValueError(f"checkpoint: {checkpoint!r}, expected True, False, 'auto', 'outputs', 'nested', "
                         "'none' or a number of steps")
    fits = (n_outputs + 1) * state_bytes(state) <= SAVED_STATES_BUDGET
    return steps_per_output if fits else "nested"


def step_residual_bytes(solver, params, state=None) -> int:
    """What reverse mode keeps per step it does not recompute [bytes]: the growth, from 4
    to 8 steps, of the residuals the vjp of `driver.advance` (the loop a rollout's stretch runs)
    closes over, read from their shapes at trace time (nothing compiled or run; the
    difference cancels what the loop keeps once, its invariants). Against the growth of
    XLA's temporaries for the compiled gradient, which this replaced: the SpringChain toy
    exact, SPH coarse Case II 1.0006x, the grid 1.05x (XLA frees a little), at 1.5 s / 17 s
    of tracing instead of 11 s / 80 s of compiling (float64)."""
    state = jax.eval_shape(solver.init, params) if state is None else state  # shapes suffice

    def residuals(k):
        def k_steps(s):
            return advance(solver, s, params, k)

        pullback = jax.eval_shape(lambda s: jax.vjp(k_steps, s)[1], state)
        return sum(x.size * x.dtype.itemsize for x in jax.tree_util.tree_leaves(pullback))

    return max(0, int(residuals(8) - residuals(4)) // 4)


def gradient_memory(n_steps: int, interval: int, S: int, R: int) -> int:
    """Reverse-mode memory [bytes] of one-level checkpointing every `interval` steps: the
    saved states, plus one stretch's backward, which keeps each step's carried state and
    its residuals R (measured on the SpringChain toy: within 1.4x of XLA's temporaries)."""
    return (n_steps // interval + 1) * S + interval * (R + S)


def checkpoint_interval(solver, params, plan, budget: int = GRADIENT_MEMORY_BUDGET,
                        residual_bytes: int | None = None) -> int | str:
    """The steps b between saved states for one-level checkpointing (`rollout`), planned
    from measured memory (`gradient_memory`): n/b saved states against one stretch of b
    steps' residuals, smallest near b = sqrt(n S / (R + S)); among the intervals up to
    steps_per_output and its multiples, the one nearest that optimum that fits the budget.
    "nested" when none fits. residual_bytes: `step_residual_bytes`, if already measured."""
    state = jax.eval_shape(solver.init, params)  # shapes suffice
    S = state_bytes(state)
    R = step_residual_bytes(solver, params, state) if residual_bytes is None else residual_bytes
    spo, n = plan.steps_per_output, plan.n_steps
    candidates = list(range(1, spo + 1)) + [m * spo for m in range(2, plan.n_outputs + 1)]
    fitting = [b for b in candidates if gradient_memory(n, b, S, R) <= budget]
    if not fitting:
        return "nested"
    best = math.sqrt(n * S / (R + S))
    return min(fitting, key=lambda b: abs(math.log(b / best)))


def rollout(solver, params, plan, state=None, checkpoint=True):
    """Pure: the initial record plus plan.n_outputs records; (final state, obs, guards).

    Every leaf of the returned observations has a leading axis of n_outputs + 1.
    checkpoint: the reverse-mode scheme (`checkpoint_scheme`).
    """
    state = solver.init(params) if state is None else state
    spo, n = plan.steps_per_output, plan.n_outputs
    scheme = checkpoint_scheme(state, n, checkpoint, spo)
    within = isinstance(scheme, int) and scheme < spo  # states saved every `scheme` steps inside an output
    grouped = isinstance(scheme, int) and scheme >= spo  # states saved every scheme / spo outputs

    def frame(s, _):
        if within:
            q, r = divmod(spo, scheme)
            s, _ = lax.scan(jax.checkpoint(lambda c, _: (advance(solver, c, params, scheme), None)), s, None, length=q)
            if r:
                s = jax.checkpoint(lambda c: advance(solver, c, params, r))(s)
        else:
            s = advance(solver, s, params, spo)
        return s, record(solver, s, params)

    if scheme == "nested":
        frame = jax.checkpoint(frame)
    group = scheme // spo if grouped else max(1, int(round(math.sqrt(n)))) if scheme == "nested" else n
    n_groups, rest = divmod(n, group)

    def outputs(s, _):
        return lax.scan(frame, s, None, length=group)

    if scheme == "nested" or grouped:
        outputs = jax.checkpoint(outputs)
    first = record(solver, state, params)
    state, recs = lax.scan(outputs, state, None, length=n_groups)
    recs = jax.tree_util.tree_map(lambda a: a.reshape((n_groups * group,) + a.shape[2:]), recs)
    parts = [jax.tree_util.tree_map(lambda a: a[None], first), recs]
    if rest:
        tail_frame = jax.checkpoint(frame) if grouped else frame
        state, tail = lax.scan(tail_frame, state, None, length=rest)
        parts.append(tail)
    recs = jax.tree_util.tree_map(lambda *a: jnp.concatenate(a), *parts)
    return state, recs[0], recs[1]


def run(solver, params, plan, *, progress=None, checkpoint_path=None, checkpoint_every: int = 0,
        resume: bool = False, stop_after_chunks: int | None = None):
    """Host-driven run; returns (final state, observations, snapshots {output index: fields}).

    checkpoint_path / checkpoint_every: write the state every N chunks (atomically);
    resume: continue from checkpoint_path if it exists. stop_after_chunks: stop early
    (for testing interruption) after that many chunks, having written the checkpoint.
    """
    from .io import load_checkpoint, save_checkpoint

    limits = guard_limits(solver, params)
    state, rec = start(solver, params)
    check_guards(rec[1][0][None], {k: v[None] for k, v in rec[1][1].items()}, limits, plan)
    obs_parts, snapshots = [jax.tree_util.tree_map(lambda a: np.asarray(a)[None], rec[0])], {}
    if 0 in plan.snapshot_outputs:
        snapshots[0] = solver.fields(state)
    start_chunk = 0
    if resume and checkpoint_path is not None and Path(checkpoint_path).exists():
        state, obs_parts, snapshots, start_chunk = load_checkpoint(checkpoint_path, state, obs_parts[0], plan)
    chunk = chunk_program(solver, plan.chunk_outputs, plan.steps_per_output)
    LOG.info("%s", plan.describe())
    bar = ProgressBar(plan.t_end, enabled=progress)
    bar.update(sum(chunk_lengths(plan)[:start_chunk]) * plan.output_dt)
    try:
        for c in chunks(chunk, state, params, plan, start_chunk=start_chunk, bar=bar):
            state = c.state
            check_guards(*c.guards, limits, plan, offset=c.done - c.records + 1)
            obs_parts.append(c.obs)
            if c.done in plan.snapshot_outputs:
                snapshots[c.done] = solver.fields(state)
            last = c.index + 1 == c.count
            if checkpoint_path is not None and checkpoint_every and (c.index + 1) % checkpoint_every == 0 and not last:
                save_checkpoint(checkpoint_path, state, obs_parts, snapshots, c.index + 1, plan)
            if stop_after_chunks is not None and c.index + 1 >= stop_after_chunks and not last:
                raise KeyboardInterrupt(f"stopped after {c.index + 1} chunks (checkpoint at {checkpoint_path})")
    finally:
        bar.close()
    obs = jax.tree_util.tree_map(lambda *a: np.concatenate(a), *obs_parts)
    return state, obs, snapshots


def _is_traced(tree) -> bool:
    return any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(tree))


def simulate(scene, solver: str = "rans", params=None, plan=None, *, progress=None,
             checkpoint: bool = True, out: str | os.PathLike | None = None,
             checkpoint_every: int = 0, resume: bool = False, trajectory=None):
    """Run `scene` with `solver`; returns a `Result` (see io.py for its layout).

    params: a `Params` pytree (default `scene.params()`); plan: a `Plan` (default
    `plan(scene, solver)`). Under `jax.grad`/`jax.vmap`/`jax.jit` the run is one traced
    rollout (checkpointed when `checkpoint`), and a guard violation raises through
    `equinox.error_if`; otherwise the host loop runs with progress and guards, and
    `out` (a folder) receives `<scene>-<solver>.h5`; with `checkpoint_every` = N it also
    keeps `<scene>-<solver>.checkpoint.h5` (every N chunks) that `resume=True` continues
    from; it is removed when the run completes.
    """
    from .io import Result, write_result
    from .plan import plan as make_plan
    from .solver import get_solver
    from .xdmf import write_xdmf

    if plan is None:
        plan = make_plan(scene, solver)
    if plan.precision == "float64" and not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
    params = scene.params() if params is None else params
    params = jax.tree_util.tree_map(lambda a: jnp.asarray(a, plan.dtype), params)
    sol = get_solver(solver, scene, plan, trajectory=trajectory)
    if _is_traced(params):
        state, obs, (finite, values) = rollout(sol, params, plan, checkpoint=checkpoint)
        limits = guard_limits(sol, params)
        ok = within_guards(finite, values, limits)
        obs = eqx.error_if(obs, ~ok, f"{solver} run diverged (NaN/Inf or a guard: {', '.join(limits)}); "
                           "rerun outside jit/grad/vmap for the step and the cause")
        snapshots, ckpt = {}, None
    else:
        t0 = _time.perf_counter()
        ckpt = None if out is None else Path(out) / f"{scene.name}-{solver}.checkpoint.h5"
        state, obs, snapshots = run(sol, params, plan, progress=progress, checkpoint_path=ckpt,
                                    checkpoint_every=checkpoint_every, resume=resume)
        if progress is not False and sys.stderr.isatty():
            print(f"{solver}: {plan.n_steps} steps in {_time.perf_counter() - t0:.1f} s", file=sys.stderr)
    result = Result.from_observations(obs, scene, plan, solver, snapshots)
    if out is not None:
        write_xdmf(write_result(result, Path(out) / f"{scene.name}-{solver}.h5", trajectory=trajectory))
        if ckpt is not None:
            ckpt.unlink(missing_ok=True)
    return result
