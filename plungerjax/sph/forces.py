r"""The pair sums of one step over the sorted candidates (docs/physics.md, "SPH model"), in three passes:
water-water momentum, boundary-water repellent forces (from the boundary side: few
particles), and water-water continuity with the new velocities.

Water-water pairs are summed by gathers only (every pair is visited from both ends, so
no scatter-add, forward or backward). Boundary-water pairs are visited once, from the
boundary particle: the reaction sums there, the push on the water is scattered (its
transpose, in reverse mode, is a gather). Evaluating the repellent law from the water
side instead cost 3.7 ms of a 4.7 ms pass at 1,800 particles: every water particle
carried boundary candidates it almost never has.

- water-water, r < 2h:
  continuity (Eq. 13) $\dot\rho_a = \sum_b m_b\, v_{ab}\cdot\nabla_a W_{ab}$;
  momentum (Eqs. 14-15, symmetric form) $\dot v_a = -\sum_b m_b (P_a/\rho_a^2 +
  P_b/\rho_b^2 + \Pi_{ab}) \nabla_a W_{ab}$; Monaghan's viscosity (Eq. 16)
  $\Pi_{ab} = (-\alpha \bar c_{ab} \mu_{ab} + \beta \mu_{ab}^2)/\bar\rho_{ab}$ when
  $v_{ab}\cdot r_{ab} < 0$, $\mu_{ab} = h\, v_{ab}\cdot r_{ab} / (r_{ab}^2 + \eta^2)$,
  $\eta^2 = 0.01 h^2$; optionally delta-SPH density diffusion (Molteni & Colagrossi 2009,
  with the hydrostatic part of the density difference removed, Fourtakas et al. 2019).
- water-boundary (Monaghan 1994's repellent law, applied along the wall normal as in
  Monaghan & Kos 1999): with y the distance of water particle a from boundary particle
  b along b's wall normal n_b and t the distance along the wall,
  $f_{ab} = D\,[(r_0/y)^{12} - (r_0/y)^4]/y \; P(t)\, n_b$ for y < r0, t < s, with
  $P(t) = \cos^2(\pi t / 2 s)$, s the boundary spacing. The P's of a straight wall sum
  to 1, so the force depends on y only: free slip. The plain central law (force along
  r_ab) makes the wall corrugated, since at rest (y ~ r0) only one or two boundary
  particles are in range: measured, the dam-break water at the wall drained too slowly
  (residual height error 0.14 for n^2 = 2 with it). The reaction on boundary particle b
  is $-m_a f_{ab}$; summed over the box particles it is the fluid force on the box (box
  particles carry no pressure, so this is the whole pressure force). A normal dashpot
  $-c\,(1 - y/r_0)\,P(t)\,(v_{ab}\cdot n_b)\, n_b$, $c = \sqrt{8 D}/r_0$ (the contact's own
  frequency), makes the contact inelastic in the normal direction only (still free
  slip): without it, water trapped in the one-particle gap under the held box rattled
  between the floor and the box at 0.8 m/s and blew up Case II at t = 0.82 s (paper
  spacing). The box's two
  convex corners carry particles with the central law (force along r_ab): with normal
  forces only, water slipped past the corner between the two faces' ranges and met a
  face from behind (measured: Case II blew up at t = 0.49 s, coarse).

Reverse mode: each pass is rematerialised (`recomputed_in_reverse`, jax.checkpoint): its
backward recomputes the pair geometry from the particle arrays instead of keeping the
pair-sized intermediates of every step (~50 of them: 21.5 MiB a step at Case II coarse,
84 MiB at the paper spacing, float64). Measured there on 10 steps from t = 0.1 s, 2
cores: gradient 133 -> 38 ms (coarse, forward 9-14 ms), 569 -> 180 ms (paper); the
residuals saved per step 21.5 -> 0.40 MiB and 83.6 -> 1.6 MiB; forward unchanged. Writing
and reading back those residuals, not the arithmetic, was the gradient's cost.

The Tait EOS (gamma = 7): $P = B[(\rho/\rho_0)^\gamma - 1]$, $c = c_0 (\rho/\rho_0)^{(\gamma-1)/2}$.
"""

from __future__ import annotations

import functools
import math

import equinox as eqx
import jax
import jax.numpy as jnp

from ..scene import RHO_WATER, G
from .kernels import kernel
from .particles import GAMMA

recomputed_in_reverse = functools.partial(jax.checkpoint, static_argnums=(0,))  # (module docstring)

ETA2 = 0.01  # eta^2 / h^2 in mu_ab (Eq. 16)
BETA = 0.0  # the paper's beta


class Constants(eqx.Module):
    """Static scheme constants: smoothing length h, sound speed c0 [m/s], Tait B [Pa],
    repellent strength D [m^2/s^2] and range r0 [m], boundary spacing [m], kernel name, delta-SPH coefficient."""

    h: float = eqx.field(static=True)
    c0: float = eqx.field(static=True)
    B: float = eqx.field(static=True)
    D: float = eqx.field(static=True)
    r0: float = eqx.field(static=True)
    spacing: float = eqx.field(static=True, default=0.0)
    kernel: str = eqx.field(static=True, default="johnson")
    delta: float = eqx.field(static=True, default=0.0)


class Rates(eqx.Module):
    """Water acceleration without gravity (sorted water order) [m s^-2], and the force
    of the water on each boundary particle [N m^-1]."""

    ax: jax.Array
    az: jax.Array
    fx: jax.Array
    fz: jax.Array


def pressure(rho, B, rho0=RHO_WATER):
    """Tait EOS [Pa]."""
    return B * ((rho / rho0) ** GAMMA - 1.0)


def sound_speed(rho, c0, rho0=RHO_WATER):
    return c0 * (rho / rho0) ** (0.5 * (GAMMA - 1.0))


WALL_DAMPING = 1.0  # dashpot of the repellent contact, in units of sqrt(8 D) / r0
Y_MIN = 0.2  # the repellent law is evaluated at y >= Y_MIN r0 (behind that: escaped, a guard)


def repellent(y, r0, D):
    """Monaghan (1994)'s law D [(r0/y)^12 - (r0/y)^4] / y [m s^-2], 0 beyond r0."""
    q = r0 / jnp.maximum(y, Y_MIN * r0)
    q4 = q**4
    return jnp.where(y < r0, D * (q4 * q4 * q4 - q4) * q / r0, 0.0)


def along_wall(t2, spacing):
    """Tangential weight cos^2(pi t / 2s) for t < s (0 beyond): a partition of unity
    along a line of particles spaced s, so the summed force does not depend on where
    along the wall the water particle is (free slip, no corrugation)."""
    t = jnp.sqrt(jnp.maximum(t2, 1e-30))  # safe at t = 0 (the weight is flat there)
    return jnp.where(t < spacing, 0.5 * (1.0 + jnp.cos(jnp.pi * t / spacing)), 0.0)


def _contact(k: Constants, dx, dz, nx, nz, mask):
    """Direction (ex, ez) of a boundary contact, normal distance y and tangential weight
    P(t) for water at offset (dx, dz) from a boundary particle with normal (nx, nz)
    (a corner particle, normal 0: along the offset, weight 1)."""
    corner = (nx == 0.0) & (nz == 0.0)
    r = jnp.sqrt(jnp.where(mask, dx * dx + dz * dz, 1.0))
    ex, ez = jnp.where(corner, dx / r, nx), jnp.where(corner, dz / r, nz)
    y = jnp.where(corner, r, dx * nx + dz * nz)
    tx, tz = dx - y * ex, dz - y * ez
    return ex, ez, y, jnp.where(corner, 1.0, along_wall(tx * tx + tz * tz, k.spacing))


def wall_force(k: Constants, dx, dz, nx, nz, wall):
    """The repellent acceleration (f_x, f_z) of water at offset (dx, dz) from a boundary
    particle with normal (nx, nz) (module docstring); a corner particle (normal 0) pushes
    along the offset (the central law), so that water cannot slip between two faces."""
    ex, ez, y, weight = _contact(k, dx, dz, nx, nz, wall)
    f = jnp.where(wall & (y > -k.r0), repellent(y, k.r0, k.D) * weight, 0.0)
    return f * ex, f * ez


def _geometry(k: Constants, x, z, xq, zq, index, support):
    """Pair offsets (query minus candidate), safe r^2 and the in-range mask.

    Two particles at one point (r = 0 in the working precision) are not a pair: the
    direction r_ab / r of every pair term is undefined there (0/0), and by symmetry the
    pair exerts no net force. Negative pressure (Tait, rho < rho0) makes pairs attract
    and can merge two particles: seen once, Case III at the paper spacing in float32,
    where two water particles on the box's top coincided at t = 0.645 s and the run
    stopped with NaN."""
    j = jnp.maximum(index, 0)
    dx, dz = xq[:, None] - x[j], zq[:, None] - z[j]
    r2 = dx * dx + dz * dz
    near = (index >= 0) & (r2 < support * support) & (r2 > 0)
    return j, dx, dz, jnp.where(near, r2, 1.0), near  # r^2 = 1 where unused: no 0/0


def _grad_factor(k: Constants, r2s, near):
    r = jnp.sqrt(r2s)
    _, dwdr = kernel(k.kernel)(r, k.h)
    return jnp.where(near, dwdr / r, 0.0)  # grad_a W_ab = gw r_ab


@recomputed_in_reverse
def water_sums(k: Constants, alpha, x, z, u, w, rho, mass, index):
    """Momentum of water from water (Eq. 15 with Eq. 16): (a_x, a_z) without gravity."""
    j, dx, dz, r2s, near = _geometry(k, x, z, x, z, index, 2.0 * k.h)
    gw = _grad_factor(k, r2s, near)
    pr = pressure(rho, k.B) / (rho * rho)  # P / rho^2, once per particle
    c = sound_speed(rho, k.c0)
    vr = (u[:, None] - u[j]) * dx + (w[:, None] - w[j]) * dz
    mu = k.h * vr / (r2s + ETA2 * k.h * k.h)  # Eq. 16
    visc = jnp.where(vr < 0.0, (-alpha * 0.5 * (c[:, None] + c[j]) * mu + BETA * mu * mu)
                     / (0.5 * (rho[:, None] + rho[j])), 0.0)
    coef = -mass[j] * (pr[:, None] + pr[j] + visc) * gw  # Eq. 15
    return jnp.sum(coef * dx, axis=1), jnp.sum(coef * dz, axis=1)


@recomputed_in_reverse
def continuity(k: Constants, x, z, u, w, rho, mass, index):
    """Density rate (Eq. 13), plus delta-SPH diffusion when k.delta > 0 [kg m^-3 s^-1]."""
    j, dx, dz, r2s, near = _geometry(k, x, z, x, z, index, 2.0 * k.h)
    gw = _grad_factor(k, r2s, near)
    m_b = mass[j]
    vr = (u[:, None] - u[j]) * dx + (w[:, None] - w[j]) * dz
    drho = m_b * vr * gw  # Eq. 13
    if k.delta:
        rho_a, rho_b = rho[:, None], rho[j]
        hydro = -RHO_WATER * G * dz / (k.c0 * k.c0)  # rho^H_a - rho^H_b, linearised Tait
        psi = 2.0 * ((rho_a - rho_b) - hydro) * r2s / (r2s + ETA2 * k.h * k.h)
        drho = drho + k.delta * k.h * k.c0 * psi * gw * m_b / rho_b
    return jnp.sum(drho, axis=1)


def wall_damping(k: Constants, dx, dz, du, dw, nx, nz, near):
    """Normal dashpot of the repellent contact (module docstring): acceleration
    -c (1 - y/r0) P(t) (v_ab . n) n of water at offset (dx, dz), relative velocity
    (du, dw) from a boundary particle with normal (nx, nz) (0 for corners: along r)."""
    ex, ez, y, weight = _contact(k, dx, dz, nx, nz, near)
    c = WALL_DAMPING * math.sqrt(8.0 * k.D) / k.r0  # the contact's own frequency
    f = jnp.where(near & (y < k.r0), -c * jnp.clip(1.0 - y / k.r0, 0.0, 1.0) * weight * (du * ex + dw * ez), 0.0)
    return f * ex, f * ez


def boundary_range(k: Constants) -> float:
    """The farthest a boundary particle's repellent force reaches [m]: r0 along its
    normal, one spacing along the wall (P(t) = 0 beyond)."""
    return math.sqrt(k.r0 * k.r0 + k.spacing * k.spacing)


@recomputed_in_reverse
def boundary_sums(k: Constants, bx, bz, bnx, bnz, bw, x, z, u, w, mass, index):
    """Repellent forces between boundary particles (bx, bz, normals, vertical velocity bw)
    and the water (sorted x, z, u, w; `index`: each boundary particle's water
    candidates): the water's acceleration (a_x, a_z) [m s^-2] and the force on each
    boundary particle (f_x, f_z) [N m^-1]."""
    j, dx, dz, r2s, near = _geometry(k, x, z, bx, bz, index, boundary_range(k))
    nx, nz = bnx[:, None], bnz[:, None]
    fx, fz = wall_force(k, -dx, -dz, nx, nz, near)  # on water j, per unit mass
    gx, gz = wall_damping(k, -dx, -dz, u[j], w[j] - bw[:, None], nx, nz, near)
    fx, fz = fx + gx, fz + gz
    m = mass[j]
    n = x.shape[0]
    ax = jnp.zeros(n, x.dtype).at[j].add(jnp.where(near, fx, 0.0))
    az = jnp.zeros(n, x.dtype).at[j].add(jnp.where(near, fz, 0.0))
    return ax, az, -jnp.sum(m * fx, axis=1), -jnp.sum(m * fz, axis=1)
