r"""Initial velocity of a solitary wave on the grid: the potential flow under its surface.

In the frame moving with the wave (celerity c) the flow is steady and irrotational, so
the stream function solves

$$ \nabla^2 \psi = 0, \quad \psi = 0 \text{ on the bottom}, \quad \psi = -c h
   \text{ on the surface } z = h + \eta(x), \quad \psi = -c z \text{ far away} $$

(the surface is a streamline carrying the far-field flux -c h). It is solved on the cell
corners with the multigrid CG of pressure.py, the surface placed between corners
(ghost-fluid), and differenced onto the faces: u = c + d psi/dz, w = -d psi/dx, which is
discretely divergence-free. A depth-uniform u = c eta / (h + eta) instead loses about 8%
of the crest in the first depths as the wave adjusts (measured at A/h = 0.3).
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
    u = c + (psi[:, 1:] - psi[:, :-1]) / dz  # (nx+1, nz)
    w = -(psi[1:] - psi[:-1]) / dx  # (nx, nz+1)
    return u, w
