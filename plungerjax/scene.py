"""Scenes: the flume, the water, the falling box and the gauges, in SI units.

A scene is the physical description of one experiment, independent of the numerical
method. It is static (hashable, frozen dataclasses); the quantities a user varies,
differentiates or sweeps are also exposed as a pytree of arrays by `Scene.params()`.

The LIAM experiments of Yim et al. (2008, Table 1) are named `L{l}H{h}{start}`:
box length l in cm (5, 10, 15), still-water depth h in cm (6, 10, 18, 23), and the
initial box bottom relative to the still-water level (SWL): `P3` = +3 cm (aerial),
`M3` = -3 cm (partly submerged), `PM0` = 0. The name is authoritative; any name of
that form is a valid scene, listed in Table 1 or not (docs/physics.md, "The experiment").

Coordinates: x along the flume from the end wall the box slides on (an assumption the
paper does not state), z up from the flume bottom. Gauge positions are x in metres.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
from dataclasses import dataclass, field
from typing import Any

import jax.numpy as jnp

from .choices import PRESETS, check_switch
from .errors import SceneError
from .params import Params

G = 9.81  # gravity [m s^-2] (docs/physics.md, "Symbols and units": g = 9.81)
RHO_WATER = 1000.0  # [kg m^-3]
NU_WATER = 1.0e-6  # kinematic viscosity [m^2 s^-1]

BOX_HEIGHT = 0.10  # [m], all LIAM boxes
BOX_DENSITY = 1330.0  # [kg m^-3], specific weight 1.33 t/m^3
FRICTION = 0.66  # dynamic friction coefficient of the paper
FLUME_WIDTH = 0.30  # [m] the LIAM flume's width (the box spans it, sub-millimetre gaps at its sides)
DEFAULT_GAUGES = (0.40, 0.85)  # [m] from the end wall, the gauges the paper shows
T_END_MAX = 1000.0  # [s] the longest run a scene may ask for (the paper's records last 2 s)

LENGTHS_CM = (5, 10, 15)
DEPTHS_CM = (6, 10, 18, 23)
STARTS = {"P3": 0.03, "M3": -0.03, "PM0": 0.0}

# The 19 names the paper's (partly scrambled) Table 1 shows (docs/physics.md, "The experiment").
TABLE1 = (
    "L5H6P3", "L5H10P3", "L10H6P3", "L10H10P3", "L10H18P3", "L10H23P3",
    "L5H6M3", "L10H6M3", "L10H10M3", "L10H18M3", "L10H23M3", "L15H6M3",
    "L5H6PM0", "L5H10PM0", "L5H18PM0", "L10H6PM0", "L10H10PM0", "L10H18PM0", "L15H6PM0",
)  # fmt: skip
CASES = {"I": "L10H10M3", "II": "L10H10P3", "III": "L10H18P3"}
DEFAULT_CASE = CASES["II"]

_NAME = re.compile(r"^L(5|10|15)H(6|10|18|23)(P3|M3|PM0)$")


def _positive(where: str, value: float) -> None:
    if not value > 0:
        raise SceneError(where, value, "> 0")


@dataclass(frozen=True)
class Flume:
    """The flume [m]: computational extent, length along x and height along z, and its
    width across (the models are 2D per metre of width; the width enters only the
    `sidewall` friction, body.py).

    The LIAM flume is 12 m long, 0.45 m deep and 0.30 m wide; the plan crops the
    computational domain to what the gauges and the duration can feel.
    """

    length: float = 12.0
    height: float = 0.45
    width: float = FLUME_WIDTH

    def __post_init__(self):
        _positive("flume.length", self.length)
        _positive("flume.height", self.height)
        _positive("flume.width", self.width)


@dataclass(frozen=True)
class Column:
    """A dam-break water column against the end wall: width (x) and height (z) [m]."""

    width: float
    height: float

    def __post_init__(self):
        _positive("water.column.width", self.width)
        _positive("water.column.height", self.height)


@dataclass(frozen=True)
class Solitary:
    """A solitary wave added to the still water: crest amplitude and crest position [m]."""

    amplitude: float
    crest_x: float

    def __post_init__(self):
        _positive("water.solitary.amplitude", self.amplitude)


@dataclass(frozen=True)
class Water:
    """The water at t = 0: still water of `depth`, or (depth = 0) a dam-break column.

    A solitary wave may ride on the still water.
    """

    depth: float = 0.10
    column: Column | None = None
    solitary: Solitary | None = None

    def __post_init__(self):
        if self.column is None and not self.depth > 0:
            raise SceneError("water.depth", self.depth, "> 0 (or give water.column for a dam break)")
        if self.column is not None and self.depth != 0:
            raise SceneError(
                "water.depth", self.depth, "0 with water.column (a dam break has no other water)"
            )
        if self.solitary is not None and self.column is not None:
            raise SceneError("water.solitary", "given", "only on still water, not with water.column")
        if self.solitary is not None and self.solitary.amplitude > 0.8 * self.depth:
            raise SceneError(
                "water.solitary.amplitude",
                self.solitary.amplitude,
                f"<= 0.8 x depth = {0.8 * self.depth:.4g} m (solitary waves break near A/h = 0.78)",
            )


@dataclass(frozen=True)
class Box:
    """The falling box, flush against the end wall at x = 0 (0 <= x <= length).

    `start` is the initial box bottom above the still-water level [m] (negative:
    submerged). `friction` is the dynamic friction coefficient mu against the wall.
    """

    length: float = 0.10
    height: float = BOX_HEIGHT
    density: float = BOX_DENSITY
    friction: float = FRICTION
    start: float = 0.03

    def __post_init__(self):
        _positive("box.length", self.length)
        _positive("box.height", self.height)
        _positive("box.density", self.density)
        if not self.friction >= 0:
            raise SceneError("box.friction", self.friction, ">= 0")

    def mass(self) -> float:
        """Mass per unit width [kg m^-1] (docs/physics.md, "Body dynamics": M = rho_b L H)."""
        return self.density * self.length * self.height


@dataclass(frozen=True)
class Gauges:
    """Free-surface gauges at positions x [m] from the end wall."""

    x: tuple[float, ...] = DEFAULT_GAUGES

    def __post_init__(self):
        object.__setattr__(self, "x", tuple(float(v) for v in self.x))
        if len(self.x) == 0:
            raise SceneError("gauges.x", "[]", "at least one gauge position")


@dataclass(frozen=True)
class RunSettings:
    """How long to run and at what resolution (`[run]` in a scene file).

    resolution: a preset ("coarse", "paper", "fine") or explicit spacings in metres.
    """

    t_end: float = 2.0
    resolution: str = "paper"
    dx: float | None = None
    dz: float | None = None
    dp: float | None = None
    precision: str = "float32"
    output_rate: float = 100.0  # [Hz] gauges and body
    snapshots: tuple[float, ...] = ()  # [s] times of field snapshots
    frames: float | None = None  # [s] also a snapshot every `frames` seconds (animation frames)
    dt_scale: float | None = None  # the planned time step's multiple (plan switch; None: 1)
    trajectory: str | None = None  # a time,z table the box follows (`--trajectory`; prescribed box)

    def __post_init__(self):

        if not 0 < self.t_end <= T_END_MAX:  # also NaN and inf
            raise SceneError("run.t_end", self.t_end, f"(0, {T_END_MAX:g}] s")
        _positive("run.output_rate", self.output_rate)
        if self.resolution not in PRESETS and self.resolution != "custom":
            raise SceneError("run.resolution", self.resolution, f"one of {sorted(PRESETS)} or explicit dx, dz, dp")
        for name in ("dx", "dz", "dp"):
            v = getattr(self, name)
            if v is not None:
                _positive(f"run.{name}", v)
        if self.precision not in ("float32", "float64"):
            raise SceneError("run.precision", self.precision, "'float32' or 'float64'")
        object.__setattr__(self, "snapshots", tuple(float(t) for t in self.snapshots))
        for t in self.snapshots:
            if not 0 <= t <= self.t_end:
                raise SceneError("run.snapshots", t, f"[0, t_end = {self.t_end}] s")
        if self.frames is not None and not 0 < self.frames <= self.t_end:
            raise SceneError("run.frames", self.frames, f"(0, t_end = {self.t_end}] s")
        if self.dt_scale is not None and not 0 < self.dt_scale <= 10:
            raise SceneError("run.dt_scale", self.dt_scale, "(0, 10]: a multiple of the planned time step")
        if self.trajectory is not None and not (isinstance(self.trajectory, str) and self.trajectory):
            raise SceneError("run.trajectory", self.trajectory, "a path to a time,z CSV or a results file")

    def snapshot_times(self) -> tuple[float, ...]:
        """The snapshot times and, with `frames`, one every `frames` seconds from 0."""
        if self.frames is None:
            return self.snapshots
        n = int(round(self.t_end / self.frames))
        frames = {round(k * self.frames, 9) for k in range(n + 1) if k * self.frames <= self.t_end + 1e-9}
        return tuple(sorted(set(self.snapshots) | frames))


@dataclass(frozen=True)
class Physics:
    """Model switches a scene may fix (`[physics]` in a scene file); None leaves the plan's
    default. Names and choices are the plan's switches (`plan.SWITCH_CHOICES`); switches
    given to `plan` (the CLI's flags) override these."""

    friction_model: str | None = None
    turbulence: str | None = None
    bottom: str | None = None
    air: str | None = None
    sph_kernel: str | None = None
    density_diffusion: float | None = None

    def __post_init__(self):
        for name, value in self.switches().items():
            check_switch(name, value, f"physics.{name}")
        d = self.density_diffusion
        if d is not None and not (isinstance(d, (int, float)) and 0 <= d <= 1):
            raise SceneError("physics.density_diffusion", d, "[0, 1] (delta-SPH; 0.1 typical)")

    def switches(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if getattr(self, f.name) is not None}


@dataclass(frozen=True)
class Scene:
    """One experiment: flume, water, optional box, gauges, run settings and model switches."""

    name: str = DEFAULT_CASE
    flume: Flume = field(default_factory=Flume)
    water: Water = field(default_factory=Water)
    box: Box | None = field(default_factory=Box)
    gauges: Gauges = field(default_factory=Gauges)
    run: RunSettings = field(default_factory=RunSettings)
    physics: Physics = field(default_factory=Physics)

    def __post_init__(self):
        validate(self)

    @property
    def still_water_level(self) -> float:
        """SWL above the flume bottom [m]; for a dam break, the flume bottom (0)."""
        return self.water.depth

    def box_bottom0(self) -> float:
        """Initial box bottom above the flume bottom [m]."""
        assert self.box is not None
        return self.water.depth + self.box.start

    def params(self) -> Params:
        """The differentiable / sweepable parameters of this scene, as arrays."""
        box = self.box or Box()
        return Params(
            friction=jnp.asarray(box.friction),
            alpha=jnp.asarray(0.07),  # SPH artificial viscosity, paper: 0.07 (Eq. 16)
            start=jnp.asarray(box.start),
            density=jnp.asarray(box.density),
            depth=jnp.asarray(self.water.depth),
            length=jnp.asarray(box.length),
        )

    def replace(self, **changes: Any) -> Scene:
        return dataclasses.replace(self, **changes)


def validate(scene: Scene) -> None:
    """Raise SceneError naming the field, its value and the allowed range."""
    f, w, b = scene.flume, scene.water, scene.box
    top = w.depth if w.column is None else w.column.height
    if top >= f.height:
        field_name = "water.depth" if w.column is None else "water.column.height"
        raise SceneError(field_name, top, f"< flume.height = {f.height} m")
    if w.column is not None and w.column.width >= f.length:
        raise SceneError("water.column.width", w.column.width, f"< flume.length = {f.length} m")
    if w.solitary is not None and not 0 < w.solitary.crest_x < f.length:
        raise SceneError("water.solitary.crest_x", w.solitary.crest_x, f"(0, {f.length}) m")
    if b is not None:
        bottom = w.depth + b.start
        if bottom < 0:
            raise SceneError(
                "box.start", b.start,
                f">= -{w.depth:g} m (the box bottom would be {bottom:.4g} m, below the flume bottom)",
            )  # fmt: skip
        if bottom + b.height > f.height:
            raise SceneError(
                "box.start", b.start,
                f"<= {f.height - b.height - w.depth:.4g} m (the box top must start inside the flume, "
                f"height {f.height} m)",
            )  # fmt: skip
        if b.length >= f.length:
            raise SceneError("box.length", b.length, f"< flume.length = {f.length} m")
    x_min = b.length if b is not None else 0.0
    for x in scene.gauges.x:
        if not x_min < x < f.length:
            why = " (inside the box)" if b is not None and 0 <= x <= b.length else ""
            raise SceneError("gauges.x", x, f"({x_min:g}, {f.length:g}) m{why}")


def valid_names() -> list[str]:
    """Every name of the form L{5,10,15}H{6,10,18,23}{P3,M3,PM0}."""
    return [f"L{l}H{h}{s}" for l in LENGTHS_CM for h in DEPTHS_CM for s in STARTS]


def from_name(name: str, **run: Any) -> Scene:
    """Build a LIAM scene from its test name, e.g. `L10H18P3`; `run` sets RunSettings."""
    key = CASES.get(name, name)
    m = _NAME.match(key)
    if m is None:
        near = difflib.get_close_matches(key.upper(), valid_names(), n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(near)}?" if near else ""
        raise SceneError(
            "name", name, f"L{{5,10,15}}H{{6,10,18,23}}{{P3,M3,PM0}} or a case I, II, III{hint}"
        )
    length_cm, depth_cm, start = int(m[1]), int(m[2]), m[3]
    return Scene(
        name=key,
        water=Water(depth=depth_cm / 100),
        box=Box(length=length_cm / 100, start=STARTS[start]),
        run=RunSettings(**run),
    )
