r"""The grid solver: one step of the RANS/VOF model on a MAC grid (Lin & Liu 1998).

One step is its `stages` in order (protocol.run_stages: each a named scope, so profiles
and benchmarks/grid_speed.py show it):

1. `geometry`: the box at this member's size, its cut cells (V, Ax, Az) at Z, box.py.
2. `turbulence`: k and eps advanced, viscous and Reynolds stresses, turbulence.py.
3. `connectivity`: the pressure cells (water, and air the water has closed off) of the
   step's predicted geometry: the flood fill of freesurface.py.
4. `momentum`: the predictor u* = u + dt [-(u.grad)u + div(sigma) + g], momentum.py;
   the outlet face from the radiation condition.
5. `pressure`: -div(A grad phi) = -div(A u*) - dV/dt in the water (p = rho phi / dt = 0
   at the interface, ghost fluid), multigrid-preconditioned CG warm-started, pressure.py
   and freesurface.py. With the box, implicit coupling (docs/design.md, choice 2): the box's
   mean velocity over the step, W' (staggered, body.py), sets dV/dt, so phi = phi0 + W' phi1 (two
   solves), the force on the box is affine in W', and body.py solves for W'; a third,
   warm-started solve then uses the exact open-volume change of the step (box.py), so
   the water volume is conserved exactly even when the box bottom crosses a face. Then the
   correction u = u* - grad phi; velocities extended into the air; box faces set.
6. `vof`: F advected by the new velocities (PLIC, Weymouth-Yue split, order alternating
   every step) from the open volumes before the step to those after it, vof.py.

Continuity (Eq. 1) holds in every water cell to the CG tolerance; the VOF scheme then
conserves the water volume to that tolerance.
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp

from ..body import BodyModel, BodyState, body_init, body_step, prescribed_step, still_water_forces
from ..choices import Air, Bottom, BoxMotion, Outlet, Turbulence
from ..errors import SceneError
from ..gauges import eta_at
from ..protocol import FluidForce, Guard, Observation, Stage, run_stages
from ..scene import NU_WATER, RHO_WATER, G
from ..waves import solitary_celerity, solitary_surface
from . import freesurface as fs
from . import turbulence as turb
from .box import BoxGrid
from .initial import solitary_velocity
from .momentum import advection, bed_drag
from .plan import box_on_faces
from .pressure import build_hierarchy, solve
from .turbulence import Coefficients
from .vof import advect, fractions_below, merge_slivers, smoothstep


class RansState(eqx.Module):
    """t [s]; u (nx+1, nz), w (nx, nz+1) face velocities [m/s]; F (nx, nz) water
    fraction; phi (nx, nz) kinematic pressure p dt / rho [m^2/s]; parity (sweep order);
    cg_iterations (last solve); clipped: volume fraction clipped by VOF [m^2];
    outflow: water volume that left through the outlet [m^2]."""

    t: jax.Array
    u: jax.Array
    w: jax.Array
    F: jax.Array
    phi: jax.Array
    parity: jax.Array
    cg_iterations: jax.Array
    clipped: jax.Array
    outflow: jax.Array
    k: jax.Array
    eps: jax.Array
    body: BodyState
    forces: jax.Array  # the last step's (fluid, friction, contact, normal) [N/m]
    phi1: jax.Array  # the pressure response to the box velocity (warm start)


K0 = 1e-5  # [m^2 s^-2] seed turbulence: u' ~ 3 mm/s
EPS0 = 1e-4  # [m^2 s^-3]: time scale k/eps = 0.1 s, nu_t = 0.09 nu at the start


class StepWork(NamedTuple):
    """What one step's stages hand on (a pytree: a stage jits alone): the state at the
    step's start and the geometry, then each stage's results (None until computed)."""

    s: RansState
    geometry: tuple
    k: jax.Array | None = None
    eps: jax.Array | None = None
    fx: jax.Array | None = None
    fz: jax.Array | None = None
    predicted: tuple | None = None
    u: jax.Array | None = None
    w: jax.Array | None = None
    phi: jax.Array | None = None
    phi1: jax.Array | None = None
    its: jax.Array | None = None
    body: BodyState | None = None
    forces: jax.Array | None = None
    V_new: jax.Array | None = None


class RansSolver:
    name = "rans"

    member_inputs = None  # a member's state at t = 0 needs only its parameters

    def __init__(self, scene, plan, trajectory=None, members=()):
        """trajectory (trajectory.Trajectory): the box's motion when plan.box_motion is
        "prescribed" (the box then follows it; the fluid force is still computed).
        members: a sweep's member scenes, each box front on a cell face (rans/plan.py)."""
        for i, m in enumerate(members):
            if m.box is not None:
                box_on_faces(m.box.length, plan.dx, field=f"sweep member {i}: length")
        self.turbulent = plan.turbulence == Turbulence.K_EPSILON
        self.coefficients = Coefficients()
        self.scene, self.plan = scene, plan
        self.nx, self.nz, self.dx, self.dz = plan.nx, plan.nz, plan.dx, plan.dz
        self.tol = 1e-10 if plan.precision == "float64" else 1e-6
        dt = plan.dtype
        self.xc = ((jnp.arange(self.nx) + 0.5) * self.dx).astype(dt)
        self.x_edges = (jnp.arange(self.nx + 1) * self.dx).astype(dt)
        self.z_edges = (jnp.arange(self.nz + 1) * self.dz).astype(dt)
        self.gauges_x = jnp.asarray(scene.gauges.x, dt)
        self.box = None
        if scene.box is not None:
            b = scene.box
            self.box = BoxGrid(b.length, b.height, self.nx, self.nz, self.dx, self.dz, dt)
            self.body_model = BodyModel(height=b.height, stop_length=plan.stop_length,
                                        friction_model=plan.friction_model, flume_width=scene.flume.width)
        self.prescribed = scene.box is not None and plan.box_motion == BoxMotion.PRESCRIBED
        if self.prescribed and trajectory is None:
            raise SceneError("trajectory", None, "a time,z table (CSV or results file) for box_motion = 'prescribed'")
        self.trajectory = trajectory
        if max(scene.gauges.x) >= float(self.xc[-1]):
            raise SceneError("gauges.x", max(scene.gauges.x), f"< {float(self.xc[-1]):.4g} m (last cell centre)")

    # -- initial state -------------------------------------------------------------
    def initial_fraction(self, params):
        w = self.scene.water
        if w.column is not None:
            col = w.column
            return fractions_below(lambda x: jnp.where(x < col.width, col.height, 0.0),
                                   self.x_edges, self.z_edges)
        sol = w.solitary
        if sol is None:
            return fractions_below(lambda x: params.depth + 0.0 * x, self.x_edges, self.z_edges)
        eta, _ = self.solitary_profile(params)
        return fractions_below(lambda x: params.depth + eta(x), self.x_edges, self.z_edges)

    def solitary_profile(self, params):
        """(eta(x) [m], celerity [m/s]) of the scene's solitary wave: Grimshaw's third
        order (waves.py). validation.exact_solitary_start replaces it with the exact
        Euler wave for the convergence studies."""
        sol = self.scene.water.solitary
        return (lambda x: solitary_surface(x, sol.amplitude, params.depth, sol.crest_x),
                solitary_celerity(sol.amplitude, params.depth))

    def init(self, params, member=None) -> RansState:
        dt = self.plan.dtype
        if self.box is not None:
            Z0 = self.trajectory.at(jnp.zeros(()))[0] if self.prescribed else params.depth + params.start
            F = self.box_at(params).water_at_rest(Z0, params.depth).astype(dt)
        else:
            Z0 = jnp.asarray(-1.0)
            F = self.initial_fraction(params).astype(dt)
        u = jnp.zeros((self.nx + 1, self.nz), dt)
        w = jnp.zeros((self.nx, self.nz + 1), dt)
        z = jnp.zeros((), dt)
        state = RansState(t=z, u=u, w=w, F=F, phi=jnp.zeros_like(F), parity=jnp.zeros((), jnp.int32),
                          cg_iterations=jnp.zeros((), jnp.int32), clipped=z, outflow=z,
                          k=jnp.full_like(F, K0), eps=jnp.full_like(F, EPS0), body=body_init(Z0, dt),
                          forces=jnp.zeros(4, dt), phi1=jnp.zeros_like(F))
        return self.with_initial_velocity(state, params)

    def box_at(self, params) -> BoxGrid:
        """The box's footprint at this member's length (params.length: a sweep over box
        length shares the grid)."""
        return self.box.with_length(params.length)

    def geometry(self, Z, box: BoxGrid | None = None):
        """(V, Ax, Az) at box bottom Z, or (None, None, None) without a box."""
        if box is None:
            return None, None, None
        return (box.open_volume(Z), *box.open_faces(Z))

    def with_initial_velocity(self, state, params):
        """A solitary wave starts with the potential flow under its surface (initial.py)."""
        sol = self.scene.water.solitary
        if sol is None:
            return state
        eta, c = self.solitary_profile(params)
        u, w = solitary_velocity(eta, c, params.depth, self.nx, self.nz, self.dx, self.dz, state.F.dtype, self.tol)
        u, w, phi, its = self.project(u, w, state.F, state.phi)
        return eqx.tree_at(lambda s: (s.u, s.w, s.phi), state, (u, w, phi))

    # -- the step ------------------------------------------------------------------
    def walls(self, u, w, Ax=None, Az=None, W=0.0):
        """Normal velocity 0 on the end wall, the bottom and (closed tank) the far wall;
        faces closed by the box move with it (u = 0, w = W).

        With the outlet open, the outlet face velocity is whatever `radiate` set."""
        u = u.at[0].set(0.0)
        if self.plan.outlet == Outlet.WALL:
            u = u.at[-1].set(0.0)
        w = w.at[:, 0].set(0.0)
        if Ax is not None:
            u = jnp.where(Ax > 0, u, 0.0)
            w = jnp.where(Az > 0, w, W)
        return u, w

    def radiate(self, s: RansState, params):
        r"""Outlet face velocity from the Sommerfeld condition $u_t + C u_x = 0$ (upwind),
        with the local long-wave celerity $C = \sqrt{g (h + \eta_b)}$ at the outlet
        (docs/physics.md, "The radiation outlet": a fixed sqrt(g h) is 12% slow at A/h = 0.3)."""
        eta_b = self.surface_height(s.F)[-1] - params.depth
        c = jnp.sqrt(G * jnp.maximum(params.depth + eta_b, 1e-6))
        nu = c * self.plan.dt / self.dx
        u_b = s.u[-1] - nu * (s.u[-1] - s.u[-2])
        return s.u.at[-1].set(jnp.where(s.F[-1] > 0, u_b, 0.0))

    def project(self, u, w, F, phi0, geometry=(None, None, None), source=None, W=0.0, liq=None):
        """u - grad phi with div(A u) = source in the water; (u, w, phi, iterations).

        source: the rate the box takes open volume, -dV/dt (nx, nz) [1/s], or None.
        liq: the pressure cells where the caller has them (else found here)."""
        V, Ax, Az = geometry
        u, w = self.walls(u, w, Ax, Az, W)
        liq = self.pressure_cells(F, geometry) if liq is None else liq
        a = fs.poisson_stencil(F, self.dx, self.dz, V=V, Ax=Ax, Az=Az, liq=liq)
        rhs = self.rhs(u, w, liq, geometry, source)
        phi, info = solve(a, rhs, x0=phi0, tol=self.tol, maxiter=200)
        return (*self.correct(u, w, F, phi, geometry, W, liq), phi, info.iterations.astype(jnp.int32))

    def pressure_cells(self, F, geometry):
        """Water and enclosed air (freesurface.py): the cells with a pressure unknown.
        With the plan's air "vented", water alone: enclosed air is held at p = 0."""
        V, Ax, Az = geometry
        if self.plan.air == Air.VENTED:
            return fs.water_mask(F, V)
        return fs.pressure_cells(F, V, Ax, Az, outlet_open=self.plan.outlet == Outlet.RADIATION)

    def gravity_share(self, F, V, cells):
        """Gravity's share per z-face: none in enclosed air (freesurface.weight_on_z_faces).
        cells: the pressure cells (water and enclosed air)."""
        return fs.weight_on_z_faces(fs.relative(F, V), cells - fs.water_mask(F, V))

    def rhs(self, u, w, liq, geometry, source=None):
        """-div(A u*) + source in the pressure cells (Eq. 1 with the box's swept volume)."""
        V, Ax, Az = geometry
        div = fs.divergence(u, w, self.dx, self.dz, Ax, Az)
        if source is not None:
            div = div - source
        return -liq * div

    def correct(self, u, w, F, phi, geometry, W=0.0, liq=None):
        V, Ax, Az = geometry
        gx, gz, kx, kz = fs.pressure_gradient(phi, F, self.dx, self.dz, V=V, Ax=Ax, Az=Az, liq=liq)
        u = fs.extend(u - gx, kx)
        w = fs.extend(w - gz, kz)
        return self.walls(u, w, Ax, Az, W)

    def closing_faces(self, F, V, V_new, Ax, Az, under):
        """Close the z-face under an air cell the box's bottom is closing in this step (the
        air gap under a box that reaches the water), so the water under it is pushed aside,
        not up into a cell that will have no room for it. Returns (V, Ax, Az). under: the
        rows below the box's mid-height (BoxGrid.under_middle): an air cell a rising top
        closes from below keeps the face under it open, the face the top sweeps, through
        which the sliver over the top empties (closed, its water had only the sliver's own
        side faces, and a film on a rising top was driven out through them at 44 m/s)."""
        air = fs.water_mask(F, V) < 0.5
        enclosed = fs.pressure_cells(F, V, Ax, Az, outlet_open=self.plan.outlet == Outlet.RADIATION)  # either air mode
        vented = air & (enclosed < 0.5)  # not air trapped under the box
        closing = vented & (V_new < V - 1e-9) & under
        Az = Az.at[:, :-1].multiply(jnp.where(closing, 0.0, 1.0))
        return V, Ax, Az

    def predicted_cells(self, s: RansState, params, start_geometry):
        """The step's first geometry and its pressure cells: the box's start (V, Ax, Az)
        with the faces it closes by the predicted bottom Z + dt (W - kick g dt) shut."""
        if self.box is None:
            return start_geometry, self.pressure_cells(s.F, start_geometry)
        box, Z_end = self.box_at(params), self.predicted_bottom(s)
        V, Ax0, Az0 = start_geometry
        geometry = self.closing_faces(s.F, V, box.open_volume(Z_end), Ax0, box.faces_over_step(Az0, s.body.z, Z_end),
                                      box.under_middle(s.body.z))
        return geometry, self.pressure_cells(s.F, geometry)

    def predicted_bottom(self, s: RansState):
        """Z + dt (W - kick g dt): where the step's volume source goes (refined in the
        coupled projection)."""
        dt = self.plan.dt
        return s.body.z + dt * (s.body.w - s.body.kick * G * dt)

    def coupled_projection(self, s: RansState, u, w, params, start_geometry, predicted):
        """Pressure and box velocity together (module docstring, step 3).

        start_geometry: (V, Ax, Az) of the box at the start of the step; predicted: the
        geometry and pressure cells of `predicted_cells`."""
        dt, box = self.plan.dt, self.box_at(params)
        V, Ax0, Az0 = start_geometry
        force, phi0, phi1, its01 = self.fluid_force(s, u, w, params, start_geometry, predicted)
        body, f = self.move_body(s, force, params)
        # exact open-volume change of the step, through the faces open over it; a cell the
        # rising bottom opens gives its share to the open cell below (BoxGrid.faces_for_flux)
        Z, Z_new = s.body.z, body.z
        V_new = box.open_volume(Z_new)
        source = box.below_closed(-(V_new - V) / dt, box.volume_rate(Z, Z_new), V)
        geometry = self.closing_faces(s.F, V, V_new, Ax0, box.faces_over_step(Az0, Z, Z_new), box.under_middle(Z))
        phi_guess = phi0 + body.w * phi1
        u, w, phi, i2 = self.project(u, w, s.F, phi_guess, geometry, source, W=body.w)
        forces = jnp.stack([f.fluid, f.friction, f.contact, f.normal]).astype(s.forces.dtype)
        flux_geometry = self.closing_faces(s.F, V, V_new, Ax0, box.faces_for_flux(Az0, Z, Z_new),
                                           box.under_middle(Z))
        return u, w, phi, phi1, its01 + i2, body, forces, flux_geometry

    def fluid_force(self, s: RansState, u, w, params, start_geometry, predicted):
        """The fluid force on the box, affine in its new velocity W' (body.FluidForce), from
        two solves that share the operator: phi = phi0 + W' phi1, the source -rate W'
        (module docstring, step 3). F_z is the virtual work of p on the box's swept volume
        plus the hydrostatic pressure between the cell centres and the faces
        (BoxGrid.hydrostatic_offset). Returns (force, phi0, phi1, CG iterations)."""
        dt, box = self.plan.dt, self.box_at(params)
        Z, W = s.body.z, s.body.w
        V = start_geometry[0]
        geometry, water = predicted
        _, Ax, Az = geometry
        u, w = self.walls(u, w, Ax, Az, W)
        a = fs.poisson_stencil(s.F, self.dx, self.dz, V=V, Ax=Ax, Az=Az, liq=water)
        rate = box.volume_rate(Z, self.predicted_bottom(s))  # dV/dZ; the source is -rate W' (Z' = Z + dt W')
        r0 = self.rhs(u, w, water, geometry)  # A phi = -div(A u*) + source
        read = box.read_below_closed(rate, V)  # an opening bottom cell's share on the open one below
        r1 = -water * read
        hierarchy = build_hierarchy(a)  # both solves share the operator: one preconditioner
        phi0, i0 = solve(a, r0, x0=s.phi, tol=self.tol, maxiter=200, hierarchy=hierarchy)
        phi1, i1 = solve(a, r1, x0=s.phi1, tol=self.tol, maxiter=200, hierarchy=hierarchy)
        to_p = RHO_WATER / dt
        fz0, fx0 = box.forces(to_p * phi0, Z, read)
        fz0 = fz0 + box.hydrostatic_offset(Z, read, self.hydrostatic_gradient(s.F, V, water, read))
        fz1, fx1 = box.forces(to_p * phi1, Z, read)
        _, fx_hydro = still_water_forces(Z, params.depth, box.L, box.H)
        force = FluidForce(fz0=fz0, fz1=fz1, fx0=fx0, fx1=fx1, fx_hydro=fx_hydro)
        return force, phi0, phi1, (i0.iterations + i1.iterations).astype(jnp.int32)

    def hydrostatic_gradient(self, F, V, cells, rate):
        """-dp/dz of still water [Pa/m] in the cells the box faces cross (BoxGrid.
        hydrostatic_offset): rho g times gravity's share of the z-face between the cell and
        the water it sits on (below a bottom row, above a top row), in pressure cells only
        (air holds p = 0: a dry face feels nothing)."""
        share = self.gravity_share(F, V, cells)  # (nx, nz + 1)
        return RHO_WATER * G * cells * jnp.where(rate > 0, share[:, :-1], share[:, 1:])

    def move_body(self, s: RansState, force: FluidForce, params):
        """(new body state, forces) of the step: the body equation, or the prescribed
        trajectory (body.prescribed_step: its mean velocity over the step is the box
        velocity the projection sees, so the swept volume is exact)."""
        dt, t_new = self.plan.dt, s.t + self.plan.dt
        if not self.prescribed:
            return body_step(s.body, force, params, self.body_model, dt, t_new)
        return prescribed_step(s.body, force, params, self.body_model, self.trajectory, dt, t_new)

    def added_mass(self, s: RansState, params):
        """The box's added mass per unit width [kg/m] in the state s: the pressure impulse
        P = rho phi of a unit downward box velocity (the volume source of the projection,
        water at rest), integrated by `BoxGrid.forces`. A box touching deep still water
        has rho pi L^2 / 4, half the flat plate's rho pi L^2 / 2 (its mirror image in the
        end wall is the other half)."""
        box = self.box_at(params)
        geometry = self.geometry(s.body.z, box)
        V, Ax, Az = geometry
        liq = self.pressure_cells(s.F, geometry)
        a = fs.poisson_stencil(s.F, self.dx, self.dz, V=V, Ax=Ax, Az=Az, liq=liq)
        rate = box.volume_rate(s.body.z, s.body.z)
        phi, _ = solve(a, liq * rate, tol=self.tol, maxiter=400)  # W = -1: source = rate
        return box.forces(RHO_WATER * phi, s.body.z, rate)[0]

    # -- one step: its stages (module docstring) -------------------------------------
    @property
    def stages(self) -> tuple[Stage, ...]:
        return (Stage("geometry", self.start_geometry), Stage("turbulence", self.turbulence),
                Stage("connectivity", self.connectivity), Stage("momentum", self.momentum),
                Stage("pressure", self.pressure), Stage("vof", self.vof))

    def step(self, s: RansState, params) -> RansState:
        return run_stages(self.stages, s, params)

    def start_geometry(self, s: RansState, params) -> StepWork:
        """The step's work record: the cut cells of the box (at this member's size) at Z."""
        return StepWork(s=s, geometry=self.geometry(s.body.z, None if self.box is None else self.box_at(params)))

    def turbulence(self, wk: StepWork, params) -> StepWork:
        k, eps, fx, fz = self.stresses(wk.s)
        return wk._replace(k=k, eps=eps, fx=fx, fz=fz)

    def connectivity(self, wk: StepWork, params) -> StepWork:
        return wk._replace(predicted=self.predicted_cells(wk.s, params, wk.geometry))

    def momentum(self, wk: StepWork, params) -> StepWork:
        u, w = self.predictor(wk.s, params, wk.geometry, wk.predicted, wk.fx, wk.fz)
        return wk._replace(u=u, w=w)

    def pressure(self, wk: StepWork, params) -> StepWork:
        """The projection; with a box, coupled to the box's motion (module docstring, step 3)."""
        s = wk.s
        if self.box is None:
            u, w, phi, its = self.project(wk.u, wk.w, s.F, s.phi, liq=wk.predicted[1])
            return wk._replace(u=u, w=w, phi=phi, phi1=s.phi1, its=its, body=s.body, forces=s.forces)
        u, w, phi, phi1, its, body, forces, geometry = self.coupled_projection(s, wk.u, wk.w, params, wk.geometry,
                                                                                wk.predicted)
        return wk._replace(u=u, w=w, phi=phi, phi1=phi1, its=its, body=body, forces=forces, geometry=geometry,
                           V_new=self.box_at(params).open_volume(body.z))

    def vof(self, wk: StepWork, params) -> RansState:
        """The fraction advected with the step's final velocities; the new state."""
        s, dx, dz = wk.s, self.dx, self.dz
        box = None if self.box is None else self.box_at(params)
        F, clipped, out = self.advect_fraction(s, wk.u, wk.w, wk.geometry, wk.V_new, box)
        return RansState(t=s.t + self.plan.dt, u=wk.u, w=wk.w, F=F, phi=wk.phi, parity=1 - s.parity,
                         cg_iterations=wk.its, clipped=s.clipped + clipped * dx * dz,
                         outflow=s.outflow + out * dx * dz, k=wk.k, eps=wk.eps, body=wk.body, forces=wk.forces,
                         phi1=wk.phi1)

    def advect_fraction(self, s: RansState, u, w, geometry, V_new, box):
        """(F, clipped, outflow) one step on: the VOF advection with the step's final
        velocities (vof.py), the slivers beside the box merged (rans/box.py)."""
        F, clipped, out = _advect(s.F, u, w, s.parity, self.plan.dt, self.dx, self.dz, geometry, V_new)
        if box is not None:
            F = merge_slivers(F, V_new, self.submerged_beside(F, box))
        return F, clipped, out

    def predictor(self, s: RansState, params, geometry, predicted, fx, fz):
        """u* = u + dt [-(u.grad)u + div(sigma) + g] (momentum.py) with the outlet face from
        the radiation condition; fx, fz: the stress divergence of `stresses`."""
        dt, dx, dz = self.plan.dt, self.dx, self.dz
        u0, w0 = self.walls(s.u, s.w, geometry[1], geometry[2], s.body.w)
        adv_u, adv_w = advection(u0, w0, dx, dz)
        u = u0 + dt * (-adv_u + fx)
        w = w0 + dt * (-adv_w + fz - G * self.gravity_share(s.F, geometry[0], predicted[1]))
        if self.plan.bottom == Bottom.SMOOTH_WALL:
            u = u.at[:, 0].set(u[:, 0] / (1.0 + dt * bed_drag(u[:, 0], s.F[:, 0], dz, NU_WATER)))
        if self.plan.outlet == Outlet.RADIATION:
            u = u.at[-1].set(self.radiate(s, params)[-1])
        return u, w

    def force_at_rest(self, s: RansState, params):
        """The vertical fluid force [N/m] the next step would apply to the box held at
        W' = 0 (its fz0: what the step itself computes, the predictor and the first
        solve), e.g. the buoyancy in still water, rho g L (h - Z) (tests, issue #33)."""
        geometry = self.geometry(s.body.z, self.box_at(params))
        predicted = self.predicted_cells(s, params, geometry)
        _, _, fx, fz = self.stresses(s)
        u, w = self.predictor(s, params, geometry, predicted, fx, fz)
        return self.fluid_force(s, u, w, params, geometry, predicted)[0].fz0

    def submerged_beside(self, F, box: BoxGrid):
        """Per row, how far the water cell beside the box front is full: 0 at F <= 1/2,
        1 at F = 1, C^1 between (the weight of `vof.merge_slivers`)."""
        beside = jnp.take(F, box.front, axis=0)  # the front column is open: F is relative there
        return smoothstep(2.0 * beside - 1.0)[None, :]

    def stresses(self, s: RansState):
        """(k, eps) advanced one step and the face forces div(sigma) of the viscous and
        Reynolds stresses (turbulence.stresses; laminar: the viscous alone)."""
        return turb.stresses(s.k, s.eps, s.u, s.w, s.F, NU_WATER, self.plan.dt, self.dx, self.dz,
                             self.coefficients if self.turbulent else None)

    # -- what the driver reads -----------------------------------------------------
    def surface_height(self, F):
        return F.sum(axis=1) * self.dz

    def observe(self, s: RansState, params) -> Observation:
        level = self.scene.still_water_level if self.scene.water.column is not None else params.depth
        eta = eta_at(self.xc, self.surface_height(s.F), self.gauges_x, level)  # above this member's SWL
        return Observation(
            eta=eta, z=s.body.z, w=s.body.w, forces=s.forces,
            water_volume=jnp.sum(s.F) * self.dx * self.dz,
            diagnostics={"cg_iterations": s.cg_iterations, "cfl": self.cfl(s), "clipped_volume": s.clipped,
                         "outflow_volume": s.outflow, "max_speed": jnp.max(jnp.abs(s.u)),
                         "t_stop": s.body.t_stop, "enclosed_air": self.enclosed_air(s, params)},
        )  # fmt: skip

    def enclosed_air(self, s: RansState, params):
        """Air the water has closed off from the atmosphere [m^2 per metre of width]: the open
        volume of the air cells not connected to the top (freesurface.vented), kept or vented."""
        V, Ax, Az = self.geometry(s.body.z, None if self.box is None else self.box_at(params))
        water = fs.water_mask(s.F, V)
        enclosed = fs.pressure_cells(s.F, V, Ax, Az, outlet_open=self.plan.outlet == Outlet.RADIATION) - water
        room = 1.0 if V is None else V
        return jnp.sum(enclosed * jnp.maximum(room - s.F, 0.0)) * self.dx * self.dz

    def cfl(self, s: RansState):
        wet_x = jnp.zeros_like(s.u).at[1:].add(s.F).at[:-1].add(s.F) > 0
        wet_z = jnp.zeros_like(s.w).at[:, 1:].add(s.F).at[:, :-1].add(s.F) > 0
        cu = jnp.max(jnp.where(wet_x, jnp.abs(s.u), 0.0)) * self.plan.dt / self.dx
        cw = jnp.max(jnp.where(wet_z, jnp.abs(s.w), 0.0)) * self.plan.dt / self.dz
        return jnp.maximum(cu, cw)

    def guards(self, s: RansState, params) -> dict:
        g = {"CFL (per VOF sweep)": Guard(self.cfl(s), 0.5, step_limited=True),
             "CG iterations": Guard(s.cg_iterations.astype(s.F.dtype), 3 * 199.0)}
        if self.box is not None:
            g["box penetration below the bottom [m]"] = Guard(-s.body.z, 0.5 * self.plan.stop_length)
        return g

    def fields(self, s: RansState) -> dict:
        return {"F": s.F, "p": RHO_WATER * s.phi / self.plan.dt, "k": s.k, "eps": s.eps,
                "u": 0.5 * (s.u[1:] + s.u[:-1]), "w": 0.5 * (s.w[:, 1:] + s.w[:, :-1])}


def _advect(F, u, w, parity, dt, dx, dz, geometry, V_new):
    """Split PLIC advection, sweep order alternating with the step parity."""
    V, Ax, Az = geometry
    return advect(F, u, w, dt, dx, dz, x_first=parity == 0, V=V, V_new=V_new, Ax=Ax, Az=Az)
