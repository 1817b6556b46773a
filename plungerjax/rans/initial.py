r"""Initial velocity of a solitary wave on the grid: the potential flow under its surface.

In the frame moving with the wave (celerity c) the flow is steady and irrotational, so
the stream function solves

$$ \nabla^2 \psi = 0, \quad \psi = 0 \text{ on the bottom}, \quad \psi = -c h
   \text{ on the surface } z = h + \eta(x), \quad \psi = -c z \text{ far away} $$

(the surface is a streamline carrying the far-field flux -c h). It is solved on the cell
corners with the multigrid CG of pressure.py, the surface placed between corners
(ghost-fluid), and differenced onto the faces: u = c + d psi/dz, w = -d psi/dx. A depth-
uniform u = c eta / (h + eta) instead loses about 8% of the crest in the first depths as
the wave adjusts (measured at A/h = 0.3).

On a face the surface crosses, the difference of psi is the flux through its wet part
alone, so it is divided by the wet length (the ghost-fluid distance to the surface), not
by the whole face: the face carries the water's velocity, which the VOF fluxes move the
water with. Divided by the whole face, the dry part counted as water at rest in the
wave's frame (u = c in the flume's), and the crest's surface faces started ~3x too fast:
the wave then breathed by 1-2% of A as it adjusted, its celerity was 3.4% high and its
shape 3.4% of A off on a 20 x 10 mm grid, and its amplitude error fell only first order
(orders 0.96, 0.96 over 20 x 10, 10 x 5, 5 x 2.5 mm at A/h = 0.3 over 5 depths). Now
0.08% and 1.1% there, and orders 1.18 and 1.38 (benchmarks/grid_validation.py). The
projection that follows (`RansSolver.with_initial_velocity`) makes the faces discretely
divergence-free again.
"""

from __future__ import annotations

import jax.numpy as jnp

from .pressure import Stencil, solve

THETA_MIN = 0.05


def solitary_velocity(eta_fn, c, depth, nx, nz, dx, dz, dtype, tol):
    """Face velocities (u (nx+1, nz), w (nx, nz+1)) of the steady potential flow."""
    xc = (jnp.arange(nx + 1) * dx).astype(dtype)
    zc = (jnp.arange(nz + 1) * dz).astype(dtype)
    surface = depth + eta_fn(xc)  # (nx+1,)
    Z = jnp.broadcast_to(zc[None, :], (nx + 1, nz + 1))
    water = (Z < surface[:, None]).at[:, 0].set(False).at[0].set(False).at[-1].set(False)
    wet = water.astype(dtype)
    psi_s = -c * depth
    psi_bc = jnp.where(Z >= surface[:, None], psi_s, -c * Z)  # Dirichlet values off the unknowns
    psi_bc = psi_bc.at[:, 0].set(0.0)
    # stencil on the corner grid: interior links between unknown corners
    bx = wet[1:] * wet[:-1]
    bz = wet[:, 1:] * wet[:, :-1]
    # links from an unknown corner to a known one: Dirichlet; across the surface at theta
    up_dry = jnp.zeros_like(wet).at[:, :-1].set(wet[:, :-1] * (1 - wet[:, 1:]))
    theta_up = jnp.clip((surface[:, None] - Z) / dz, THETA_MIN, 1.0)
    psi_up = jnp.where(Z + dz >= surface[:, None], psi_s, jnp.concatenate([psi_bc[:, 1:], psi_bc[:, -1:]], 1))
    d = up_dry / (theta_up * dz**2)
    rhs = up_dry * psi_up / (theta_up * dz**2)
    down_dry = jnp.zeros_like(wet).at[:, 1:].set(wet[:, 1:] * (1 - wet[:, :-1]))
    d = d + down_dry / dz**2
    rhs = rhs + down_dry * jnp.concatenate([psi_bc[:, :1], psi_bc[:, :-1]], 1) / dz**2
    left_dry = jnp.zeros_like(wet).at[1:].set(wet[1:] * (1 - wet[:-1]))
    right_dry = jnp.zeros_like(wet).at[:-1].set(wet[:-1] * (1 - wet[1:]))
    d = d + (left_dry + right_dry) / dx**2
    rhs = rhs + left_dry * jnp.concatenate([psi_bc[:1], psi_bc[:-1]], 0) / dx**2
    rhs = rhs + right_dry * jnp.concatenate([psi_bc[1:], psi_bc[-1:]], 0) / dx**2
    d = d + (1 - wet) / dx**2  # identity rows off the unknowns
    rhs = rhs + (1 - wet) * psi_bc / dx**2
    # pad with identity rows to multiples of 16 so that multigrid can coarsen
    px, pz = -(nx + 1) % 16, -(nz + 1) % 16
    pad = lambda a, v=0.0: jnp.pad(a, ((0, px), (0, pz)), constant_values=v)  # noqa: E731
    a = Stencil(bx=pad(bx), bz=pad(bz), d=pad(d, 1.0 / dx**2), dx=dx, dz=dz)
    psi, _ = solve(a, pad(rhs), tol=tol, maxiter=400)
    psi = psi[: nx + 1, : nz + 1]
    # u on the x-faces (nx+1, nz): the water's velocity. On a face the surface crosses, the
    # flux psi_s - psi_below passes through its wet part alone (theta dz, the ghost-fluid
    # distance above): dividing by the whole face's dz would count its dry part as moving
    # with the wave (u = c in the wave's frame of rest), a crest face ~3x too fast.
    u = c + (psi[:, 1:] - psi[:, :-1]) / (theta_up[:, :-1] * dz)  # (nx+1, nz)
    # w on the z-faces: likewise over the wet part of a face the surface crosses, the
    # surface linear between the corners (1 where it is above both)
    s_lo, s_hi = surface[:-1, None], surface[1:, None]
    wet_x = jnp.clip((jnp.maximum(s_lo, s_hi) - Z[:-1]) / jnp.maximum(jnp.abs(s_lo - s_hi), 1e-12), THETA_MIN, 1.0)
    w = -(psi[1:] - psi[:-1]) / (wet_x * dx)  # (nx, nz+1)
    return u, w
