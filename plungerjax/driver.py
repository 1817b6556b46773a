"""The chunk loop every host-driven run goes through (`simulate.run`, `sweep`'s batches).

A run advances `step(state, params)` in chunks: one jitted program (`chunk_program`) scans
up to `plan.chunk_outputs` outputs of `plan.steps_per_output` steps each, recording the
solver's observations and guard values at every output; the chunk lengths
(`chunk_lengths`) end at every field snapshot, and a short chunk runs through the same
compiled program (its length is traced). `chunks` is the loop itself: it runs the chunks
in order, slices each one's records to its length, logs its wall time and moves the
progress bar, and hands each chunk to the caller, who checks the guards (`check_guards`:
the first output past a limit, with its step and time), keeps snapshots and checkpoints
(one run) or collects members' records (a sweep's batch, `members=True`).
"""

from __future__ import annotations

import logging
import time as _time
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from .errors import SimulationDiverged
from .progress import LOG
from .protocol import Guard


def advance(solver, state, params, n_steps: int):
    return lax.fori_loop(0, n_steps, lambda _, s: solver.step(s, params), state)


def finite_state(state) -> jax.Array:
    leaves = [jnp.all(jnp.isfinite(x)) for x in jax.tree_util.tree_leaves(state)
              if jnp.issubdtype(jnp.asarray(x).dtype, jnp.inexact)]
    return jnp.all(jnp.stack(leaves)) if leaves else jnp.asarray(True)


def guard_values(solver, state, params):
    """(finite flag, guard values); the limits are static, read by guard_limits."""
    g = solver.guards(state, params)
    return finite_state(state), {k: jnp.asarray(v.value) for k, v in g.items()}


def record(solver, state, params):
    return solver.observe(state, params), guard_values(solver, state, params)


def chunk_program(solver, n_max: int, steps_per_output: int):
    """Jitted chunk(state, params, n): advance n <= n_max records (n traced, so a chunk cut
    short by a snapshot runs through the same compiled program: one compile per run, and
    runs of one scene and plan share it through the persistent cache whatever their
    t_end); returns the state and n_max records of observations and guard values, of
    which the first n are the run's (the rest are zeros: slice them off)."""

    def frame(state, params):
        state = advance(solver, state, params, steps_per_output)
        return state, record(solver, state, params)

    @jax.jit
    def chunk(state, params, n):
        blank = jax.tree_util.tree_map(lambda a: jnp.zeros(a.shape, a.dtype),
                                       jax.eval_shape(lambda s: record(solver, s, params), state))

        def one(s, i):
            return lax.cond(i < n, lambda s: frame(s, params), lambda s: (s, blank), s)

        return lax.scan(one, state, jnp.arange(n_max))

    return chunk


def guard_limits(solver, params) -> dict:
    """The guards' limits: static floats, read while tracing init and guards (nothing is
    computed; op by op, the init's small ops were compiled one at a time, ~60 ms each)."""
    limits = {}

    def read(p):
        limits.update({k: Guard(None, float(v.limit), bool(v.step_limited))
                       for k, v in solver.guards(solver.init(p), p).items()})

    jax.eval_shape(read, params)
    return limits


def start(solver, params):
    """The initial state and its record, as one compiled program (op by op, a grid run's
    start compiled a few dozen small programs: 3.2 s against 0.8 s, coarse Case II)."""
    def start(p):
        state = solver.init(p)
        return state, record(solver, state, p)

    return jax.jit(start)(params)


def within_guards(finite, values, limits):
    """Traced: whether every record is finite and within every guard's limit (a rollout's
    guards: simulate under a trace, calibrate)."""
    ok = jnp.all(finite)
    for k, v in values.items():
        ok = ok & jnp.all(v <= limits[k].limit)
    return ok


def check_guards(finite, values, limits, plan, offset: int = 0) -> None:
    """Raise SimulationDiverged at the first record that breaks a guard."""
    finite = np.asarray(finite)
    bad = [np.flatnonzero(~finite)]
    for name, v in values.items():
        v = np.asarray(v)
        bad.append(np.flatnonzero(~(v <= limits[name].limit)))
    first = min((b[0] for b in bad if b.size), default=None)
    if first is None:
        if LOG.isEnabledFor(logging.DEBUG):
            margins = ", ".join(f"{name} {float(np.max(v)):.3g} / {limits[name].limit:.3g}"
                                for name, v in values.items())
            LOG.debug("guards, largest of the chunk / limit: %s", margins)
        return
    k = offset + int(first)
    step, t = k * plan.steps_per_output, k * plan.output_dt
    if not finite[first]:
        raise SimulationDiverged(step, t, "state", float("nan"), "finite (NaN or Inf found)", plan.dt_scale,
                                 step_limited=True)
    for name, v in values.items():
        v = np.asarray(v)
        if not v[first] <= limits[name].limit:
            raise SimulationDiverged(step, t, name, float(v[first]), f"<= {limits[name].limit:.6g}", plan.dt_scale,
                                     step_limited=limits[name].step_limited)


def chunk_lengths(plan) -> list[int]:
    """Chunk lengths (in records) covering n_outputs, ending at every snapshot."""
    ends = set(range(plan.chunk_outputs, plan.n_outputs, plan.chunk_outputs))
    ends |= {k for k in plan.snapshot_outputs if 0 < k < plan.n_outputs}
    ends = sorted(ends | {plan.n_outputs})
    return [b - a for a, b in zip([0] + ends[:-1], ends)]


class Chunk(NamedTuple):
    """One chunk of a run, as `chunks` hands it over: its index among `count`, the state
    after it, its `records` observations and (finite flag, guard values), and the outputs
    done so far (the chunk's included)."""

    index: int
    count: int
    state: object
    obs: object
    guards: tuple
    records: int
    done: int


def chunks(chunk, state, params, plan, *, start_chunk: int = 0, bar=None, t_done: float = 0.0,
           members: bool = False):
    """The chunk loop: run `chunk` (a `chunk_program`, vmapped or looped for a sweep's batch)
    through the plan's chunks from `start_chunk`, yielding a `Chunk` after each; the bar
    moves to t_done + the simulated time done once the caller has taken the chunk.
    members: the records carry a leading member axis (sliced along the next one)."""
    lengths = chunk_lengths(plan)
    done = sum(lengths[:start_chunk])
    for i in range(start_chunk, len(lengths)):
        n = lengths[i]
        t0 = _time.perf_counter()
        state, out = chunk(state, params, n)
        cut = (slice(None), slice(0, n)) if members else slice(0, n)
        obs, guards = jax.tree_util.tree_map(lambda a, cut=cut: np.asarray(a)[cut], out)
        LOG.debug("chunk %d of %d: %d outputs in %.2f s%s", i + 1, len(lengths), n, _time.perf_counter() - t0,
                  " (compiling included)" if i == start_chunk else "")
        done += n
        yield Chunk(i, len(lengths), state, obs, guards, n, done)
        if bar is not None:
            bar.update(t_done + done * plan.output_dt)

