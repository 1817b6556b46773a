r"""Volume of fluid: PLIC reconstruction and conservative split advection.

F in [0, 1] is the water fraction of each cell. Each time step advects F with the face
velocities in two one-dimensional sweeps (order alternating between steps), each with
the conservative operator split of Weymouth & Yue (2010, J. Comput. Phys. 229):

$$ F^{*} = F - \frac{\Phi_{i+1/2} - \Phi_{i-1/2}}{\Delta x} + c_i\,\frac{\Delta t\,(u_{i+1/2} - u_{i-1/2})}{\Delta x},
   \qquad c_i = [F^n_i > 1/2] $$

where Phi is the water volume (per face length) fluxed through a face in one step,
computed geometrically from the piecewise-linear interface (PLIC) of the donor cell:
the line n . x = alpha with the Youngs normal n = -grad F, alpha fixed by the cell's F
(Scardovelli & Zaleski 2000, the analytic 2D volume-alpha relations). The dilation term
with c fixed over the step makes the scheme exactly conservative when div u = 0 in the
water cells, and bounded for sweep CFL <= 1/2. Values pushed outside [0, 1] by round-off
are clipped, and the clipped volume is reported apart.
"""

from __future__ import annotations

import jax.numpy as jnp

M_EPS = 1e-12  # normals with a zero component: keep the formulas regular


def _area(m1, m2, alpha):
    """Area of {m1 x + m2 z <= alpha} in the unit square; m1, m2 >= 0, any alpha."""
    s = m1 + m2
    m1, m2, alpha = m1 / s, m2 / s, alpha / s
    m = jnp.maximum(jnp.minimum(m1, m2), M_EPS)
    M = jnp.maximum(m1, m2)
    a = jnp.clip(alpha, 0.0, 1.0)
    lo = a * a / (2 * m * M)
    mid = (2 * a - m) / (2 * M)
    hi = 1 - (1 - a) ** 2 / (2 * m * M)
    v = jnp.where(a <= m, lo, jnp.where(a <= M, mid, hi))
    return jnp.clip(v, 0.0, 1.0)


def _alpha(m1, m2, v):
    """alpha with area(m1, m2, alpha) = v; m1 + m2 = 1, m1, m2 >= 0."""
    m = jnp.maximum(jnp.minimum(m1, m2), M_EPS)
    M = jnp.maximum(m1, m2)
    v1 = m / (2 * M)
    v = jnp.clip(v, 0.0, 1.0)
    lo = jnp.sqrt(2 * m * M * v)
    mid = v * M + m / 2
    hi = 1 - jnp.sqrt(2 * m * M * jnp.maximum(1 - v, 0.0))
    return jnp.where(v <= v1, lo, jnp.where(v <= 1 - v1, mid, hi))


def youngs_normal(F, dx, dz):
    """Outward (water -> air) interface normal components in cell units (m1, m2 signed).

    Youngs' scheme: corner gradients of F from 2x2 averages, averaged to the centre;
    returned scaled by the cell size (n_x dx, n_z dz), the form the PLIC formulas need.
    """
    Fp = jnp.pad(F, 1, mode="edge")
    gx = (Fp[1:, :] - Fp[:-1, :]) / dx  # (nx+1, nz+2)
    gx = 0.5 * (gx[:, 1:] + gx[:, :-1])  # at corners (nx+1, nz+1)
    gz = (Fp[:, 1:] - Fp[:, :-1]) / dz
    gz = 0.5 * (gz[1:, :] + gz[:-1, :])
    cx = 0.25 * (gx[1:, 1:] + gx[1:, :-1] + gx[:-1, 1:] + gx[:-1, :-1])
    cz = 0.25 * (gz[1:, 1:] + gz[1:, :-1] + gz[:-1, 1:] + gz[:-1, :-1])
    return -cx * dx, -cz * dz


def _plic(F, dx, dz):
    """(|m1|, |m2|, alpha, flip_x, flip_z) of each cell's interface in unit coordinates."""
    n1, n2 = youngs_normal(F, dx, dz)
    a1, a2 = jnp.abs(n1), jnp.abs(n2)
    flat = (a1 + a2) < 1e-14
    a2 = jnp.where(flat, 1.0, a2)  # no gradient: treat as a horizontal interface
    s = a1 + a2
    m1, m2 = a1 / s, a2 / s
    return m1, m2, _alpha(m1, m2, F), n1 < 0, (n2 < 0) & ~flat


def _water_in_slab(m1, m2, alpha, flip, lo, hi):
    """Water fraction (of the whole cell) in the slab lo <= x <= hi of the unit cell.

    The water is {m1 x' + m2 z' <= alpha} in coordinates reflected where `flip`.
    """
    lo, hi = jnp.where(flip, 1 - hi, lo), jnp.where(flip, 1 - lo, hi)

    def below(s):  # water area in [0, s] x [0, 1]
        s_safe = jnp.maximum(s, 1e-300)
        return jnp.where(s > 0, s * _area(m1 * s_safe, m2, alpha), 0.0)

    return below(hi) - below(lo)


def sweep(F, c_mask, vel, dt, h, dx, dz, axis):
    """One Weymouth-Yue sweep along `axis` (0: x, 1: z) with face velocities `vel`.

    vel has one more entry than F along `axis` (boundary faces included). Water enters
    through the last face (an open outlet, where vel < 0 there) with the fraction of the
    last cell (zero-gradient ghost). Returns (F*, flux out through the last face per row,
    in cell volumes).
    """
    if axis == 1:
        out, last = sweep(F.T, c_mask.T, vel.T, dt, h, dz, dx, 0)
        return out.T, last
    m1, m2, alpha, fx, _ = _plic(F, dx, dz)
    cfl = vel * dt / h  # (n+1, nz), signed fraction of a cell per step
    c_right = jnp.clip(cfl[1:], 0.0, 1.0)  # outflow through the right face of cell i
    c_left = jnp.clip(-cfl[:-1], 0.0, 1.0)  # outflow through the left face of cell i
    out_right = _water_in_slab(m1, m2, alpha, fx, 1 - c_right, 1.0)
    out_left = _water_in_slab(m1, m2, alpha, fx, 0.0, c_left)
    # flux through each face, positive to +x, in cell-volume units
    flux = jnp.zeros_like(vel)
    flux = flux.at[1:].add(out_right).at[:-1].add(-out_left)
    inflow = jnp.clip(-cfl[-1], 0.0, 1.0) * F[-1]  # through the last face from the ghost
    flux = flux.at[-1].add(-inflow)
    div = cfl[1:] - cfl[:-1]
    return F - (flux[1:] - flux[:-1]) + c_mask * div, flux[-1]


def advect(F, u, w, dt, dx, dz, x_first: bool):
    """One step of split PLIC advection: (F, clipped, outflow), the last two summed over
    the domain in cell volumes (clipped: added by clipping to [0, 1]; outflow: left
    through the outlet face x = L)."""
    c_mask = (F > 0.5).astype(F.dtype)
    if x_first:
        F, out = sweep(F, c_mask, u, dt, dx, dx, dz, 0)
        F, _ = sweep(F, c_mask, w, dt, dz, dx, dz, 1)
    else:
        F, _ = sweep(F, c_mask, w, dt, dz, dx, dz, 1)
        F, out = sweep(F, c_mask, u, dt, dx, dx, dz, 0)
    clipped = jnp.sum(jnp.clip(F, 0.0, 1.0) - F)
    return jnp.clip(F, 0.0, 1.0), clipped, jnp.sum(out)


def fractions_below(surface, x_edges, z_edges, n_sub: int = 16):
    """Water fractions of cells under z = surface(x) (vectorised, sub-sampled in x)."""
    dx = x_edges[1] - x_edges[0]
    xs = x_edges[:-1, None] + (jnp.arange(n_sub) + 0.5)[None, :] * dx / n_sub  # (nx, n_sub)
    eta = surface(xs)
    z0, z1 = z_edges[:-1], z_edges[1:]
    frac = jnp.clip((eta[:, :, None] - z0[None, None, :]) / (z1 - z0)[None, None, :], 0.0, 1.0)
    return frac.mean(1)
