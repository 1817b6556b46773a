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
from . import turbulence as turb
from .momentum import advection
from .turbulence import Coefficients
from .pressure import solve
from .initial import solitary_velocity
from .vof import advect, fractions_below
from ..waves import solitary_celerity, solitary_surface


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


K0 = 1e-8  # [m^2 s^-2] seed turbulence: u' = 1e-4 m/s
EPS0 = 0.09 * K0**2 / (0.1 * NU_WATER)  # nu_t = 0.1 nu at the start


class RansSolver:
    name = "rans"

    def __init__(self, scene, plan):
        if scene.box is not None:
            raise SolverNotAvailable("the box on the grid (cut cells, implicit coupling) is not yet available (issue #4); "
                                     "the grid solver runs scenes without a [box] for now")
        self.turbulent = plan.turbulence == "k-epsilon"
        self.coefficients = Coefficients()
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
        return fractions_below(lambda x: params.depth + solitary_surface(x, sol.amplitude, params.depth, sol.crest_x),
                               self.x_edges, self.z_edges)

    def init(self, params) -> RansState:
        dt = self.plan.dtype
        F = self.initial_fraction(params).astype(dt)
        u = jnp.zeros((self.nx + 1, self.nz), dt)
        w = jnp.zeros((self.nx, self.nz + 1), dt)
        z = jnp.zeros((), dt)
        state = RansState(t=z, u=u, w=w, F=F, phi=jnp.zeros_like(F), parity=jnp.zeros((), jnp.int32),
                          cg_iterations=jnp.zeros((), jnp.int32), clipped=z, outflow=z,
                          k=jnp.full_like(F, K0), eps=jnp.full_like(F, EPS0))
        return self.with_initial_velocity(state, params)

    def with_initial_velocity(self, state, params):
        """A solitary wave starts with the potential flow under its surface (initial.py)."""
        sol = self.scene.water.solitary
        if sol is None:
            return state
        h, A = params.depth, sol.amplitude
        c = solitary_celerity(A, h)
        u, w = solitary_velocity(lambda x: solitary_surface(x, A, h, sol.crest_x), c, h,
                                 self.nx, self.nz, self.dx, self.dz, state.F.dtype, self.tol)
        u, w, phi, its = self.project(u, w, state.F, state.phi)
        return eqx.tree_at(lambda s: (s.u, s.w, s.phi), state, (u, w, phi))

    # -- the step ------------------------------------------------------------------
    def walls(self, u, w):
        """Normal velocity 0 on the end wall, the bottom and (closed tank) the far wall.

        With the outlet open, the outlet face velocity is whatever `radiate` set."""
        u = u.at[0].set(0.0)
        if self.plan.outlet == "wall":
            u = u.at[-1].set(0.0)
        return u, w.at[:, 0].set(0.0)

    def radiate(self, s: RansState, params):
        r"""Outlet face velocity from the Sommerfeld condition $u_t + C u_x = 0$ (upwind),
        with the local long-wave celerity $C = \sqrt{g (h + \eta_b)}$ at the outlet
        (PHYSICS.md: a fixed sqrt(g h) is 12% slow at A/h = 0.3)."""
        eta_b = self.surface_height(s.F)[-1] - params.depth
        c = jnp.sqrt(G * jnp.maximum(params.depth + eta_b, 1e-6))
        nu = c * self.plan.dt / self.dx
        u_b = s.u[-1] - nu * (s.u[-1] - s.u[-2])
        return s.u.at[-1].set(jnp.where(s.F[-1] > 0, u_b, 0.0))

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
            F, clipped, out = _advect(s, dt, dx, dz)
        with jax.named_scope("turbulence"):
            k, eps, fx, fz = self.stresses(s)
        with jax.named_scope("momentum"):
            adv_u, adv_w = advection(s.u, s.w, dx, dz)
            u = s.u + dt * (-adv_u + fx)
            w = s.w + dt * (-adv_w + fz - G)
            if self.plan.outlet == "radiation":
                u = u.at[-1].set(self.radiate(s, params)[-1])
        with jax.named_scope("pressure"):
            u, w, phi, its = self.project(u, w, F, s.phi)
        return RansState(t=s.t + dt, u=u, w=w, F=F, phi=phi, parity=1 - s.parity, cg_iterations=its,
                         clipped=s.clipped + clipped * dx * dz, outflow=s.outflow + out * dx * dz, k=k, eps=eps)

    def stresses(self, s: RansState):
        """(k, eps) advanced one step and the face forces div(sigma) of the viscous and
        Reynolds stresses, sigma = 2 nu S - <u_i'u_j'>' (turbulence.py)."""
        dx, dz = self.dx, self.dz
        G = turb.velocity_gradient(s.u, s.w, dx, dz)
        dudx, _, _, dwdz = G
        shear_c = turb.corner_shear(s.u, s.w, dx, dz)
        if not self.turbulent:
            return s.k, s.eps, *turb.stress_divergence(2 * NU_WATER * dudx, 2 * NU_WATER * dwdz,
                                                        NU_WATER * shear_c, dx, dz)
        c = self.coefficients
        r_xx, r_zz, r_xz, nu_t = turb.reynolds_stress(s.k, s.eps, G, c, nu_t_cap=turb.NU_T_MAX_OVER_NU * NU_WATER)
        nu_t = nu_t * jnp.clip(s.F, 0.0, 1.0)
        k, eps = turb.transport(s.k, s.eps, s.u, s.w, s.F, G, (r_xx, r_zz, r_xz), nu_t, NU_WATER,
                                self.plan.dt, dx, dz, c)
        lin_xz = nu_t * (G[1] + G[2])  # linear part of r_xz, taken at the corners instead
        s_xz_c = (NU_WATER + turb.to_corners(nu_t)) * shear_c - turb.to_corners(r_xz + lin_xz)
        fx, fz = turb.stress_divergence(2 * NU_WATER * dudx - r_xx, 2 * NU_WATER * dwdz - r_zz, s_xz_c, dx, dz)
        return k, eps, fx, fz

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
        return {"F": s.F, "p": RHO_WATER * s.phi / self.plan.dt, "k": s.k, "eps": s.eps,
                "u": 0.5 * (s.u[1:] + s.u[:-1]), "w": 0.5 * (s.w[:, 1:] + s.w[:, :-1])}


def _advect(s: RansState, dt, dx, dz):
    """Split PLIC advection, sweep order alternating with the step parity."""
    return lax.cond(s.parity == 0,
                    lambda: advect(s.F, s.u, s.w, dt, dx, dz, x_first=True),
                    lambda: advect(s.F, s.u, s.w, dt, dx, dz, x_first=False))
