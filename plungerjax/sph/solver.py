r"""The particle solver: one step of weakly compressible SPH with the box (docs/physics.md, "SPH model").

One step is its `stages` in order (protocol.run_stages: each a named scope):

1. `neighbours`: when some water particle has moved half the skin since the last build
   (or the box has moved as far as the skin less the water's largest displacement), the
   water is sorted by cell (side 2h + skin) and the pair lists are rebuilt
   (neighbours.py): each water particle's water within 2h + skin, each boundary
   particle's water within its repellent range + skin (walls and box, kept apart,
   unsorted: they look their water up in the same cells). Between builds every pair
   within range is on the lists, so the sums over them are exact, and the water keeps
   the sorted order, so the gathers read nearly contiguous memory. The skin (SKIN h)
   trades list length against builds; measured at Case II, paper spacing, float32, 400
   steps from t = 0.25 s: skin 0.15 h: width 32 (longest list met 30), builds on 16.5%
   of the steps, 4.10 ms a step; 0.3 h (the default): width 40 (32), 9%, 4.21 ms; 0.5 h:
   56 (37), 5.5%, 5.60 ms. The default keeps a 25% margin on the width for the same
   cost. Over the three cases' 2 s runs (paper spacing) the longest list met was 33 and
   the lists were rebuilt every ~40-50 steps. Before the lists (pair sums over the ~120
   window candidates of each particle): 14.5 ms a step (float32), 26.5 ms (float64); now
   4.2 and 5.5 ms (benchmarks/sph_speed.py).
2. `pair_sums`: momentum and viscosity (water-water), the repellent forces (boundary-
   water) (forces.py); the fluid force on the box is the reaction summed over its
   particles.
3. `body`: dynamic equilibrium through body.py (friction, smooth stop), or the prescribed
   trajectory. The fluid force depends on positions only, so it is known before W' and
   the coupling is explicit: an acoustic time step resolves the added-mass response.
4. `integrate`: symplectic Euler, in both pairs (x, v) and (rho, v):
   $v^{n+1} = v^n + \Delta t\, a(x^n, \rho^n, v^n)$, $x^{n+1} = x^n + \Delta t\, v^{n+1}$,
   $\rho^{n+1} = \rho^n + \Delta t\, \dot\rho(x^n, v^{n+1})$ (a second, cheaper pass);
   box particles are moved rigidly to Z'. Why the second pass: with the density rate of
   the old velocities, the (rho, v) pair is forward Euler, which amplifies the shortest
   sound waves (wavelength 2 dp, omega dt = 0.74 at CFL 0.2) by 1 + (omega dt)^2 / 2 a
   step; measured: still water blew up within 0.03 s. Symplectic Euler is stable for
   omega dt < 2.

Scheme constants (the paper gives none, docs/physics.md, "Time integration and constants"):
h = 1.3 dp (sph/plan.py H_OVER_DP; the lattice sum of V W is 1.050 for the Johnson kernel there, whose cusp at r = 0 keeps it
above 1.01 below h = 2.2 dp at 3x the cost, and 1.0105 for Wendland C2; the sum enters
no equation of motion, the density comes from continuity; at 1.4 dp still water
settled worse: mean pressure 14% high, against 0.2% for the bottom load at 1.3 dp);
c0 = 10 u_max (Mach <= 0.1, plan); repellent range r0 = dp and strength D = u_max^2
(Monaghan's 5 g H is of the same order, and it holds a stagnation pressure rho u_max^2
within about 10% compression of r0); dt <= 0.2 h / (c0 + u_max) (acoustic CFL) and
dt <= 0.25 sqrt(h / g) (plan), with the force limit dt <= 0.25 sqrt(h / |a|_max) checked
at run time by a guard.
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..body import BodyModel, BodyState, body_init, body_step, prescribed_step, still_water_forces
from ..choices import BoxMotion
from ..errors import SceneError
from ..protocol import FluidForce, Guard, Observation, Stage, run_stages
from ..scene import RHO_WATER, G
from ..trajectory import Trajectory
from .forces import Constants, Rates, boundary_range, boundary_sums, continuity, pressure, water_sums
from .kernels import line_kernel
from .neighbours import CellGrid, pair_list, sort_order
from .particles import BOX, FLUID, WALL, Particles, initial_particles, tait_b

WINDOW_SAFETY = 1.6  # candidate window over the longest cell run of the initial water
WINDOW_MULTIPLE = 8
SKIN = 0.3  # pair-list skin over h: the lists hold pairs within their range + SKIN h
LIST_SAFETY = 1.5  # list width over the initial lattice's longest list (water)
BOUNDARY_LIST_SAFETY = 4.0  # the same for boundary particles: few and cheap, and a wall's 3-4 at rest
# can double where the box squeezes the water
STALE = 0.95  # rebuild a little before the skin is used up (round-off margin)
NEIGHBOUR_REACH = 1  # cells of 2h, 3 x 3 (neighbours.py: reach 2 measured no faster)
MACH_LIMIT = 0.3  # guard: the Tait model's compressibility error grows as Mach^2
DENSITY_LIMIT = 0.1  # guard: |rho / rho0 - 1|


class Layout(eqx.Module):
    """One member's initial particles at the solver's static counts (numpy, padded with
    inactive particles: mass 0, no neighbours, never moved). Water: x, z, rho, mass,
    active. Boundary (walls, then box): x, z, zrel (box: height above its bottom), the
    unit normal (nx, nz), active."""

    x: np.ndarray
    z: np.ndarray
    rho: np.ndarray
    mass: np.ndarray
    active: np.ndarray
    bx: np.ndarray
    bz: np.ndarray
    bzrel: np.ndarray
    bnx: np.ndarray
    bnz: np.ndarray
    bactive: np.ndarray


def layout(p: Particles, n_water: int, n_box: int) -> Layout:
    """`p` padded to n_water water and (its walls +) n_box box particles."""
    water, box, wall = p.kind == FLUID, p.kind == BOX, p.kind == WALL

    def pad(a, n, fill=0.0):
        return np.concatenate([a, np.full(n - len(a), fill, a.dtype)])

    def boundary(a, fill=0.0):
        return np.concatenate([a[wall], pad(a[box], n_box, fill)])

    on = lambda n, m: np.arange(m) < n
    return Layout(x=pad(p.x[water], n_water), z=pad(p.z[water], n_water), rho=pad(p.rho[water], n_water, RHO_WATER),
                  mass=pad(p.mass[water], n_water), active=on(int(water.sum()), n_water),
                  bx=boundary(p.x), bz=boundary(p.z), bzrel=boundary(p.zrel), bnx=boundary(p.nx), bnz=boundary(p.nz),
                  bactive=np.concatenate([np.ones(int(wall.sum()), bool), on(int(box.sum()), n_box)]))


def stack_layouts(layouts) -> Layout:
    return jax.tree_util.tree_map(lambda *a: np.stack(a), *layouts)


class SphState(eqx.Module):
    """t [s] = n dt (n: steps taken, so t carries no round-off drift).
    Water, sorted by cell (inactive padding last): x, z [m], u, w [m/s], rho [kg m^-3],
    mass [kg/m], pid (the initial index), active. Boundary (walls, then box; fixed
    order): bx, bz [m], bzrel, bnx, bnz, bactive (the member's layout). body; forces
    (fluid, friction, contact, normal) [N/m] of the last step; occupancy (longest
    neighbour run met so far); a_max (largest water acceleration so far [m/s^2]).
    Pair lists (neighbours.py), as of the last build: pairs (water, sorted order) and
    pairs_b (boundary); x_ref, z_ref, zbox_ref, where the water and the box were then;
    listed, the longest (water, boundary) lists met; builds, how many."""

    t: jax.Array
    n: jax.Array
    x: jax.Array
    z: jax.Array
    u: jax.Array
    w: jax.Array
    rho: jax.Array
    mass: jax.Array
    pid: jax.Array
    active: jax.Array
    bx: jax.Array
    bz: jax.Array
    bzrel: jax.Array
    bnx: jax.Array
    bnz: jax.Array
    bactive: jax.Array
    body: BodyState
    forces: jax.Array
    occupancy: jax.Array
    a_max: jax.Array
    pairs: jax.Array
    pairs_b: jax.Array
    x_ref: jax.Array
    z_ref: jax.Array
    zbox_ref: jax.Array
    listed: jax.Array
    builds: jax.Array


_WATER = ("x", "z", "u", "w", "rho", "mass", "pid", "active")


class SphWork(NamedTuple):
    """What one step's stages hand on: the state with fresh lists, its rates, the box."""

    s: SphState
    r: Rates
    body: BodyState | None = None
    forces: jax.Array | None = None


def _permute(s: SphState, order) -> SphState:
    return eqx.tree_at(lambda q: [getattr(q, n) for n in _WATER], s, [getattr(s, n)[order] for n in _WATER])


def longest_run(grid: CellGrid, x, z) -> int:
    """The longest run (2 reach + 1 cells of a column) of the particles at (x, z)
    (numpy; sizes the window)."""
    cx = np.clip(np.floor((x - grid.x0) / grid.size).astype(int), 0, grid.ncx - 1)
    cz = np.clip(np.floor((z - grid.z0) / grid.size).astype(int), 0, grid.ncz - 1)
    r = grid.reach
    counts = np.zeros((grid.ncx, grid.ncz + 2 * r), int)
    np.add.at(counts, (cx, cz + r), 1)
    runs = sum(counts[:, k:k + grid.ncz] for k in range(2 * r + 1))
    return int(runs.max())


@jax.custom_batching.custom_vmap
def any_member(flag):
    """`flag` itself; under vmap, one unbatched flag, true if any member's is. The list
    rebuild's lax.cond then stays a branch in a vmapped sweep (a batched predicate would
    turn it into a select that rebuilds every member's lists at every step). Rebuilding
    early is always exact; the flag is boolean, so no derivative passes through it."""
    return flag


@any_member.def_vmap
def _any_member_vmap(axis_size, in_batched, flag):
    return (jnp.any(flag) if in_batched[0] else flag), False


def _multiple(n: float, of: int = WINDOW_MULTIPLE) -> int:
    """n rounded up to a multiple of `of` (static widths)."""
    return of * max(1, int(np.ceil(n / of)))


class SphSolver:
    name = "sph"

    def __init__(self, scene, plan, trajectory: Trajectory | None = None, members=()):
        """members: the scenes of a sweep's members (same plan; default: `scene` alone).
        The particles of each distinct member scene are laid out once and padded to common
        counts (`Layout`); `member_inputs` holds each member's, and `init` takes one."""
        self.scene, self.plan = scene, plan
        dp, h = plan.dp, plan.h
        self.box = scene.box
        self.motion = plan.box_motion
        if self.box is not None and self.motion == BoxMotion.PRESCRIBED and trajectory is None:
            raise SceneError("trajectory", None, "a time,z table (CSV or results file) for box_motion = 'prescribed'")
        self.trajectory = trajectory
        distinct = list(dict.fromkeys(members or [scene]))  # scenes are frozen: equal geometry, one layout
        parts = [initial_particles(s, plan.length, plan.height, dp, plan.c0) for s in distinct]
        self.particles = parts[0]
        n_wall = {int(np.sum(q.kind == WALL)) for q in parts}
        if len(n_wall) != 1:
            raise SceneError("sweep members", sorted(n_wall), "one wall layout (one plan's domain)")
        n_box = max(int(np.sum(q.kind == BOX)) for q in parts)
        self.n_water = max(q.n_fluid for q in parts)
        self.layouts = stack_layouts([layout(q, self.n_water, n_box) for q in parts])
        which = np.array([distinct.index(m) for m in members], int)
        self.member_inputs = jax.tree_util.tree_map(lambda a: a[which], self.layouts) if len(members) else None
        self.n_boundary = n_wall.pop() + n_box
        self.k = Constants(h=h, c0=plan.c0, B=tait_b(plan.c0), D=plan.u_max**2, r0=dp, spacing=0.5 * dp,
                           kernel=plan.sph_kernel, delta=plan.density_diffusion)
        self.skin = SKIN * h
        self.radius = 2.0 * h + self.skin  # the water's lists
        self.radius_b = boundary_range(self.k) + self.skin  # the boundary particles' lists
        r = self.radius
        base = CellGrid.covering(-r, plan.length + r, -r, 2.0 * plan.height + r, r, 1, reach=NEIGHBOUR_REACH)
        run0 = max(longest_run(base, q.x[q.kind == FLUID], q.z[q.kind == FLUID]) for q in parts)
        self.grid = CellGrid(base.x0, base.z0, base.size, base.ncx, base.ncz, _multiple(WINDOW_SAFETY * run0),
                             base.reach)
        self.list_width, self.list_width_b = self._list_widths(parts)
        self.on_box = jnp.asarray(np.arange(self.n_boundary) >= self.n_boundary - n_box)
        self.gauges_x = np.asarray(scene.gauges.x)
        if self.box is not None:
            self.model = BodyModel(height=self.box.height, stop_length=plan.stop_length,
                                   friction_model=plan.friction_model, flume_width=scene.flume.width)

    def _list_widths(self, parts):
        """Static list widths: the longest list of the members' initial particles
        (water within `radius`, boundary within `radius_b`; a box in air has none, so the
        boundary's longest is a wall's), times its safety, in multiples of 8."""
        g = self.grid
        every = (2 * g.reach + 1) * g.width  # all candidates: no overflow while counting

        @jax.jit  # one program per member layout (op by op: ~90 small compiles, 6 s)
        def longest(x, z, xb, zb):
            o = sort_order(g, x, z)
            x, z = x[o], z[o]
            return pair_list(g, x, z, self.radius, every).count, pair_list(g, x, z, self.radius_b, every, xb, zb).count

        n_w = n_b = 1
        for q in parts:
            water = q.kind == FLUID
            c_w, c_b = longest(q.x[water], q.z[water], q.x[~water], q.z[~water])
            n_w, n_b = max(n_w, int(c_w)), max(n_b, int(c_b))
        return _multiple(LIST_SAFETY * n_w), _multiple(BOUNDARY_LIST_SAFETY * n_b)

    @property
    def n_particles(self) -> int:
        """Water and boundary particles (the padded counts in a sweep)."""
        return self.n_water + self.n_boundary

    def member_layout(self, i: int = 0) -> Layout:
        return jax.tree_util.tree_map(lambda a: a[i], self.layouts)

    # -- state ---------------------------------------------------------------------
    def init(self, params, member: Layout | None = None) -> SphState:
        """The state at t = 0 of the member laid out as `member` (a row of member_inputs;
        default: the first scene's)."""
        dt = self.plan.dtype
        lay = self.member_layout(0) if member is None else member
        z0 = params.depth + params.start if self.box is not None else jnp.asarray(0.0)
        body = body_init(z0, dt)
        if self.box is not None and self.motion == BoxMotion.PRESCRIBED:
            body = body_init(self.trajectory.at(jnp.zeros((), dt))[0], dt)
        f = lambda a: jnp.asarray(a, dt)
        n, zero = self.n_water, jnp.zeros(self.n_water, dt)
        s = SphState(t=jnp.zeros((), dt), n=jnp.zeros((), jnp.int32), x=f(lay.x), z=f(lay.z), u=zero, w=zero,
                     rho=f(lay.rho), mass=f(lay.mass), pid=jnp.arange(n, dtype=jnp.int32), active=jnp.asarray(lay.active),
                     bx=f(lay.bx), bz=self.boundary_z(body.z, f(lay.bz), f(lay.bzrel)), bzrel=f(lay.bzrel),
                     bnx=f(lay.bnx), bnz=f(lay.bnz), bactive=jnp.asarray(lay.bactive), body=body,
                     forces=jnp.zeros(4, dt), occupancy=jnp.zeros((), jnp.int32), a_max=jnp.zeros((), dt),
                     pairs=jnp.full((n, self.list_width), -1, jnp.int32),
                     pairs_b=jnp.full((self.n_boundary, self.list_width_b), -1, jnp.int32), x_ref=zero, z_ref=zero,
                     zbox_ref=body.z, listed=jnp.zeros(2, jnp.int32), builds=jnp.zeros((), jnp.int32))
        return self.rebuild(s)

    def boundary_z(self, Z, bz, bzrel):
        """Walls where they are, box particles rigidly at Z + zrel."""
        return jnp.where(self.on_box, Z + bzrel, bz)

    # -- one step ----------------------------------------------------------------------
    def rebuild(self, s: SphState) -> SphState:
        """The water sorted by cell and the pair lists built anew (neighbours.py)."""
        s = _permute(s, sort_order(self.grid, s.x, s.z, s.active))
        pw = pair_list(self.grid, s.x, s.z, self.radius, self.list_width, active=s.active)
        pb = pair_list(self.grid, s.x, s.z, self.radius_b, self.list_width_b, s.bx, s.bz, active=s.active,
                       q_active=s.bactive)
        return eqx.tree_at(
            lambda q: (q.pairs, q.pairs_b, q.x_ref, q.z_ref, q.zbox_ref, q.listed, q.occupancy, q.builds), s,
            (pw.index, pb.index, s.x, s.z, s.body.z, jnp.maximum(s.listed, jnp.stack([pw.count, pb.count])),
             jnp.maximum(s.occupancy, jnp.maximum(pw.occupancy, pb.occupancy)), s.builds + 1))

    def lists_stale(self, s: SphState):
        """Whether a pair within range may be missing from the lists: two water particles
        may have closed in by twice the largest displacement since the build, the box and
        a water particle by the box's displacement plus it."""
        d2 = jnp.where(s.active, (s.x - s.x_ref) ** 2 + (s.z - s.z_ref) ** 2, 0.0)
        moved = jnp.sqrt(jnp.max(d2))
        box = jnp.abs(s.body.z - s.zbox_ref)
        return (2.0 * moved >= STALE * self.skin) | (moved + box >= STALE * self.skin)

    def refresh(self, s: SphState) -> SphState:
        """The state with pair lists holding every pair within range (rebuilt if stale;
        in a vmapped sweep, every member's when any member's are: `any_member`)."""
        return jax.lax.cond(any_member(self.lists_stale(s)), self.rebuild, lambda q: q, s)

    def pair_sums(self, s: SphState, params) -> SphWork:
        """The rates of the step (fresh lists): the water's accelerations and the forces on
        the boundary particles."""
        ax, az = self.water_rates(s, params)
        wx, wz, fx, fz = self.boundary_rates(s)
        return SphWork(s=s, r=Rates(ax=ax + wx, az=az + wz, fx=fx, fz=fz))

    def water_rates(self, s: SphState, params):
        """The water particles' accelerations from each other (ax, az): pressure, artificial
        viscosity (forces.water_sums over the pair list)."""
        return water_sums(self.k, params.alpha, s.x, s.z, s.u, s.w, s.rho, s.mass, s.pairs)

    def boundary_rates(self, s: SphState):
        """(wx, wz, fx, fz): the water's accelerations from the wall and box particles and the
        forces on those (forces.boundary_sums); the box's particles move with the body's w."""
        bw = jnp.where(self.on_box, s.body.w, 0.0).astype(s.x.dtype)
        return boundary_sums(self.k, s.bx, s.bz, s.bnx, s.bnz, bw, s.x, s.z, s.u, s.w, s.mass, s.pairs_b)

    def density_rate(self, s: SphState, u, w):
        """d rho / dt of every water particle at velocities (u, w) (forces.continuity)."""
        return continuity(self.k, s.x, s.z, u, w, s.rho, s.mass, s.pairs)

    def box_force(self, s: SphState, r: Rates, params) -> FluidForce:
        fz = jnp.sum(jnp.where(self.on_box, r.fz, 0.0))
        fx = -jnp.sum(jnp.where(self.on_box, r.fx, 0.0))  # positive pressing the box toward the wall
        _, fx_hydro = still_water_forces(s.body.z, params.depth, params.length, self.model.height)
        zero = jnp.zeros_like(fz)
        return FluidForce(fz0=fz, fz1=zero, fx0=fx, fx1=zero, fx_hydro=fx_hydro)

    def move_body(self, s: SphState, r: Rates, params, t_new):
        if self.box is None:
            return s.body, s.forces
        force = self.box_force(s, r, params)
        if self.motion == BoxMotion.PRESCRIBED:  # the grid's rule too (body.prescribed_step)
            body, f = prescribed_step(s.body, force, params, self.model, self.trajectory, self.plan.dt, t_new)
        else:
            body, f = body_step(s.body, force, params, self.model, self.plan.dt, t_new)
        return body, jnp.stack([f.fluid, f.friction, f.contact, f.normal]).astype(s.forces.dtype)

    # -- one step: its stages (module docstring) -------------------------------------
    @property
    def stages(self) -> tuple[Stage, ...]:
        return (Stage("neighbours", lambda s, params: self.refresh(s)), Stage("pair_sums", self.pair_sums),
                Stage("body", self.body), Stage("integrate", self.integrate))

    def step(self, s: SphState, params) -> SphState:
        return run_stages(self.stages, s, params)

    def t_new(self, s: SphState):
        return ((s.n + 1) * self.plan.dt).astype(s.t.dtype)

    def body(self, wk: SphWork, params) -> SphWork:
        body, forces = self.move_body(wk.s, wk.r, params, self.t_new(wk.s))
        return wk._replace(body=body, forces=forces)

    def integrate(self, wk: SphWork, params) -> SphState:
        """Symplectic Euler (module docstring, step 4); the box particles moved rigidly."""
        s, r, dt = wk.s, wk.r, self.plan.dt
        u = s.u + dt * r.ax
        w = jnp.where(s.active, s.w + dt * (r.az - G), 0.0)  # padding: no pairs, no gravity
        drho = self.density_rate(s, u, w)  # at the new velocities
        a = jnp.max(jnp.where(s.active, jnp.sqrt(r.ax * r.ax + (r.az - G) ** 2), 0.0))
        return eqx.tree_at(lambda q: (q.t, q.n, q.x, q.z, q.u, q.w, q.rho, q.bz, q.body, q.forces, q.a_max), s,
                           (self.t_new(s), s.n + 1, s.x + dt * u, s.z + dt * w, u, w, s.rho + dt * drho,
                            self.boundary_z(wk.body.z, s.bz, s.bzrel), wk.body, wk.forces,
                            jnp.maximum(s.a_max, a)))

    # -- what the driver reads -----------------------------------------------------
    def surface_height(self, s: SphState, x_at):
        """Water depth at positions x_at [m]: the column integral of particle volume,
        sum_a (m_a / rho_a) w(x - x_a), w the 1D Wendland kernel (kernels.py)."""
        x_at = jnp.asarray(x_at, s.x.dtype)
        return jnp.sum((s.mass / s.rho)[None, :] * line_kernel(x_at[:, None] - s.x[None, :], self.plan.h), axis=1)

    def observe(self, s: SphState, params) -> Observation:
        return Observation(
            eta=self.surface_height(s, self.gauges_x) - self.still_level(params), z=s.body.z, w=s.body.w, forces=s.forces,
            water_volume=jnp.sum(s.mass / s.rho),
            diagnostics={"max_speed": self.max_speed(s), "density_error": self.density_error(s),
                         "neighbour_run": s.occupancy.astype(s.x.dtype), "neighbour_list": s.listed[0].astype(s.x.dtype),
                "neighbour_builds": s.builds.astype(s.x.dtype), "t_stop": s.body.t_stop},
        )  # fmt: skip

    def still_level(self, params):
        """The level the gauges read eta from, the grid's rule (io.py): this member's
        still-water level; a dam break's, the flume bottom (`Scene.still_water_level`)."""
        return params.depth if self.scene.water.column is None else self.scene.still_water_level

    def max_speed(self, s):
        return jnp.sqrt(jnp.max(s.u * s.u + s.w * s.w))

    def density_error(self, s):
        return jnp.max(jnp.abs(s.rho / RHO_WATER - 1.0))

    def escaped(self, s: SphState):
        """Water particles beyond the wall-particle lines (through a wall)."""
        off = 0.5 * self.plan.dp
        out = (s.x < -off) | (s.x > self.plan.length + off) | (s.z < -off)
        return jnp.sum(out & s.active).astype(s.x.dtype)

    def inside_box(self, s: SphState, length=None):
        """Water particles inside the box's particle envelope (the box was penetrated);
        length: the member's box length (default the scene's)."""
        if self.box is None:
            return jnp.zeros((), s.x.dtype)
        length = self.box.length if length is None else length
        d = 0.5 * self.plan.dp
        zb = s.body.z
        inside = (s.x < length - d) & (s.z > zb + d) & (s.z < zb + self.box.height - d)
        return jnp.sum(inside & s.active).astype(s.x.dtype)

    def guards(self, s: SphState, params) -> dict:
        dt_force = 0.25 * jnp.sqrt(self.plan.h / jnp.maximum(s.a_max, 1e-12))
        g = {
            f"neighbour run (longest {2 * self.grid.reach + 1}-cell run, cells of {self.grid.size:.4g} m)":
                Guard(s.occupancy.astype(s.x.dtype), float(self.grid.width)),
            f"neighbour list (water within 2h + skin = {self.radius:.4g} m)":
                Guard(s.listed[0].astype(s.x.dtype), float(self.list_width)),
            f"boundary neighbour list (water within {self.radius_b:.4g} m)":
                Guard(s.listed[1].astype(s.x.dtype), float(self.list_width_b)),
            "water particles through a wall": Guard(self.escaped(s), 0.0),
            "Mach number max|v| / c0": Guard(self.max_speed(s) / self.plan.c0, MACH_LIMIT, step_limited=True),
            "density deviation max|rho/rho0 - 1|": Guard(self.density_error(s), DENSITY_LIMIT, step_limited=True),
            "time step over its force limit dt / (0.25 sqrt(h/|a|max))":
                Guard(self.plan.dt / dt_force, 1.0, step_limited=True),
        }  # fmt: skip
        if self.box is not None:
            g["water particles inside the box"] = Guard(self.inside_box(s, params.length), 0.0)
            g["box penetration below the bottom [m]"] = Guard(-s.body.z, 0.5 * self.plan.stop_length)
        return g

    def fields(self, s: SphState) -> dict:
        """Water particles in their initial order: x, z, u, w [m, m/s], p [Pa] (the
        active ones: a member's padding is left out)."""
        order = np.asarray(jnp.argsort(s.pid))
        order = order[np.asarray(s.active)[order]]
        pick = lambda a: np.asarray(a)[order]
        return {"x": pick(s.x), "z": pick(s.z), "u": pick(s.u), "w": pick(s.w), "p": pick(pressure(s.rho, self.k.B))}
