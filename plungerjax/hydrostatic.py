"""The still-water box: the falling box under gravity, wall friction and the hydrostatic
forces of undisturbed water (no waves, no added mass, no drag).

A reference model, not a wave model: it exercises the body dynamics, the driver and the
results file end to end, and bounds the real fall from below in time (no water is pushed
aside). The gauges read eta = 0 by construction. With the "excess" friction model the
normal force is zero in still water, so friction acts only with `friction_model="coulomb"` or
`"sidewall"` (the side gaps' hydrostatic pressure).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .body import BodyModel, BodyState, body_init, body_step, still_water_forces
from .choices import BoxMotion
from .errors import SceneError
from .protocol import FluidForce, Guard, Observation, Stage, run_stages
from .rans import plan as grid_plan


class HydrostaticState(eqx.Module):
    t: jax.Array
    body: BodyState
    forces: jax.Array  # the last step's (fluid, friction, contact, normal) [N m^-1]


class HydrostaticSolver:
    name = "hydrostatic"

    member_inputs = None

    def __init__(self, scene, plan, trajectory=None, members=()):
        """trajectory: refused (its box falls under the still-water forces); members: a
        sweep's scenes (their parameters suffice)."""
        if trajectory is not None:
            raise SceneError("trajectory", "a table", "none: the hydrostatic solver computes its box's fall")
        if scene.box is None:
            raise SceneError("box", None, "a box (the hydrostatic solver models only the box)")
        self.scene, self.plan = scene, plan
        self.model = BodyModel(height=scene.box.height, stop_length=plan.stop_length,
                               friction_model=plan.friction_model, flume_width=scene.flume.width)
        self.n_gauges = len(scene.gauges.x)

    def _force(self, z, params) -> FluidForce:
        fz, fx = still_water_forces(z, params.depth, params.length, self.model.height)
        zero = jnp.zeros_like(fz)
        return FluidForce(fz0=fz, fz1=zero, fx0=fx, fx1=zero, fx_hydro=fx)

    def init(self, params, member=None) -> HydrostaticState:
        dt = self.plan.dtype
        body = body_init(params.depth + params.start, dt)
        return HydrostaticState(t=jnp.zeros((), dt), body=body, forces=jnp.zeros(4, dt))

    @property
    def stages(self) -> tuple[Stage, ...]:
        return (Stage("body", self.move_body),)

    def step(self, state: HydrostaticState, params) -> HydrostaticState:
        return run_stages(self.stages, state, params)

    def move_body(self, state: HydrostaticState, params) -> HydrostaticState:
        """Dynamic equilibrium (body.py) under the still-water forces at the box's depth."""
        t_new = state.t + self.plan.dt
        body, f = body_step(state.body, self._force(state.body.z, params), params, self.model,
                            self.plan.dt, t_new)
        forces = jnp.stack([f.fluid, f.friction, f.contact, f.normal]).astype(state.forces.dtype)
        return HydrostaticState(t=t_new, body=body, forces=forces)

    def observe(self, state: HydrostaticState, params) -> Observation:
        b = state.body
        volume = params.depth * self.plan.length + 0.0 * b.z  # the water does not move here
        return Observation(eta=jnp.zeros(self.n_gauges, b.z.dtype), z=b.z, w=b.w, forces=state.forces,
                           water_volume=volume, diagnostics={"t_stop": b.t_stop})

    def guards(self, state: HydrostaticState, params) -> dict:
        # the box must not sink through the flume bottom (the stop holds it above)
        return {"box penetration below the bottom [m]": Guard(-state.body.z, 0.5 * self.plan.stop_length)}

    def fields(self, state) -> dict:
        return {}


class Planning:
    """The still-water reference is planned as the grid is (domain, cells, dt: rans/plan.py);
    it has no enclosed air to keep or vent."""

    TITLE = "hydrostatic reference"
    BOX_MOTIONS = (BoxMotion.DYNAMIC,)  # the still-water forces at the box's own depth
    FITTED = ("friction",)
    domain_length = staticmethod(grid_plan.domain_length)
    discretise = staticmethod(grid_plan.discretise)
    describe = staticmethod(grid_plan.describe)

    @staticmethod
    def check_switches(fields: dict) -> None:
        if "air" in fields:
            raise SceneError("air", fields["air"], "not set for this solver: the grid alone has enclosed air to keep "
                             "or vent (the hydrostatic reference has no flow)")
