"""The registry of solvers: a name (`choices.SOLVERS`) to a solver built for (scene, plan),
and to the way it discretises a scene (`planning`). What a solver provides is
`protocol.Solver`; the registry is the one place that knows which class is which name."""

from __future__ import annotations

from .choices import SOLVERS
from .errors import SceneError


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


def planning(name: str):
    """How solver `name` discretises a scene (`plan.plan` calls it): a module or object with
    domain_length(scene, outlet_buffer), discretise(scene, length, height, spacing, u_max),
    check_switches(fields) and describe(plan) (rans/plan.py, sph/plan.py)."""
    if name == "sph":
        from .sph import plan as particles

        return particles
    if name == "rans":
        from .rans import plan as grid

        return grid
    if name == "hydrostatic":
        from .hydrostatic import Planning

        return Planning
    raise SceneError("solver", name, f"one of {', '.join(SOLVERS)}")
