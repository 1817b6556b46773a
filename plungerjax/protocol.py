"""What a solver provides to the run driver: the records it returns and the methods it has.

A solver is built from (scene, plan) and offers pure functions of (state, params):

    init(params) -> state                 the state at t = 0 (the release); has a field `t`
    step(state, params) -> state          one fixed step of plan.dt
    observe(state, params) -> Observation what the gauges, the body and the diagnostics read
    guards(state, params) -> {name: Guard}
                                          run-time checks: the run stops when value > limit
                                          (or is not finite); a Guard says whether a
                                          shorter time step relieves it
    fields(state) -> {name: array}        field snapshots (host side, optional)

The driver (driver.py, simulate.py) adds chunking, progress, guards, checkpointed gradients. This
module imports only jax and equinox: the solvers import it, the registry (solver.py)
imports the solvers, and nothing here imports back.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol, runtime_checkable

import equinox as eqx
import jax

FORCE_NAMES = ("fluid", "friction", "contact", "normal")


class Guard(NamedTuple):
    """One run-time check of a solver: the run stops where `value` (traced) exceeds `limit`
    (a static float) or is not finite. `step_limited`: a shorter time step relieves it (a
    speed or step bound: the error then advises a smaller dt_scale); a wall crossed, a
    neighbour list overfull or a box through the bottom is not."""

    value: Any
    limit: float
    step_limited: bool = False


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

    scene: Any
    plan: Any

    def init(self, params) -> Any: ...

    def step(self, state, params) -> Any: ...

    def observe(self, state, params) -> Observation: ...

    def guards(self, state, params) -> dict: ...

    def fields(self, state) -> dict: ...
