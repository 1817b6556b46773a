"""The plan: a scene turned into the static settings of one run.

Everything here fixes array shapes or code paths (domain, spacing, dt, step counts,
output cadence, precision, physics switches), so the plan is hashable and part of the
jit cache key. What varies between members of a sweep or is differentiated lives in
`Params` instead. t = 0 is the release of the box.

Time step (docs/design.md, choice 5): one fixed dt per run, from a priori bounds on the
speeds the scene can produce, checked at run time by the driver's guards:

    u_max  = max( 1.5 sqrt(2 g (h + max(start, 0))),  1.5x the free fall of the box to the
                                                    bottom: the jet from under the box at
                                                    the stop reaches 1.9x (3.1 m/s, Case II,
                                                    paper grid, after the slamming impulse
                                                    and the enclosed-air fixes), the x-CFL
                                                    uses dx = 2 dz, so CFL <= 0.33 there
                  1.5 W_c (1 + L / h),              squeeze-out at the impact: the box (length
                                                    L) meets the water at W_c = sqrt(2 g start)
                                                    and pushes W_c L per unit time out under its
                                                    front through the depth h (continuity);
                                                    measured, coarse grid: 2.0 m/s at L10H6P3's
                                                    impact (this gives 2.05 / 1.5 without the
                                                    factor; its CFL guard tripped at 0.501 when
                                                    the bound was the free fall, 1.99 m/s), 1.37
                                                    at L10H18P3's (1.20)
                  2 sqrt(g h_w) )                   dam-break front / long-wave scale,
                                                    h_w the highest water (depth, column)
           the first two x max(1, rho_b / 1330)^0.75: a box denser than the paper's
                                                    sinks faster and its stop squeezes a
                                                    faster jet; measured (coarse grid, 0.8
                                                    s, drops -3, +3, +10 cm; run at dt x 0.5,
                                                    CFL scaled to dt x 1 without the factor):
                                                    largest CFL 0.23-0.42 at 1330 kg/m^3,
                                                    0.37-0.58 at 2000, 0.53-0.68 at 3000
                                                    (guard 0.5); the factor (1.36, 1.84)
                                                    brings them to <= 0.43 and <= 0.37
    grid:  dt <= C_cfl min(dx, dz) / u_max          advective CFL, C_cfl = 0.5
           dt <= 0.25 min(dx, dz)^2 / nu            molecular viscous limit
    SPH:   c0  = 10 u_max                           Mach <= 0.1 (docs/physics.md, "Tait EOS")
           dt <= 0.2 h / (c0 + u_max)               acoustic CFL
           dt <= 0.25 sqrt(h / g)                   body-force limit

The plan switch `outlet_buffer` [m] sets how far beyond the last gauge the grid's domain
reaches its radiation outlet (default OUTLET_BUFFER; benchmarks/physics_switches.py
measures what a shorter one saves and costs).

The plan switch `u_max` replaces the bound (a sweep plans its envelope domain for its
members' largest bound, not for the bound of the corner scene of all their maxima). The
plan switch `dt_scale` multiplies that dt (a smaller step where a guard trips; the
stability studies of benchmarks/ go past 1). dt is then shortened so that an integer
number of steps fills one output interval.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass

from .choices import (  # noqa: F401
    PRESETS,
    SOLVERS,
    SWITCH_CHOICES,
    SWITCHES,
    Air,
    Bottom,
    BoxMotion,
    FrictionModel,
    Kernel,
    Outlet,
    SolverName,
    Turbulence,
    check_switch,
    typed_switch,
)
from .errors import SceneError
from .scene import T_END_MAX, G, Scene
from .solver import planning

SPLASH = 1.5  # flow speeds near the box over its free-fall speed (module docstring)
PAPER_DENSITY, HEAVY_EXPONENT = 1330.0, 0.75  # box speeds grow with density above the paper's (docstring)
DT_SCALE_MAX = 10.0  # the plan switch dt_scale multiplies the bounds' dt (stability studies go past 1:
# benchmarks/stability.py found no SPH failure up to 4, the old ceiling; the guards still stop a run)
OUTLET_BUFFER = 0.55  # [m] beyond the last gauge to the grid's outlet (paper: 1.40 - 0.85)


@dataclass(frozen=True)
class Plan:
    """Static settings of one run. Lengths in m, times in s.

    solver:          "rans", "sph" or "hydrostatic".
    length, height:  computational domain (x from the end wall, z from the bottom).
    dx, dz, nx, nz:  grid spacing and cell counts (grid solver; 0 for SPH).
    dp, h, c0:       particle spacing, smoothing length, numerical sound speed (SPH; 0 else).
    dt, n_steps:     the fixed time step and the number of steps.
    steps_per_output, n_outputs: gauges and body are recorded every steps_per_output steps.
    snapshot_outputs: output indices (1-based: after that many outputs) of field snapshots.
    chunk_outputs:   outputs per jitted chunk (guards and progress run between chunks).
    u_max:           the a priori speed bound dt was chosen from.
    stop_length:     gap below which the box counts as stopped (one cell height / dp).
    friction_model:  "excess" (default), "coulomb", "sidewall" or "none" (body.py).
    turbulence:      "k-epsilon" or "laminar" (grid).
    bottom:          "free-slip" (the paper's) or "smooth-wall" (the bed's shear stress by the
                     law of the wall; grid: rans/momentum.py).
    air:             grid: enclosed air "kept" (at its volume, rans/freesurface.py; default) or
                     "vented" (held at the atmosphere's pressure, a one-fluid VOF without a
                     bubble model: the void collapses).
    outlet:          "radiation" where the domain ends before the flume, else "wall".
    sph_kernel:      "johnson" (the paper's, Eqs. 17-18) or "wendland" (SPH).
    density_diffusion: delta-SPH coefficient (0: off, the paper's scheme; 0.1 typical).
    box_motion:      "dynamic" (dynamic equilibrium) or "prescribed" (a trajectory).
    dt_scale:        the multiple of the bounds' dt this plan was made with (plan switch).
    """

    solver: SolverName
    resolution: str
    precision: str
    length: float
    height: float
    dx: float
    dz: float
    nx: int
    nz: int
    dp: float
    h: float
    c0: float
    dt: float
    n_steps: int
    steps_per_output: int
    n_outputs: int
    snapshot_outputs: tuple[int, ...]
    chunk_outputs: int
    u_max: float
    stop_length: float
    friction_model: FrictionModel = FrictionModel.EXCESS
    turbulence: Turbulence = Turbulence.K_EPSILON
    bottom: Bottom = Bottom.FREE_SLIP
    air: Air = Air.KEPT
    outlet: Outlet = Outlet.RADIATION
    sph_kernel: Kernel = Kernel.JOHNSON
    density_diffusion: float = 0.0
    box_motion: BoxMotion = BoxMotion.DYNAMIC
    dt_scale: float = 1.0

    def __post_init__(self):  # the solver and the switches as their enumerations, however given (a file's strings)
        if self.solver not in SOLVERS:
            raise SceneError("solver", self.solver, f"one of {', '.join(SOLVERS)}")
        object.__setattr__(self, "solver", SolverName(self.solver))
        for key, choices in SWITCHES.items():
            if choices is not None:
                check_switch(key, getattr(self, key))
                object.__setattr__(self, key, typed_switch(key, getattr(self, key)))

    @property
    def t_end(self) -> float:
        return self.n_steps * self.dt

    @property
    def output_dt(self) -> float:
        return self.steps_per_output * self.dt

    @property
    def dtype(self):
        import jax.numpy as jnp

        return jnp.float64 if self.precision == "float64" else jnp.float32

    def replace(self, **changes) -> Plan:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["snapshot_outputs"] = list(self.snapshot_outputs)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Plan:
        d = dict(d)
        d["snapshot_outputs"] = tuple(d["snapshot_outputs"])
        return cls(**d)

    def describe(self) -> str:
        """A human-readable summary (`plungerjax show`)."""
        spacing, physics = planning(self.solver).describe(self)
        lines = [f"plan ({self.solver}, {self.resolution}, {self.precision}):"]
        lines.append(f"  domain          {self.length:.4g} m x {self.height:.4g} m, outlet: {self.outlet}")
        lines.append(spacing)
        lines.append(f"  time step       dt = {self.dt:.4g} s ({self.n_steps} steps to t = {self.t_end:.4g} s; u_max = {self.u_max:.3g} m/s)")
        lines.append(f"  output          every {self.steps_per_output} steps ({1 / self.output_dt:.4g} Hz), {self.n_outputs} records")
        if self.snapshot_outputs:
            times = ", ".join(f"{k * self.output_dt:.3g}" for k in self.snapshot_outputs)
            lines.append(f"  snapshots       t = {times} s")
        lines.append(physics)
        return "\n".join(lines)

    def __str__(self) -> str:
        return json.dumps(self.to_dict())


def speed_bound(scene: Scene) -> float:
    """A priori bound on the flow and body speeds [m s^-1] (module docstring)."""
    w = scene.water
    water_top = w.depth if w.column is None else w.column.height
    if w.solitary is not None:
        water_top += w.solitary.amplitude
    u = 2.0 * math.sqrt(G * water_top)
    if scene.box is not None:
        heavy = max(1.0, scene.box.density / PAPER_DENSITY) ** HEAVY_EXPONENT
        u = max(u, heavy * SPLASH * math.sqrt(2.0 * G * (w.depth + max(scene.box.start, 0.0))))
        impact = math.sqrt(2.0 * G * max(scene.box.start, 0.0))  # the box's speed when it meets the water
        u = max(u, heavy * SPLASH * impact * (1.0 + scene.box.length / max(w.depth, 1e-3)))  # squeeze-out
    return u


def _domain_height(scene: Scene, flume_height: float) -> float:
    w = scene.water
    top = w.depth if w.column is None else w.column.height
    if w.solitary is not None:
        top += w.solitary.amplitude
    if scene.box is not None:
        top = max(top, scene.box_bottom0() + scene.box.height)
    headroom = max(0.05, 0.6 * max(w.depth, top - scene.box.height if scene.box else top))
    return min(flume_height, top + headroom)


def _spacing(scene: Scene, resolution: str) -> dict:
    r = scene.run
    if resolution in PRESETS:
        return dict(PRESETS[resolution])
    if resolution == "custom":
        base = dict(PRESETS["paper"])
        base.update({k: getattr(r, k) for k in ("dx", "dz", "dp") if getattr(r, k) is not None})
        return base
    raise SceneError("resolution", resolution, f"one of {sorted(PRESETS)} or explicit dx, dz, dp")


def plan(
    scene: Scene,
    solver: str = "rans",
    resolution: str | None = None,
    precision: str | None = None,
    t_end: float | None = None,
    **switches,
) -> Plan:
    """Static settings for running `scene` with `solver` (see the module docstring).

    switches: plan switches (`SWITCH_CHOICES`); they override the scene's `[physics]`."""
    switches = {**scene.physics.switches(), **switches}
    if scene.run.trajectory is not None:
        switches.setdefault("box_motion", "prescribed")
    if solver not in SOLVERS:
        raise SceneError("solver", solver, f"one of {', '.join(SOLVERS)}")
    resolution = resolution or scene.run.resolution
    precision = precision or scene.run.precision
    if precision not in ("float32", "float64"):
        raise SceneError("precision", precision, "'float32' or 'float64'")
    t_end = scene.run.t_end if t_end is None else t_end
    if not 0 < t_end <= T_END_MAX:  # also NaN and inf
        raise SceneError("t_end", t_end, f"(0, {T_END_MAX:g}] s")
    if t_end != scene.run.t_end:
        scene = scene.replace(run=dataclasses.replace(scene.run, t_end=t_end))
    sp = _spacing(scene, resolution)
    u_max = switches.pop("u_max", None)  # a sweep plans for its members' largest bound
    u_max = speed_bound(scene) if u_max is None else float(u_max)
    if not u_max > 0:
        raise SceneError("u_max", u_max, "> 0 m/s (the speed bound to plan for)")
    dt_scale = switches.pop("dt_scale", scene.run.dt_scale or 1.0)
    if not 0 < dt_scale <= DT_SCALE_MAX:
        raise SceneError("dt_scale", dt_scale, f"(0, {DT_SCALE_MAX}]: a multiple of the planned time step")
    buffer = switches.pop("outlet_buffer", OUTLET_BUFFER)
    if not buffer > 0:
        raise SceneError("outlet_buffer", buffer, "> 0 m beyond the last gauge")
    how = planning(solver)
    grid = how.discretise(scene, how.domain_length(scene, buffer), _domain_height(scene, scene.flume.height), sp, u_max)
    dt_max = grid.pop("dt_max") * dt_scale
    output_dt = 1.0 / scene.run.output_rate
    steps_per_output = max(1, math.ceil(output_dt / dt_max - 1e-9))
    dt = output_dt / steps_per_output
    n_outputs = max(1, math.ceil(t_end / output_dt - 1e-9))
    snaps = tuple(sorted({int(round(t / output_dt)) for t in scene.run.snapshot_times()}))
    fields = dict(
        solver=solver, resolution=resolution, precision=precision, **grid, dt=dt,
        n_steps=n_outputs * steps_per_output, steps_per_output=steps_per_output,
        n_outputs=n_outputs, snapshot_outputs=snaps, chunk_outputs=10,
        u_max=u_max, density_diffusion=0.0, dt_scale=float(dt_scale),
    )  # fmt: skip
    for key, value in switches.items():
        check_switch(key, value)
        fields[key] = value
    how.check_switches(fields)
    if fields.get("box_motion", BoxMotion.DYNAMIC) not in how.BOX_MOTIONS:
        raise SceneError("box_motion", fields["box_motion"], f"one of {', '.join(how.BOX_MOTIONS)} for the {solver} "
                         "solver")
    if not 0 <= fields["density_diffusion"] <= 1:
        raise SceneError("density_diffusion", fields["density_diffusion"], "[0, 1] (delta-SPH; 0.1 typical)")
    if not 1 <= fields["chunk_outputs"]:
        raise SceneError("chunk_outputs", fields["chunk_outputs"], ">= 1")
    return Plan(**fields)
