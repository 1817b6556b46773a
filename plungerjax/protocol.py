"""What a solver provides to the run driver: the records it returns and the methods it has.

A solver is built from (scene, plan[, trajectory, members]) and offers pure functions of
(state, params):

    init(params, member=None) -> state    the state at t = 0 (the release); has a field `t`;
                                          `member`: one row of `member_inputs` (a sweep's)
    stages -> (Stage, ...)                the step's parts in order; each maps (work, params)
                                          to the next stage's work, the first takes the
                                          state, the last returns the new state
    step(state, params) -> state          one fixed step of plan.dt: `run_stages(stages)`
    observe(state, params) -> Observation what the gauges, the body and the diagnostics read
    guards(state, params) -> {name: Guard}
                                          run-time checks: the run stops when value > limit
                                          (or is not finite); a Guard says whether a
                                          shorter time step relieves it
    fields(state) -> {name: array}        field snapshots (host side, optional)

and two attributes: `member_inputs`, what `init` needs per member beyond the parameters (a
pytree with a leading axis over the `members` scenes it was built with, or None: the
parameters suffice), and `name`, its name in the registry (choices.SOLVERS).

A solver moves its box through body.py, handing it the step's fluid force as a
`FluidForce` (affine in the box's new velocity).

The driver (driver.py, simulate.py) adds chunking, progress, guards, checkpointed gradients. This
module imports only jax and equinox: the solvers import it, the registry (solver.py)
imports the solvers, and nothing here imports back.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple, Protocol, runtime_checkable

import equinox as eqx
import jax
import jax.numpy as jnp

FORCE_NAMES = ("fluid", "friction", "contact", "normal")


class Guard(NamedTuple):
    """One run-time check of a solver: the run stops where `value` (traced) exceeds `limit`
    (a static float) or is not finite. `step_limited`: a shorter time step relieves it (a
    speed or step bound: the error then advises a smaller dt_scale); a wall crossed, a
    neighbour list overfull or a box through the bottom is not."""

    value: Any
    limit: float
    step_limited: bool = False


class Stage(NamedTuple):
    """One named part of a solver's step: `run(work, params) -> work`. Benchmarks time a
    stage by jitting its `run` alone on the work the stages before it produce."""

    name: str
    run: Callable


def run_stages(stages, state, params):
    """One step: each stage in order, under its `jax.named_scope` (profiles and XLA dumps
    name the parts of a step by it)."""
    work = state
    for stage in stages:
        with jax.named_scope(stage.name):
            work = stage.run(work, params)
    return work


class FluidForce(eqx.Module):
    """The fluid force a solver hands to the body (body.py) per unit width [N m^-1], affine in the new velocity W':

    fz(W') = fz0 + fz1 W'  vertical (up positive);
    fx(W') = fx0 + fx1 W'  horizontal on the front face, positive pressing toward the wall;
    fx_hydro               the still-water hydrostatic value of fx (the gap counter-pressure).
    """

    fz0: jax.Array
    fz1: jax.Array
    fx0: jax.Array
    fx1: jax.Array
    fx_hydro: jax.Array

    @classmethod
    def constant(cls, fz=0.0, fx=0.0, fx_hydro=0.0) -> FluidForce:
        z = jnp.zeros_like(jnp.asarray(fz))
        return cls(jnp.asarray(fz), z, jnp.asarray(fx) + z, z, jnp.asarray(fx_hydro) + z)


class Observation(eqx.Module):
    """One record: gauge eta (n_gauges,) [m], box z, w [m, m/s], box forces (4,) [N/m]
    (FORCE_NAMES), water volume [m^2], solver diagnostics {name: scalar}."""

    eta: jax.Array
    z: jax.Array
    w: jax.Array
    forces: jax.Array
    water_volume: jax.Array
    diagnostics: dict


@runtime_checkable
class Solver(Protocol):
    """The methods the driver calls (module docstring); every registered solver has them."""

    name: str
    scene: Any
    plan: Any
    member_inputs: Any

    @property
    def stages(self) -> tuple[Stage, ...]: ...

    def init(self, params, member=None) -> Any: ...

    def step(self, state, params) -> Any: ...

    def observe(self, state, params) -> Observation: ...

    def guards(self, state, params) -> dict: ...

    def fields(self, state) -> dict: ...
