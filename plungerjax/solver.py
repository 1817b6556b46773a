"""The registry of solvers: a name (`choices.SOLVERS`) to a solver built for (scene, plan),
and to the way it discretises a scene (`planning`). What a solver provides is
`protocol.Solver`; the registry is the one place that knows which class is which name."""

from __future__ import annotations

from .choices import SOLVERS
from .errors import SceneError


def get_solver(name: str, scene, plan, trajectory=None, members=()):
    """The solver called `name`, built for (scene, plan); `trajectory` (trajectory
    .Trajectory) drives the box when plan.box_motion is "prescribed"; `members`: a
    sweep's member scenes (the solver checks them and prepares its `member_inputs`)."""
    return solver_class(name)(scene, plan, trajectory=trajectory, members=members)


def solver_class(name: str):
    if name == "sph":
        from .sph.solver import SphSolver

        return SphSolver
    if name == "rans":
        from .rans.solver import RansSolver

        return RansSolver
    if name == "hydrostatic":
        from .hydrostatic import HydrostaticSolver

        return HydrostaticSolver
    raise SceneError("solver", name, f"one of {', '.join(SOLVERS)}")


def planning(name: str):
    """How solver `name` discretises a scene (`plan.plan` calls it) and what it offers: a
    module or object with domain_length(scene, outlet_buffer), discretise(scene, length,
    height, spacing, u_max), check_switches(fields), describe(plan), and TITLE (its name in
    figures), BOX_MOTIONS (the choices of box_motion it honours), FITTED (the parameters
    calibrate may fit) (rans/plan.py, sph/plan.py, hydrostatic.Planning)."""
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
