"""What a solver provides to the run driver, and the registry of solvers.

A solver is built from (scene, plan) and offers pure functions of (state, params):

    init(params) -> state                 the state at t = 0 (the release); has a field `t`
    step(state, params) -> state          one fixed step of plan.dt
    observe(state, params) -> Observation what the gauges, the body and the diagnostics read
    guards(state, params) -> {name: (value, limit)}
                                          run-time checks: the run stops when value > limit
                                          (or is not finite)
    fields(state) -> {name: array}        field snapshots (host side, optional)

The driver (simulate.py) adds chunking, progress, guards, checkpointed gradients.
"""

from __future__ import annotations

import equinox as eqx
import jax

from .errors import SceneError
from .plan import SOLVERS

FORCE_NAMES = ("fluid", "friction", "contact", "normal")


class Observation(eqx.Module):
    """One record: gauge eta (n_gauges,) [m], box z, w [m, m/s], box forces (4,) [N/m]
    (FORCE_NAMES), water volume [m^2], solver diagnostics {name: scalar}."""

    eta: jax.Array
    z: jax.Array
    w: jax.Array
    forces: jax.Array
    water_volume: jax.Array
    diagnostics: dict




def get_solver(name: str, scene, plan, trajectory=None, members=()):
    """The solver called `name`, built for (scene, plan); `trajectory` (trajectory
    .Trajectory) drives the box when plan.box_motion is "prescribed"; `members`: a
    sweep's member scenes (SPH lays out and pads their particles)."""
    if name == "sph":
        from .sph.solver import SphSolver

        return SphSolver(scene, plan, trajectory=trajectory, members=members)
    if name == "rans":
        from .rans.solver import RansSolver

        return RansSolver(scene, plan, trajectory=trajectory)
    if name == "hydrostatic":
        from .hydrostatic import HydrostaticSolver

        return HydrostaticSolver(scene, plan)
    raise SceneError("solver", name, f"one of {', '.join(SOLVERS)}")
