"""How the SPH discretises a scene: its domain, particles and time-step bounds (the
particles' part of `plungerjax.plan`, which keeps the speed bound, the time step and the
output schedule common to all solvers; docs/design.md, choice 5).

- domain: closed by a far wall (no outlet), far enough that its reflection reaches no
  gauge before t_end; whole lattice columns and rows of spacing dp;
- h = H_OVER_DP dp (sph/solver.py: why), c0 = 10 u_max (Mach <= 0.1, docs/physics.md,
  "Tait EOS");
- dt <= CFL_SPH h / (c0 + u_max) (acoustic CFL) and 0.25 sqrt(h / g) (the body-force
  limit); the box stops one particle spacing above the bottom.
"""

from __future__ import annotations

import math

from ..choices import Bottom, BoxMotion
from ..errors import SceneError
from ..scene import G

TITLE = "SPH"  # the model's name in figures
BOX_MOTIONS = (BoxMotion.DYNAMIC, BoxMotion.PRESCRIBED)
FITTED = ("friction", "alpha")  # the parameters calibrate may fit (alpha: the artificial viscosity, Eq. 16)
CFL_SPH = 0.2
H_OVER_DP = 1.3  # smoothing length over particle spacing (sph/solver.py: why)


def domain_length(scene, outlet_buffer: float) -> float:
    """[m] to the far wall: the reflection of a wave from the box front x0 (at most
    sqrt(1.5 g h), the crest of A/h = 0.5) travels to the wall and back to gauge x_g in
    (D - x0) + (D - x_g) <= c t_end, and the farthest gauge binds (the nearest, used until
    2026-12-22, left the far gauge of a 1.2 s Case II run 18 cm from the wall, where the
    crest read 0.335 h instead of 0.30 h). `outlet_buffer` is the grid's: unused here."""
    x_far = max(scene.gauges.x)
    if scene.water.column is not None:
        x_far = max(x_far, scene.water.column.width)
    c = math.sqrt(G * 1.5 * max(scene.water.depth, 1e-3))
    x0 = scene.box.length if scene.box else 0.0
    need = max(0.5 * (c * scene.run.t_end + x0 + max(scene.gauges.x)) + 0.05, x_far + 0.05)
    return min(scene.flume.length, need)


def discretise(scene, length: float, height: float, spacing: dict, u_max: float) -> dict:
    """The plan's particle fields for a domain of (length, height): whole lattice columns
    and rows (the far wall stands dp/2 beyond the last column), h, c0, the stop length and
    the largest stable dt."""
    dp = spacing["dp"]
    h, c0 = H_OVER_DP * dp, 10.0 * u_max
    return dict(length=dp * max(1, math.floor(length / dp + 1e-9)), height=dp * math.ceil(height / dp - 1e-9),
                dx=0.0, dz=0.0, nx=0, nz=0, dp=dp, h=h, c0=c0, stop_length=dp, outlet="wall",
                dt_max=min(CFL_SPH * h / (c0 + u_max), 0.25 * math.sqrt(h / G)))


def check_switches(fields: dict) -> None:
    """The grid's switches that the particles cannot honour."""
    if fields.get("bottom", Bottom.FREE_SLIP) != Bottom.FREE_SLIP:
        raise SceneError("bottom", fields["bottom"], "free-slip for SPH (its walls are repellent lines, free slip)")
    if "air" in fields:
        raise SceneError("air", fields["air"], "not set for this solver: the grid alone has enclosed air to keep "
                         "or vent (SPH has no air phase: its voids are empty)")


def describe(plan) -> tuple[str, str]:
    """(the spacing line, the physics line) of `Plan.describe`."""
    diffusion = f"delta-SPH {plan.density_diffusion:g}" if plan.density_diffusion else "none"
    return (f"  particles       dp = {plan.dp * 1e3:.3g} mm, h = {plan.h * 1e3:.3g} mm, c0 = {plan.c0:.3g} m/s",
            f"  physics         kernel: {plan.sph_kernel}, density diffusion: {diffusion}, "
            f"box: {plan.box_motion}, friction: {plan.friction_model}")
