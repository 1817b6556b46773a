r"""Momentum predictor on the MAC grid: TVD advection, viscous diffusion, gravity.

Velocities live on faces: u (nx+1, nz) on x-faces, w (nx, nz+1) on z-faces. The
predictor of the two-step projection (Chorin 1968) is, per face,

$$ \mathbf u^* = \mathbf u^n + \Delta t \left[ -(\mathbf u\cdot\nabla)\mathbf u
   + \nabla\cdot\left(\nu_{\rm eff}\,\nabla\mathbf u\right) + \mathbf g \right] $$

(Eq. 2 of the paper without the pressure, which the projection adds; the Reynolds
stress of Eq. 4 enters through `turbulence.py`).

Advection: upwind-biased MUSCL differences with the van Leer limiter in advective form,
(u d/dx + w d/dz) q, each direction upwinded with the sign of the transporting velocity.
Second order where the field is smooth, total-variation diminishing in each direction,
so no new extrema appear at the steep fronts of an impact (the choice the issue asks
to justify: central differences oscillate there, first-order upwind smears the waves).

Walls are free-slip: the normal velocity is 0 on a wall face, and the tangential
velocity has zero normal gradient (mirror ghosts). The plan switch `bottom =
"smooth-wall"` adds the bed's shear stress from the law of the wall (`bed_drag`), which
the paper's free-slip walls leave out (for the dam break's thin front it is the missing
physics: benchmarks/grid_validation.py).
"""

from __future__ import annotations

import jax.numpy as jnp


def _limited_slopes(q, axis):
    """Cell slopes of q along axis (edge-padded), van Leer limited; same shape as q."""
    qp = jnp.concatenate([jnp.take(q, jnp.array([0]), axis), q, jnp.take(q, jnp.array([-1]), axis)], axis)
    n = q.shape[axis]
    fwd = jnp.take(qp, jnp.arange(2, n + 2), axis) - q
    bwd = q - jnp.take(qp, jnp.arange(0, n), axis)
    # van Leer in slope form: harmonic mean where the differences agree in sign
    agree = fwd * bwd > 0
    return jnp.where(agree, 2 * fwd * bwd / jnp.where(agree, fwd + bwd, 1.0), 0.0)  # safe in grad too


def upwind_derivative(q, a, h, axis):
    """a dq/dx_axis with MUSCL van Leer reconstruction upwinded by the sign of a."""
    s = _limited_slopes(q, axis)
    n = q.shape[axis]
    q_face_l = q + 0.5 * s  # value at the i+1/2 face from cell i
    q_face_r = q - 0.5 * s  # value at the i-1/2 face from cell i
    # faces i+1/2 for i = -1..n-1 (ghost beyond the ends: the edge value, zero gradient)
    right_of = jnp.concatenate([jnp.take(q_face_r, jnp.arange(1, n), axis), jnp.take(q, jnp.array([-1]), axis)], axis)
    left_of = jnp.concatenate([jnp.take(q, jnp.array([0]), axis), jnp.take(q_face_l, jnp.arange(0, n - 1), axis)], axis)
    # a > 0: (q_{i+1/2}^L - q_{i-1/2}^L) / h ; a < 0: (q_{i+1/2}^R - q_{i-1/2}^R) / h
    d_pos = (q_face_l - left_of) / h
    d_neg = (right_of - q_face_r) / h
    return jnp.where(a > 0, a * d_pos, a * d_neg)


def w_at_u_faces(w):
    """(nx+1, nz): w averaged to x-faces (mirror at the side walls)."""
    wc = 0.5 * (w[:, 1:] + w[:, :-1])  # at cell centres (nx, nz)
    wc = jnp.concatenate([wc[:1], wc, wc[-1:]], 0)
    return 0.5 * (wc[1:] + wc[:-1])


def u_at_w_faces(u):
    """(nx, nz+1): u averaged to z-faces (mirror at bottom and top)."""
    uc = 0.5 * (u[1:, :] + u[:-1, :])
    uc = jnp.concatenate([uc[:, :1], uc, uc[:, -1:]], 1)
    return 0.5 * (uc[:, 1:] + uc[:, :-1])


def advection(u, w, dx, dz):
    """(u . grad) u on x-faces and (u . grad) w on z-faces."""
    adv_u = upwind_derivative(u, u, dx, 0) + upwind_derivative(u, w_at_u_faces(w), dz, 1)
    adv_w = upwind_derivative(w, u_at_w_faces(u), dx, 0) + upwind_derivative(w, w, dz, 1)
    return adv_u, adv_w


KAPPA, WALL_E, Z_PLUS_SUBLAYER = 0.41, 9.0, 11.06  # smooth wall: u/u* = ln(E z+)/kappa above z+ = 11.06


def friction_velocity(u, z, nu, iterations=6):
    r"""u* of a smooth wall from the speed |u| at height z: the viscous sublayer
    $|u| = u_*^2 z/\nu$ up to $z^+ = u_* z/\nu = 11.06$ (i.e. $|u| \le 11.06^2 \nu / z$),
    the log law $|u|/u_* = \ln(E z^+)/\kappa$ above (Newton's method from the meeting
    point's u*: the log law's |u|(u*) is convex, so the iterates stay above the root's
    left and converge quadratically); the two meet continuously."""
    speed = jnp.maximum(jnp.abs(u), 1e-12)
    meet = Z_PLUS_SUBLAYER * nu / z  # u* where the laws meet
    us = jnp.maximum(jnp.sqrt(nu * speed / z), meet)
    for _ in range(iterations):
        log = jnp.log(WALL_E * jnp.maximum(us, meet) * z / nu)
        us = jnp.maximum(us - (us * log / KAPPA - speed) / ((log + 1.0) / KAPPA), meet)
    return jnp.where(speed <= Z_PLUS_SUBLAYER * meet, jnp.sqrt(nu * speed / z), us)


def bed_drag(u_bed, F_bed, dz, nu, film_min=0.02):
    r"""Implicit bed friction on the bottom row of x-faces: the rate [s^-1] in
    $u^{n+1} = u^* / (1 + \Delta t\, r)$, $r = \tau_b / (\rho |u| h_w)$, with $\tau_b/\rho = u_*^2$
    (`friction_velocity`) taken at half the water's height in the bottom cell, $z = h_w/2$,
    $h_w = F dz$ (F of the face: the mean of the cells beside it; at least `film_min` dz,
    so a dry face gets a finite rate). A thin film feels the bed most."""
    F_face = jnp.concatenate([F_bed[:1], 0.5 * (F_bed[1:] + F_bed[:-1]), F_bed[-1:]])
    h_w = jnp.maximum(F_face, film_min) * dz
    us = friction_velocity(u_bed, 0.5 * h_w, nu)
    return us**2 / (jnp.maximum(jnp.abs(u_bed), 1e-12) * h_w)
