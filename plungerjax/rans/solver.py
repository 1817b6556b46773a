r"""The grid solver: one step of the RANS/VOF model on a MAC grid (Lin & Liu 1998).

Order of one step (each piece a named scope, so profiles show it):

1. `vof`: F advected by the current face velocities (PLIC, Weymouth-Yue split;
   the sweep order alternates every step), vof.py.
2. `momentum`: the predictor u* = u + dt [-(u.grad)u + div(nu grad u) + g] on faces
   that touch water, momentum.py.
3. `pressure`: -div grad phi = -div u* in the water (p = rho phi / dt = 0 at the
   interface, ghost fluid), multigrid-preconditioned CG warm-started from the last
   phi, pressure.py and freesurface.py.
4. `correction`: u = u* - grad phi; velocities extended into the air; wall faces set.

Continuity (Eq. 1) holds in every water cell to the CG tolerance; the VOF scheme then
conserves the water volume to that tolerance.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jax import lax

from ..errors import SceneError, SolverNotAvailable
from ..gauges import eta_at
from ..scene import G, NU_WATER, RHO_WATER
from ..solver import Observation
from . import freesurface as fs
from .momentum import advection, laplacian
from .pressure import solve
from .vof import advect, fractions_below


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


class RansSolver:
    name = "rans"

    def __init__(self, scene, plan):
        if scene.box is not None:
            raise SolverNotAvailable("the box on the grid (cut cells, implicit coupling) is issue #4; "
                                     "the grid solver runs scenes without a [box] for now")
        if plan.turbulence != "laminar":
            raise SolverNotAvailable("k-epsilon on the grid is not yet available: use turbulence='laminar'")
        if plan.outlet != "wall":
            raise SolverNotAvailable("the radiation outlet is not yet available: use outlet='wall' "
                                     "(a closed tank ending at the flume length)")
        self.scene, self.plan = scene, plan
        self.nx, self.nz, self.dx, self.dz = plan.nx, plan.nz, plan.dx, plan.dz
        self.tol = 1e-10 if plan.precision == "float64" else 1e-6
        dt = plan.dtype
        self.xc = ((jnp.arange(self.nx) + 0.5) * self.dx).astype(dt)
        self.x_edges = (jnp.arange(self.nx + 1) * self.dx).astype(dt)
        self.z_edges = (jnp.arange(self.nz + 1) * self.dz).astype(dt)
        self.gauges_x = jnp.asarray(scene.gauges.x, dt)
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
        k = jnp.sqrt(3 * sol.amplitude / (4 * params.depth**3))
        return fractions_below(lambda x: params.depth + sol.amplitude / jnp.cosh(k * (x - sol.crest_x)) ** 2,
                               self.x_edges, self.z_edges)

    def init(self, params) -> RansState:
        dt = self.plan.dtype
        F = self.initial_fraction(params).astype(dt)
        u = jnp.zeros((self.nx + 1, self.nz), dt)
        w = jnp.zeros((self.nx, self.nz + 1), dt)
        z = jnp.zeros((), dt)
        state = RansState(t=z, u=u, w=w, F=F, phi=jnp.zeros_like(F), parity=jnp.zeros((), jnp.int32),
                          cg_iterations=jnp.zeros((), jnp.int32), clipped=z, outflow=z)
        return self.with_initial_velocity(state, params)

    def with_initial_velocity(self, state, params):
        """A solitary wave's depth-uniform u = c eta / (h + eta), made divergence-free."""
        sol = self.scene.water.solitary
        if sol is None:
            return state
        h, A = params.depth, sol.amplitude
        c = jnp.sqrt(G * (h + A))
        k = jnp.sqrt(3 * A / (4 * h**3))
        xf = self.x_edges
        eta = A / jnp.cosh(k * (xf - sol.crest_x)) ** 2
        u = jnp.broadcast_to((c * eta / (h + eta))[:, None], state.u.shape).astype(state.u.dtype)
        u = u.at[0].set(0.0).at[-1].set(0.0)
        u, w, phi, its = self.project(u, state.w, state.F, state.phi)
        return eqx.tree_at(lambda s: (s.u, s.w, s.phi), state, (u, w, phi))

    # -- the step ------------------------------------------------------------------
    @staticmethod
    def walls(u, w):
        """Normal velocity 0 on the end wall, the far wall and the bottom."""
        return u.at[0].set(0.0).at[-1].set(0.0), w.at[:, 0].set(0.0)

    def project(self, u, w, F, phi0):
        u, w = self.walls(u, w)
        a = fs.poisson_stencil(F, self.dx, self.dz)
        liq = fs.water_mask(F)
        rhs = -liq * fs.divergence(u, w, self.dx, self.dz)
        phi, info = solve(a, rhs, x0=phi0, tol=self.tol, maxiter=200)
        gx, gz, kx, kz = fs.pressure_gradient(phi, F, self.dx, self.dz)
        u = fs.extend(u - gx, kx)
        w = fs.extend(w - gz, kz)
        u, w = self.walls(u, w)
        return u, w, phi, info.iterations.astype(jnp.int32)

    def step(self, s: RansState, params) -> RansState:
        dt, dx, dz = self.plan.dt, self.dx, self.dz
        with jax.named_scope("vof"):
            F, clipped = _advect(s, dt, dx, dz)
        with jax.named_scope("momentum"):
            adv_u, adv_w = advection(s.u, s.w, dx, dz)
            u = s.u + dt * (-adv_u + NU_WATER * laplacian(s.u, dx, dz))
            w = s.w + dt * (-adv_w + NU_WATER * laplacian(s.w, dx, dz) - G)
        with jax.named_scope("pressure"):
            u, w, phi, its = self.project(u, w, F, s.phi)
        return RansState(t=s.t + dt, u=u, w=w, F=F, phi=phi, parity=1 - s.parity, cg_iterations=its,
                         clipped=s.clipped + clipped * dx * dz, outflow=s.outflow)

    # -- what the driver reads -----------------------------------------------------
    def surface_height(self, F):
        return F.sum(axis=1) * self.dz

    def observe(self, s: RansState, params) -> Observation:
        eta = eta_at(self.xc, self.surface_height(s.F), self.gauges_x, self.scene.still_water_level)
        zero = jnp.zeros((), s.F.dtype)
        return Observation(
            eta=eta, z=zero, w=zero, forces=jnp.zeros(4, s.F.dtype),
            water_volume=jnp.sum(s.F) * self.dx * self.dz,
            diagnostics={"cg_iterations": s.cg_iterations, "cfl": self.cfl(s), "clipped_volume": s.clipped,
                         "outflow_volume": s.outflow, "max_speed": jnp.max(jnp.abs(s.u))},
        )  # fmt: skip

    def cfl(self, s: RansState):
        wet_x = jnp.zeros_like(s.u).at[1:].add(s.F).at[:-1].add(s.F) > 0
        wet_z = jnp.zeros_like(s.w).at[:, 1:].add(s.F).at[:, :-1].add(s.F) > 0
        cu = jnp.max(jnp.where(wet_x, jnp.abs(s.u), 0.0)) * self.plan.dt / self.dx
        cw = jnp.max(jnp.where(wet_z, jnp.abs(s.w), 0.0)) * self.plan.dt / self.dz
        return jnp.maximum(cu, cw)

    def guards(self, s: RansState, params) -> dict:
        return {"CFL (per VOF sweep)": (self.cfl(s), 0.5),
                "CG iterations": (s.cg_iterations.astype(s.F.dtype), 199.0)}

    def fields(self, s: RansState) -> dict:
        return {"F": s.F, "p": RHO_WATER * s.phi / self.plan.dt,
                "u": 0.5 * (s.u[1:] + s.u[:-1]), "w": 0.5 * (s.w[:, 1:] + s.w[:, :-1])}


def _advect(s: RansState, dt, dx, dz):
    """Split PLIC advection, sweep order alternating with the step parity."""
    return lax.cond(s.parity == 0,
                    lambda: advect(s.F, s.u, s.w, dt, dx, dz, x_first=True),
                    lambda: advect(s.F, s.u, s.w, dt, dx, dz, x_first=False))
