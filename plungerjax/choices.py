"""The names a scene or a plan may choose, in one place: the solvers, the spacing presets
and the model switches with their choices, each an enumeration. It imports nothing of the
package but its errors, so the scene, the plan, the registry and the command line all read
it without a cycle.

The enumerations are `StrEnum`s: a member equals its name as written in a scene file, a
results file or on the command line (`Bottom.SMOOTH_WALL == "smooth-wall"`), formats as
it and is stored as it (JSON, HDF5 attributes); the code compares plans' switches with
the members, never with string literals (tests/test_architecture.py)."""

from __future__ import annotations

from enum import StrEnum

from .errors import SceneError


class SolverName(StrEnum):
    RANS = "rans"  # the grid: RANS/VOF on a MAC grid (rans/)
    SPH = "sph"  # weakly compressible SPH (sph/)
    HYDROSTATIC = "hydrostatic"  # the box under still-water forces alone (hydrostatic.py)


class FrictionModel(StrEnum):  # body.py
    EXCESS = "excess"
    COULOMB = "coulomb"
    SIDEWALL = "sidewall"
    NONE = "none"


class Turbulence(StrEnum):  # rans/turbulence.py
    K_EPSILON = "k-epsilon"
    LAMINAR = "laminar"


class Bottom(StrEnum):  # rans/momentum.py bed_drag
    FREE_SLIP = "free-slip"
    SMOOTH_WALL = "smooth-wall"


class Air(StrEnum):  # rans/freesurface.py: enclosed air keeps its volume or is vented
    KEPT = "kept"
    VENTED = "vented"


class Outlet(StrEnum):  # rans/plan.py: a radiation outlet before the flume's far wall, or the wall
    RADIATION = "radiation"
    WALL = "wall"


class Kernel(StrEnum):  # sph/kernels.py
    JOHNSON = "johnson"
    WENDLAND = "wendland"


class BoxMotion(StrEnum):  # body.py: dynamic equilibrium, or a trajectory's table
    DYNAMIC = "dynamic"
    PRESCRIBED = "prescribed"


SOLVERS = tuple(SolverName)  # the registry's names (solver.get_solver): the one list

# Spacings [m]: "paper" is the paper's grid (dx = 5 mm, dz = 2.5 mm) and SPH lattice
# (dp = 4 mm); "coarse" doubles them, "fine" halves them.
PRESETS = {
    "coarse": {"dx": 0.010, "dz": 0.005, "dp": 0.008},
    "paper": {"dx": 0.005, "dz": 0.0025, "dp": 0.004},
    "fine": {"dx": 0.0025, "dz": 0.00125, "dp": 0.002},
}

SWITCHES = {
    "friction_model": FrictionModel, "turbulence": Turbulence, "bottom": Bottom, "air": Air, "outlet": Outlet,
    "chunk_outputs": None, "sph_kernel": Kernel, "density_diffusion": None, "box_motion": BoxMotion,
}  # the plan switches and their enumerations (None: a number, checked in `plan`)
SWITCH_CHOICES = {k: None if e is None else tuple(e) for k, e in SWITCHES.items()}


def check_switch(key: str, value, field_name: str | None = None) -> None:
    """SceneError unless `key` is a plan switch and `value` one of its choices."""
    if key not in SWITCH_CHOICES:
        raise SceneError(field_name or key, value, f"a plan switch: {', '.join(SWITCH_CHOICES)}")
    if SWITCH_CHOICES[key] is not None and value not in SWITCH_CHOICES[key]:
        raise SceneError(field_name or key, value, f"one of {', '.join(SWITCH_CHOICES[key])}")


def typed_switch(key: str, value):
    """`value` as the member of switch `key`'s enumeration (a number stays a number)."""
    return value if SWITCHES.get(key) is None else SWITCHES[key](value)
