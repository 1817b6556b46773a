r"""The free surface in the projection: one-fluid, p = 0 at the interface (ghost fluid).

Cells with F >= 1/2 are water and carry the pressure unknown; the others are air, where
p = 0. Across a water-air face the interface is placed at the fraction
theta = F_w + F_a - 1/2 of the way from the water-cell centre to the air-cell centre
(exact for an interface parallel to the face: a full cell under a cell of fraction F_a
puts the surface at F_a above the face), clipped to [THETA_MIN, 1]. The ghost-fluid
method (Gibou et al. 2002) then gives the face gradient -p_w / (theta h) and a diagonal
term 1 / (theta h^2) in the Poisson stencil, so the pressure is continuous as a cell
fills or drains, and still water is exactly hydrostatic.

Why one-fluid: a real air phase (density ratio 833) costs a second momentum field with
velocities that the light phase amplifies, and the waves of this problem do not feel
the air; the one-fluid form is what the paper's RANS model (Lin & Liu 1998) uses.

Enclosed air. An air region that the water has closed off from the atmosphere (the pocket
that forms at the front-bottom corner of the box when the jet from under it separates, a
bubble left by a plunging front) cannot be at p = 0: it has no way to vent, and at these
pressures (1 kPa against 100 kPa atmospheric) trapped air keeps its volume to 1%. Held at
p = 0 it would act as a sink with no suction to close it, and its buoyancy-free void lifts
the water around it. So air cells not connected to the atmosphere through open faces and
other air cells (`vented`) join the pressure unknowns, with the water's continuity
constraint: the trapped void keeps its volume, and the pressure around it is continuous.
Connectivity is recomputed every step (a pocket that reopens vents at once).

Trapped air has no weight (`weight_on_z_faces`: gravity acts on a face in proportion to
the water beside it) but is carried with the water's inertia (one density in the
projection). So its pressure has no hydrostatic gradient of its own, the water around it
is pushed in below, and it rises. Measured (tests/test_rans.py): a circular bubble starts
at 0.98 g/2, the analytic g/2 of a weightless disc with the water's inertia (its own plus
the added mass rho V), 1-2% lower in a tank of a few diameters. A massless bubble would
start at g: this model halves the initial acceleration of real air, while the buoyancy
(rho g V) is exact. Given the water's weight instead, trapped air was neutrally buoyant
and never rose: the pocket left at the box's front lifted the water above it for good.

Velocities on faces that touch no water cell are extended from their neighbours after
each projection (a few sweeps of neighbour averaging), so the VOF fluxes and the
momentum advection near the surface see a smooth field.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import lax

from .pressure import Stencil

THETA_MIN = 0.05
EXTENSION_SWEEPS = 3


V_MIN = 1e-9  # cells with less open volume are solid (inside the box)


def water_mask(F, V=None):
    """1 where a cell is water: at least half of its open (not box) part is filled."""
    if V is None:
        return (F >= 0.5).astype(F.dtype)
    return ((F >= 0.5 * V) & (V > V_MIN)).astype(F.dtype)


def _propagate(seed, link, axis, reverse):
    """x_j = seed_j | (link_j & x_{j-1}) along `axis` (one directional flood-fill sweep).

    link_j: cell j may be reached from its predecessor along the sweep."""
    def combine(a, b):
        (la, xa), (lb, xb) = a, b
        return la & lb, xb | (lb & xa)

    return lax.associative_scan(combine, (link, seed), reverse=reverse, axis=axis)[1]


def vented(air, Ax=None, Az=None, outlet_open: bool = False, max_rounds: int = 64):
    """Air cells connected to the atmosphere (the open top, and the outlet where it is
    open) through open faces and other air cells. air: bool (nx, nz)."""
    nx, nz = air.shape
    open_x = jnp.ones((nx + 1, nz), bool) if Ax is None else Ax > 0
    open_z = jnp.ones((nx, nz + 1), bool) if Az is None else Az > 0
    # link between a cell and its lower-index neighbour along each axis
    lx = air & jnp.pad(air[:-1], ((1, 0), (0, 0))) & open_x[:-1]
    lz = air & jnp.pad(air[:, :-1], ((0, 0), (1, 0))) & open_z[:, :-1]
    # and with its higher-index neighbour (for the reverse sweeps)
    ux = air & jnp.pad(air[1:], ((0, 1), (0, 0))) & open_x[1:]
    uz = air & jnp.pad(air[:, 1:], ((0, 0), (0, 1))) & open_z[:, 1:]
    seed = jnp.zeros_like(air).at[:, -1].set(air[:, -1] & open_z[:, -1])
    if outlet_open:
        seed = seed.at[-1].set(seed[-1] | (air[-1] & open_x[-1]))

    def sweeps(x):
        x = _propagate(x, uz, 1, True)  # down from the top
        x = _propagate(x, lx, 0, False)
        x = _propagate(x, ux, 0, True)
        return _propagate(x, lz, 1, False)

    def not_done(c):
        _, changed, i = c
        return changed & (i <= max_rounds)

    def round_(c):  # the sweeps appear once in the program: inside the loop only
        x, _, i = c
        x_new = sweeps(x)
        return x_new, jnp.any(x_new != x), i + 1

    x, _, _ = lax.while_loop(not_done, round_, (seed, jnp.asarray(True), 0))
    return x


def pressure_cells(F, V=None, Ax=None, Az=None, outlet_open: bool = False):
    """1 where a cell carries a pressure unknown: water, and air enclosed by water (module
    docstring). Without connectivity this is `water_mask`."""
    water = water_mask(F, V) > 0
    air = ~water if V is None else ~water & (V > V_MIN)
    enclosed = air & ~vented(lax.stop_gradient(air), Ax, Az, outlet_open)
    return (water | enclosed).astype(F.dtype)


def weight_on_z_faces(F_rel, enclosed):
    """Gravity's share on each z-face (nx, nz+1): the water fraction of the face (mean of
    its two cells) where a face touches enclosed air, 1 elsewhere. Trapped air then has no
    weight but the water's inertia: its pressure is uniform (no hydrostatic gradient of
    its own), so the water around it is pushed in below and it rises (buoyancy), until it
    reaches the atmosphere and vents."""
    e = enclosed.astype(F_rel.dtype)
    touches = jnp.maximum(e[:, 1:], e[:, :-1])
    share = 0.5 * (F_rel[:, 1:] + F_rel[:, :-1])
    inner = 1.0 - touches * (1.0 - share)
    ones = jnp.ones_like(F_rel[:, :1])
    return jnp.concatenate([ones, inner, ones], axis=1)


def relative(F, V):
    return F if V is None else jnp.where(V > V_MIN, F / jnp.where(V > V_MIN, V, 1.0), 0.0)


def _theta(F_w, F_a):
    return jnp.clip(F_w + F_a - 0.5, THETA_MIN, 1.0)


def face_weights(F, liq):
    """Per interior face: (both water, water-air ghost factor 1/theta toward each side).

    Returns bx (nx-1, nz), gx_lo, gx_hi and the same for z: g*_lo is 1/theta where the
    low-index cell is water and the high-index one air (else 0), g*_hi the converse.
    F here is the water fraction of the open part of each cell.
    """
    def along(axis):
        lo = jnp.take(liq, jnp.arange(liq.shape[axis] - 1), axis)
        hi = jnp.take(liq, jnp.arange(1, liq.shape[axis]), axis)
        Flo = jnp.take(F, jnp.arange(F.shape[axis] - 1), axis)
        Fhi = jnp.take(F, jnp.arange(1, F.shape[axis]), axis)
        both = lo * hi
        g_lo = lo * (1 - hi) / _theta(Flo, Fhi)
        g_hi = hi * (1 - lo) / _theta(Fhi, Flo)
        return both, g_lo, g_hi

    return along(0), along(1)


def poisson_stencil(F, dx, dz, open_top: bool = True, V=None, Ax=None, Az=None, liq=None) -> Stencil:
    """-div(A grad phi) with p = 0 at the interface (GFM), identity rows in air and box.

    V: open volume fractions (nx, nz); Ax (nx+1, nz), Az (nx, nz+1): open face fractions
    (cut cells, box.py); all 1 without a box. liq: the pressure cells (`pressure_cells`;
    default: the water cells).
    """
    liq = water_mask(F, V) if liq is None else liq
    (bx, gxl, gxh), (bz, gzl, gzh) = face_weights(relative(F, V), liq)
    if Ax is not None:
        ax, az = Ax[1:-1], Az[:, 1:-1]
        bx, gxl, gxh, bz, gzl, gzh = bx * ax, gxl * ax, gxh * ax, bz * az, gzl * az, gzh * az
        top = Az[:, -1]
    else:
        top = 1.0
    d = jnp.zeros_like(F)
    d = d.at[:-1, :].add(gxl / dx**2).at[1:, :].add(gxh / dx**2)
    d = d.at[:, :-1].add(gzl / dz**2).at[:, 1:].add(gzh / dz**2)
    if open_top:
        d = d.at[:, -1].add(top * liq[:, -1] * 2.0 / dz**2)
    # identity rows in air and solid cells (and in water cells cut off from every face)
    d = d + (1 - liq) / dx**2
    return Stencil(bx=bx, bz=bz, d=d, dx=dx, dz=dz)


def divergence(u, w, dx, dz, Ax=None, Az=None):
    """sum over the faces of A u / h: the rate the fluid leaves each cell (per cell volume)."""
    if Ax is None:
        return (u[1:, :] - u[:-1, :]) / dx + (w[:, 1:] - w[:, :-1]) / dz
    return (Ax[1:] * u[1:] - Ax[:-1] * u[:-1]) / dx + (Az[:, 1:] * w[:, 1:] - Az[:, :-1] * w[:, :-1]) / dz


def pressure_gradient(phi, F, dx, dz, open_top: bool = True, V=None, Ax=None, Az=None, liq=None):
    """Face gradients of phi (interior faces; 0 on walls), GFM across water-air faces.

    Returns (gx (nx+1, nz), gz (nx, nz+1), known_x, known_z): known marks open faces that
    touch a water cell (corrected by the projection).
    """
    liq = water_mask(F, V) if liq is None else liq
    (bx, gxl, gxh), (bz, gzl, gzh) = face_weights(relative(F, V), liq)
    gx_in = bx * (phi[1:] - phi[:-1]) / dx - gxl * phi[:-1] / dx + gxh * phi[1:] / dx
    gz_in = bz * (phi[:, 1:] - phi[:, :-1]) / dz - gzl * phi[:, :-1] / dz + gzh * phi[:, 1:] / dz
    gx = jnp.zeros((F.shape[0] + 1, F.shape[1]), F.dtype).at[1:-1].set(gx_in)
    gz = jnp.zeros((F.shape[0], F.shape[1] + 1), F.dtype).at[:, 1:-1].set(gz_in)
    if open_top:
        gz = gz.at[:, -1].set(liq[:, -1] * (0.0 - phi[:, -1]) / (0.5 * dz))
    kx = jnp.zeros_like(gx).at[1:].add(liq).at[:-1].add(liq) > 0
    kz = jnp.zeros_like(gz).at[:, 1:].add(liq).at[:, :-1].add(liq) > 0
    if Ax is not None:
        kx, kz = kx & (Ax > 0), kz & (Az > 0)
    return gx, gz, kx, kz


def extend(q, known, sweeps: int = EXTENSION_SWEEPS):
    """Fill faces not `known` with the mean of known 4-neighbours, `sweeps` times."""
    k = known.astype(q.dtype)
    for _ in range(sweeps):
        qk = jnp.pad(q * k, 1)
        kk = jnp.pad(k, 1)
        s = qk[2:, 1:-1] + qk[:-2, 1:-1] + qk[1:-1, 2:] + qk[1:-1, :-2]
        c = kk[2:, 1:-1] + kk[:-2, 1:-1] + kk[1:-1, 2:] + kk[1:-1, :-2]
        fill = (k == 0) & (c > 0)
        q = jnp.where(fill, s / jnp.where(c > 0, c, 1.0), q)
        k = jnp.where(fill, 1.0, k)
    return jnp.where(k > 0, q, 0.0)
