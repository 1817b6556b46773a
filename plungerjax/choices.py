"""The names a scene or a plan may choose, in one place: the solvers, the spacing presets
and the model switches with their choices. It imports nothing of the package but its
errors, so the scene, the plan, the registry and the command line all read it without a
cycle."""

from __future__ import annotations

from .errors import SceneError

SOLVERS = ("rans", "sph", "hydrostatic")  # the registry's names (solver.get_solver): the one list

# Spacings [m]: "paper" is the paper's grid (dx = 5 mm, dz = 2.5 mm) and SPH lattice
# (dp = 4 mm); "coarse" doubles them, "fine" halves them.
PRESETS = {
    "coarse": {"dx": 0.010, "dz": 0.005, "dp": 0.008},
    "paper": {"dx": 0.005, "dz": 0.0025, "dp": 0.004},
    "fine": {"dx": 0.0025, "dz": 0.00125, "dp": 0.002},
}

SWITCH_CHOICES = {
    "friction_model": ("excess", "coulomb", "sidewall", "none"), "turbulence": ("k-epsilon", "laminar"),
    "bottom": ("free-slip", "smooth-wall"), "air": ("kept", "vented"), "outlet": ("radiation", "wall"),
    "chunk_outputs": None, "sph_kernel": ("johnson", "wendland"), "density_diffusion": None,
    "box_motion": ("dynamic", "prescribed"),
}  # the plan switches and their choices (None: a number, checked in `plan`)


def check_switch(key: str, value, field_name: str | None = None) -> None:
    """SceneError unless `key` is a plan switch and `value` one of its choices."""
    if key not in SWITCH_CHOICES:
        raise SceneError(field_name or key, value, f"a plan switch: {', '.join(SWITCH_CHOICES)}")
    if SWITCH_CHOICES[key] is not None and value not in SWITCH_CHOICES[key]:
        raise SceneError(field_name or key, value, f"one of {', '.join(SWITCH_CHOICES[key])}")
