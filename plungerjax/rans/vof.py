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

import jax
import jax.numpy as jnp
from jax import lax

M_EPS = 1e-12  # normals with a zero component: keep the formulas regular
V_MIN = 1e-9  # open fractions below this are solid
NORMAL_MIN = 1e-6  # |grad F| in cell units below which the normal is not differentiated
F_MIXED = 1e-9  # cells with F within this of 0 or 1 count as full or empty for the normal
SLAB_MIN = 1e-9  # slabs thinner than this (cell units) carry no water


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


def _safe_sqrt(x):
    """sqrt with a finite derivative at 0 (an unselected where-branch must not give NaN)."""
    return jnp.sqrt(jnp.maximum(x, 1e-30))


def _alpha(m1, m2, v):
    """alpha with area(m1, m2, alpha) = v; m1 + m2 = 1, m1, m2 >= 0."""
    m = jnp.maximum(jnp.minimum(m1, m2), M_EPS)
    M = jnp.maximum(m1, m2)
    v1 = m / (2 * M)
    v = jnp.clip(v, 0.0, 1.0)
    lo = _safe_sqrt(2 * m * M * v)
    mid = v * M + m / 2
    hi = 1 - _safe_sqrt(2 * m * M * jnp.maximum(1 - v, 0.0))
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


def _plic_line(n1, n2, F):
    """(|m1|, |m2|, alpha, flip_x) of the interface line of a cell with water fraction F
    and Youngs normal (n1, n2) in cell units, in unit coordinates (elementwise)."""
    a1, a2 = jnp.abs(n1), jnp.abs(n2)
    # In full and empty cells the fluxes do not depend on the normal, and where F varies
    # by round-off its direction is noise with a derivative ~ 1 / |n| (1e13 and more):
    # differentiate the normal only in mixed cells with a resolved gradient.
    resolved = ((a1 + a2) > NORMAL_MIN) & (F > F_MIXED) & (F < 1.0 - F_MIXED)
    a1 = jnp.where(resolved, a1, lax.stop_gradient(a1))
    a2 = jnp.where(resolved, a2, lax.stop_gradient(a2))
    flat = (a1 + a2) < 1e-14
    a2 = jnp.where(flat, 1.0, a2)  # no gradient: treat as a horizontal interface
    s = a1 + a2
    m1, m2 = a1 / s, a2 / s
    return m1, m2, _alpha(m1, m2, F), n1 < 0


def _water_in_slab(m1, m2, alpha, flip, lo, hi):
    """Water fraction (of the whole cell) in the slab lo <= x <= hi of the unit cell.

    The water is {m1 x' + m2 z' <= alpha} in coordinates reflected where `flip`.
    """
    lo, hi = jnp.where(flip, 1 - hi, lo), jnp.where(flip, 1 - lo, hi)

    def below(s):  # water area in [0, s] x [0, 1]
        # the floor keeps alpha / (m1 s + m2) finite where m2 = 0 (a vertical interface):
        # its derivative, unselected by the where, would be inf, and 0 * inf = NaN in grad
        s_safe = jnp.maximum(s, SLAB_MIN)
        return jnp.where(s > SLAB_MIN, s * _area(m1 * s_safe, m2, alpha), 0.0)

    return below(hi) - below(lo)


def elementwise_partials(fn):
    """fn, elementwise in its array arguments, with a JVP built from its partial
    derivatives: d out = sum_i (d out / d x_i) d x_i, each partial one forward-mode pass
    with a unit tangent (inputs with symbolic-zero tangents skipped). Reverse mode then
    keeps the partials and its backward pass is a few products per cell. Differentiated
    op by op, the where-chains of the PLIC formulas gave a backward of ~30 fused loops,
    each re-reading ~140 arrays per cell: measured at Case II, paper grid, float32, one
    step's gradient (with its recomputed forward) cost 255 ms against 28 ms forward, and
    119 ms with the VOF's gradient cut off; with the partials, 137 ms. Same derivative
    (forward-mode by construction; reverse mode to round-off)."""

    @jax.custom_jvp
    def f(*args):
        return fn(*args)

    def jvp(primals, tangents):
        out = fn(*primals)
        d_out = jax.tree_util.tree_map(jnp.zeros_like, out)
        for i, t in enumerate(tangents):
            if isinstance(t, jax.custom_derivatives.SymbolicZero):
                continue
            one = jnp.ones_like(primals[i])
            _, partial = jax.jvp(lambda x, i=i: fn(*primals[:i], x, *primals[i + 1:]), (primals[i],), (one,))
            d_out = jax.tree_util.tree_map(lambda d, p, t=t: d + p * t, d_out, partial)
        return out, d_out

    f.defjvp(jvp, symbolic_zeros=True)
    return f


@elementwise_partials
def _donor_slabs(n1, n2, F, c_right, c_left):
    """The water (fractions of the whole cell) in the slabs a donor cell gives through its
    right face (thickness c_right of the cell) and its left face (c_left), from its PLIC
    line: Youngs normal (n1, n2) in cell units, water fraction F (elementwise)."""
    m1, m2, alpha, flip = _plic_line(n1, n2, F)
    return (_water_in_slab(m1, m2, alpha, flip, 1 - c_right, 1.0),
            _water_in_slab(m1, m2, alpha, flip, 0.0, c_left))


def _relative(F, V):
    """Water fraction of the open part of each cell (the box takes the rest)."""
    return jnp.where(V > V_MIN, jnp.clip(F / jnp.where(V > V_MIN, V, 1.0), 0.0, 1.0), 0.0)


def sweep(F, V, c_mask, vel, A, dt, h, dx, dz, axis):
    """One Weymouth-Yue sweep along `axis` (0: x, 1: z) with face velocities `vel`.

    F is the water volume fraction of the whole cell, V the open (not box) fraction, A
    the open fraction of each face (all shaped like vel along `axis`). The fluid leaving
    through a face, A |u| dt / h cell volumes, is the slab of that thickness relative to
    the donor's open part (A |u| dt / (h V)), and the water it carries is V times the water
    of that slab in the PLIC reconstruction of the relative fraction F / V: a cut cell never
    gives more water than it holds (full cells: the plain geometric flux). Water enters through the last face (an open outlet,
    where vel < 0 there) with the fraction of the last cell (zero-gradient ghost).
    Returns (F*, the volume fluxed out through the last face per row, in cell volumes).
    """
    if axis == 1:
        out, last = sweep(F.T, V.T, c_mask.T, vel.T, A.T, dt, h, dz, dx, 0)
        return out.T, last
    Frel = _relative(F, V)
    n1, n2 = youngs_normal(Frel, dx, dz)
    cfl = vel * dt / h  # (n+1, nz), signed fraction of a cell per step
    # the fluid leaving through a face, A |cfl| (cell volumes), as a slab of the donor's
    # open part: thickness A |cfl| / V of it, carrying V x (its water) -- so a cut cell
    # never gives more water than it holds (A |cfl| x its fraction would, where A > V:
    # the cell on the box top, open above it, was overdrawn through its top face)
    Vd = jnp.maximum(V, V_MIN)
    c_right = jnp.clip(A[1:] * cfl[1:] / Vd, 0.0, 1.0)  # outflow through the right face of cell i
    c_left = jnp.clip(-A[:-1] * cfl[:-1] / Vd, 0.0, 1.0)  # outflow through the left face of cell i
    slab_right, slab_left = _donor_slabs(n1, n2, Frel, c_right, c_left)
    out_right, out_left = V * slab_right, V * slab_left
    # flux through each face, positive to +x, in cell-volume units
    flux = jnp.zeros_like(vel)
    flux = flux.at[1:].add(out_right).at[:-1].add(-out_left)
    inflow = A[-1] * jnp.clip(-cfl[-1], 0.0, 1.0) * _relative(F, V)[-1]  # from the ghost beyond
    flux = flux.at[-1].add(-inflow)
    div = A[1:] * cfl[1:] - A[:-1] * cfl[:-1]
    return F - (flux[1:] - flux[:-1]) + c_mask * div, flux[-1]


def open_divergence(u, w, Ax, Az, dt, dx, dz):
    """sum over faces of A u dt / h: the fraction of each cell the fluid leaves in a step."""
    return (Ax[1:] * u[1:] - Ax[:-1] * u[:-1]) * dt / dx + (Az[:, 1:] * w[:, 1:] - Az[:, :-1] * w[:, :-1]) * dt / dz


def advect(F, u, w, dt, dx, dz, x_first, V=None, V_new=None, Ax=None, Az=None):
    """One step of split PLIC advection: (F, clipped, outflow), the last two summed over
    the domain in cell volumes (clipped: added by clipping to [0, V_new]; outflow: left
    through the outlet face x = L).

    x_first: a bool, or a traced one (the sweep order alternating with the step parity):
    the two sweeps run in a two-pass loop that picks the axis of each pass, so the program
    holds one x sweep and one z sweep whatever the order (a branch per order held both
    twice, and a quarter of the step's compile time was the VOF).

    With a box, V and V_new are the open fractions before and after the step and Ax, Az
    the open face fractions; the sweeps add the Weymouth-Yue dilation term (bounded
    intermediate states), and it is taken back at the end, so the update is exactly the
    flux form: a full cell the box moves into ends at V_new.
    """
    one = jnp.ones_like(F)
    V = one if V is None else V
    V_new = V if V_new is None else V_new
    Ax = jnp.ones_like(u) if Ax is None else Ax
    Az = jnp.ones_like(w) if Az is None else Az
    c_mask = (F > 0.5 * V).astype(F.dtype)
    out0 = jnp.zeros(F.shape[1], F.dtype)

    def along_x(F1):
        return sweep(F1, V, c_mask, u, Ax, dt, dx, dx, dz, 0)

    def along_z(F1):
        return sweep(F1, V, c_mask, w, Az, dt, dz, dx, dz, 1)[0], out0

    def one_pass(i, carry):
        F1, out = carry
        F1, out_i = lax.switch((i + 1 - jnp.asarray(x_first, jnp.int32)) % 2, (along_x, along_z), F1)
        return F1, out + out_i

    F1, out = lax.fori_loop(0, 2, one_pass, (F, out0))
    F1 = F1 - c_mask * open_divergence(u, w, Ax, Az, dt, dx, dz)
    F2 = jnp.clip(F1, 0.0, V_new)
    return F2, jnp.sum(F2 - F1), jnp.sum(out)


V_MERGE = 0.1  # open fraction below which a cell under the box mixes its water with the cell below


def smoothstep(x):
    """3x^2 - 2x^3 on [0, 1] (clipped): a C^1 switch."""
    x = jnp.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def merge_slivers(F, V, submerged=1.0, v_merge: float = V_MERGE):
    """Mix the water of a sliver cell (open fraction 0 < V < v_merge: the row the box
    bottom is about to leave) with the open cell below it, conservatively.

    A sliver's few-percent volume cannot be advected reliably: fluxes through its faces
    empty it within a step, it turns to "air" (F ~ 0) under the box, the pressure there
    is then the free-surface value 0 and the box loses the buoyancy of that row (a box
    of 500 kg/m^3 floated 20% deep, one of 100 kg/m^3 hovered on the sliver until the
    velocities at its faces, no longer held by a pressure unknown, broke the CFL guard).
    Cell merging (as in cut-cell methods) treats the two as one: both take their joint
    water fraction r = (F_s + F_b)/(V_s + V_b). The blend weight b rises smoothly from 0
    at V = v_merge to 1 at V = 0 (C^1, so the gauges stay differentiable in the box
    position); the water moved into the sliver is taken from the cell below, so the
    total is exact. F is the water fraction of the whole cell (not of its open part).

    submerged: a weight in [0, 1] (broadcast to F) that multiplies b: 1 where the sliver's
    row is under water beside the box. A sliver above the water outside is the air gap
    of a box reaching the water, truly air: mixing water into it made the fluxes of the
    next steps overdraw the cells (clipping gained 1e-4 of the volume in Case II).
    """
    V_b = jnp.pad(V[:, :-1], ((0, 0), (1, 0)))  # the cell below (none under row 0)
    F_b = jnp.pad(F[:, :-1], ((0, 0), (1, 0)))
    sliver = (V > V_MIN) & (V < v_merge) & (V_b >= v_merge)
    b = jnp.where(sliver, smoothstep(1.0 - V / v_merge) * submerged, 0.0)
    r = (F + F_b) / jnp.where(sliver, V + V_b, 1.0)
    moved = b * (r * V - F)  # water into the sliver, from the cell below
    return F + moved - jnp.pad(moved[:, 1:], ((0, 0), (0, 1)))


def fractions_below(surface, x_edges, z_edges, n_sub: int = 16):
    """Water fractions of cells under z = surface(x) (vectorised, sub-sampled in x)."""
    dx = x_edges[1] - x_edges[0]
    xs = x_edges[:-1, None] + (jnp.arange(n_sub) + 0.5)[None, :] * dx / n_sub  # (nx, n_sub)
    eta = surface(xs)
    z0, z1 = z_edges[:-1], z_edges[1:]
    frac = jnp.clip((eta[:, :, None] - z0[None, None, :]) / (z1 - z0)[None, None, :], 0.0, 1.0)
    return frac.mean(1)
