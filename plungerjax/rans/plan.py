"""How the grid discretises a scene: its domain, cells and time-step bounds (the grid's
part of `plungerjax.plan`, which keeps the speed bound, the time step and the output
schedule common to all solvers; docs/design.md, choice 5).

- domain: from the end wall to `outlet_buffer` beyond the last gauge (a radiation outlet
  there), or to the flume's far wall;
- cells: dx, dz of the preset, counts rounded up to multiples of NX_MULTIPLE, NZ_MULTIPLE
  so that multigrid can coarsen; a domain that reaches the far wall gets dx = L / n with n
  chosen by `wall_to_wall_cells`; the box front on a cell face (`box_on_faces`);
- dt <= CFL_GRID min(dx, dz) / u_max (advective CFL) and 0.25 min(dx, dz)^2 / nu (the
  molecular viscous limit); the box stops one cell height above the bottom.
"""

from __future__ import annotations

import math

from ..choices import BoxMotion
from ..errors import SceneError
from ..scene import NU_WATER

TITLE = "RANS/VOF (grid)"  # the model's name in figures
BOX_MOTIONS = (BoxMotion.DYNAMIC, BoxMotion.PRESCRIBED)  # the grid's box follows a trajectory too
FITTED = ("friction",)  # the parameters calibrate may fit: those with a path to the gauges
CFL_GRID = 0.5
NX_MULTIPLE, NZ_MULTIPLE = 8, 16  # cell counts rounded up so multigrid can coarsen
BOX_FACE_TOLERANCE = 1e-6  # of a cell: L / dx this close to a whole number is whole


def domain_length(scene, outlet_buffer: float) -> float:
    """[m] to the outlet, `outlet_buffer` beyond the last gauge (or the dam-break column)."""
    x_far = max(scene.gauges.x)
    if scene.water.column is not None:
        x_far = max(x_far, scene.water.column.width)
    return min(scene.flume.length, x_far + outlet_buffer)


def discretise(scene, length: float, height: float, spacing: dict, u_max: float) -> dict:
    """The plan's grid fields for a domain of (length, height): spacing, counts, the
    box's stop length and the largest stable dt."""
    dx, dz = spacing["dx"], spacing["dz"]
    nx = NX_MULTIPLE * math.ceil(length / dx / NX_MULTIPLE - 1e-9)
    nz = NZ_MULTIPLE * math.ceil(height / dz / NZ_MULTIPLE - 1e-9)
    if nx * dx > scene.flume.length + 1e-12:  # the domain reaches the flume's end wall
        nx = wall_to_wall_cells(scene, dx, dz, nz)
        dx = scene.flume.length / nx
    if scene.box is not None:
        box_on_faces(scene.box.length, dx)
    length, height = nx * dx, nz * dz
    return dict(length=length, height=height, dx=dx, dz=dz, nx=nx, nz=nz, dp=0.0, h=0.0, c0=0.0, stop_length=dz,
                dt_max=min(CFL_GRID * min(dx, dz) / u_max, 0.25 * min(dx, dz) ** 2 / NU_WATER),
                outlet="radiation" if length < scene.flume.length - 1e-12 else "wall")


def check_switches(fields: dict) -> None:
    """Every grid switch is the grid's own (turbulence, bottom, air): nothing to refuse."""


def describe(plan) -> tuple[str, str]:
    """(the spacing line, the physics line) of `Plan.describe`."""
    return (f"  grid            {plan.nx} x {plan.nz} cells, dx = {plan.dx * 1e3:.3g} mm, dz = {plan.dz * 1e3:.3g} mm",
            f"  physics         turbulence: {plan.turbulence}, friction: {plan.friction_model}, "
            f"bottom: {plan.bottom}, enclosed air: {plan.air}")


def wall_to_wall_cells(scene, dx: float, dz: float, nz: int) -> int:
    """Cells across a domain that reaches the flume's end wall (dx then L / n). A dx that
    divides L is kept as asked. Otherwise, since dx must change anyway, n is the
    nearest to L / dx whose multigrid hierarchy ends at a coarse grid small enough for
    the dense solve (rans/pressure.py: an odd count cannot coarsen in x; measured, the dam
    break at 1.41 x the paper spacing took 85 cells, ended at an 85 x 12 level, factored
    densely every step, and ran 3.7x slower per simulated second than the finer paper
    grid), and, with a box, puts its front on a cell face; L / dx rounded if none within
    1/8 of it does."""
    from .pressure import COARSEST_CELLS, coarsening_factors

    length = scene.flume.length
    q = length / dx
    n0 = max(2, round(q))

    def fits(n):
        mx, mz = n, nz
        for cx, cz in coarsening_factors(n, nz, length / n, dz):
            mx, mz = mx // cx, mz // cz
        face = scene.box is None or abs(scene.box.length * n / length - round(scene.box.length * n / length)) \
            <= BOX_FACE_TOLERANCE
        return mx * mz <= COARSEST_CELLS and face

    if abs(q - n0) < 1e-9 * q or fits(n0):
        return n0
    near = sorted(range(max(2, math.floor(q * 7 / 8)), math.ceil(q * 9 / 8) + 1), key=lambda n: (abs(n - q), -n))
    return next((n for n in near if fits(n)), n0)


def box_on_faces(length: float, dx: float, field: str = "dx") -> None:
    """The grid needs the box front on a cell face: L / dx a whole number of cells.
    Measured (benchmarks/work_precision.py, Case II against the paper grid): with the
    front inside a column (7.07 and 14.1 cells) the gauge error was 0.51 and 0.56 of the
    crest, against 0.22 and 0.17 at 5 and 10 cells; the partly covered column in front
    of the box is a stiff cut cell the box slides along."""
    q = length / dx
    if abs(q - round(q)) > BOX_FACE_TOLERANCE or round(q) < 1:
        n = max(1, round(q))
        raise SceneError(field, dx if field == "dx" else length,
                         f"a grid spacing that puts the box front on a cell face: box length {length:g} m / dx "
                         f"{dx:g} m = {q:.4g} cells must be whole (e.g. dx = {length / n:.6g} or "
                         f"{length / (n + 1):.6g} m)")
