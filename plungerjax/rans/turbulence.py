r"""k-epsilon closure with the nonlinear algebraic Reynolds stress (Lin & Liu 1998).

Reynolds stress, Eq. (4) as corrected in docs/physics.md, "Corrections to the paper"
(the factor k^3/eps^2 multiplies the whole bracket), with $G_{ij} = \partial u_i / \partial x_j$:

$$ \langle u_i'u_j'\rangle = \tfrac23 k\delta_{ij} - C_d\frac{k^2}{\epsilon}(G_{ij}+G_{ji})
  - \frac{k^3}{\epsilon^2}\Big[C_1\big(G_{il}G_{lj}+G_{jl}G_{li}-\tfrac23 G_{lk}G_{kl}\delta_{ij}\big)
  + C_2\big(G_{ik}G_{jk}-\tfrac13 G_{lk}G_{lk}\delta_{ij}\big)
  + C_3\big(G_{ki}G_{kj}-\tfrac13 G_{lk}G_{lk}\delta_{ij}\big)\Big] $$

With C1 = C2 = C3 = 0 it is the linear eddy-viscosity model, Eq. (5), nu_t = C_d k^2/eps.
Transport, Eqs. (6)-(7):

$$ \partial_t k + u_j\partial_j k = \partial_j[(\nu_t/\sigma_k + \nu)\partial_j k] - \langle u_i'u_j'\rangle G_{ij} - \epsilon $$
$$ \partial_t \epsilon + u_j\partial_j\epsilon = \partial_j[(\nu_t/\sigma_\epsilon + \nu)\partial_j \epsilon]
   + C_{1\epsilon}\frac{\epsilon}{k}\nu_t (G_{ij}+G_{ji})G_{ij} - C_{2\epsilon}\frac{\epsilon^2}{k} $$

Coefficients (docs/physics.md, "Corrections to the paper"): C_1eps = 1.44, C_2eps = 1.92 (the seed prints 1.9),
sigma_k = 1.0, sigma_eps = 1.3, and either the constants C_d = 0.09, C1 = 0.0054,
C2 = -0.0171, C3 = 0.0027 or (default) Lin & Liu's strain-dependent forms, whose
zero-strain limits they are: C_d = (2/3)/(7.4 + S_max), C1 = 1/(185.2 + D_max^2),
C2 = -1/(58.5 + D_max^2), C3 = 1/(370.4 + D_max^2), S_max = (k/eps) max_i |G_ii|,
D_max = (k/eps) max_ij |G_ij| (pointwise).

Limiters (documented departures from the plain model, both standard): the production
is capped at P_k <= 20 eps (Menter 1994), since at the impact of a flat body the strain
is nearly singular and the k-eps model is known to over-produce there; and nu_t is
capped so that the explicit diffusion stays stable, nu_t dt / min(dx, dz)^2 <= 0.2.
The share of cells where either cap binds is a solver diagnostic.

Positivity: the sinks are implicit (k^{n+1} (1 + dt (eps + P^-)/k^n) = k^n + dt (... + P^+)),
and likewise for eps, with P^+ and P^- the positive and negative parts of the production,
so k and eps stay positive for any dt the advective CFL allows; floors K_MIN, EPS_MIN
guard round-off. Walls are free-slip (as in the paper), so no wall functions: k and eps
have zero normal gradient on walls. In air cells k and eps relax to the floors and
nu_t is weighted by F.

The 2/3 k delta_ij part is absorbed into the (modified) pressure.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp

from .momentum import upwind_derivative

K_MIN = 1e-10  # [m^2 s^-2]
EPS_MIN = 1e-12  # [m^2 s^-3]
PRODUCTION_LIMIT = 20.0  # P_k <= 20 eps (Menter 1994): no runaway at impact / stagnation points
DIFFUSION_NUMBER = 0.2  # nu_eff dt / h^2 <= 0.2: the explicit diffusion stays stable


@dataclass(frozen=True)
class Coefficients:
    C1eps: float = 1.44
    C2eps: float = 1.92
    sigma_k: float = 1.0
    sigma_eps: float = 1.3
    Cd: float = 0.09
    C1: float = 0.0054
    C2: float = -0.0171
    C3: float = 0.0027
    strain_dependent: bool = True


def corner_shear(u, w, dx, dz):
    """du/dz + dw/dx at the cell corners (nx+1, nz+1); 0 on free-slip walls."""
    up = jnp.pad(u, ((0, 0), (1, 1)), mode="edge")
    wp = jnp.pad(w, ((1, 1), (0, 0)), mode="edge")
    return (up[:, 1:] - up[:, :-1]) / dz + (wp[1:] - wp[:-1]) / dx


def velocity_gradient(u, w, dx, dz):
    """G = grad u at cell centres: (dudx, dudz, dwdx, dwdz), each (nx, nz).

    Normal derivatives from the faces of the cell; cross derivatives at the corners
    (free-slip walls: zero there), averaged to the cell centre.
    """
    dudx = (u[1:] - u[:-1]) / dx
    dwdz = (w[:, 1:] - w[:, :-1]) / dz
    up = jnp.pad(u, ((0, 0), (1, 1)), mode="edge")  # free slip: du/dz = 0 at bottom and top
    dudz_c = (up[:, 1:] - up[:, :-1]) / dz  # corners (nx+1, nz+1)
    wp = jnp.pad(w, ((1, 1), (0, 0)), mode="edge")
    dwdx_c = (wp[1:] - wp[:-1]) / dx  # corners (nx+1, nz+1)
    avg = lambda c: 0.25 * (c[1:, 1:] + c[1:, :-1] + c[:-1, 1:] + c[:-1, :-1])  # noqa: E731
    return dudx, avg(dudz_c), avg(dwdx_c), dwdz


def coefficients_at(k, eps, G, c: Coefficients):
    """(C_d, C1, C2, C3) as arrays: constants, or Lin & Liu's strain-dependent forms."""
    if not c.strain_dependent:
        one = jnp.ones_like(k)
        return c.Cd * one, c.C1 * one, c.C2 * one, c.C3 * one
    dudx, dudz, dwdx, dwdz = G
    tau = k / eps
    s_max = tau * jnp.maximum(jnp.abs(dudx), jnp.abs(dwdz))
    d_max = tau * jnp.maximum(jnp.maximum(jnp.abs(dudx), jnp.abs(dudz)), jnp.maximum(jnp.abs(dwdx), jnp.abs(dwdz)))
    d2 = d_max * d_max
    return (2.0 / 3.0) / (7.4 + s_max), 1.0 / (185.2 + d2), -1.0 / (58.5 + d2), 1.0 / (370.4 + d2)


def reynolds_stress(k, eps, G, c: Coefficients, nu_t_cap=None):
    """Anisotropic kinematic Reynolds stress (xx, zz, xz) and nu_t, Eq. (4) (2D, i,j in x,z).

    Returns <u'u'> - 2k/3, <w'w'> - 2k/3, <u'w'> and nu_t = C_d k^2/eps (Eq. 5).
    """
    dudx, dudz, dwdx, dwdz = G
    Cd, C1, C2, C3 = coefficients_at(k, eps, G, c)
    nu_t = Cd * k * k / eps
    if nu_t_cap is not None:
        nu_t = jnp.minimum(nu_t, nu_t_cap)
    # G G (matrix product), G G^T, G^T G; entries xx, xz, zx, zz
    gg_xx, gg_xz, gg_zx, gg_zz = (dudx * dudx + dudz * dwdx, dudx * dudz + dudz * dwdz,
                                  dwdx * dudx + dwdz * dwdx, dwdx * dudz + dwdz * dwdz)  # fmt: skip
    ggt_xx, ggt_xz, ggt_zz = dudx**2 + dudz**2, dudx * dwdx + dudz * dwdz, dwdx**2 + dwdz**2
    gtg_xx, gtg_xz, gtg_zz = dudx**2 + dwdx**2, dudx * dudz + dwdx * dwdz, dudz**2 + dwdz**2
    tr_gg = gg_xx + gg_zz  # G_lk G_kl
    norm2 = dudx**2 + dudz**2 + dwdx**2 + dwdz**2  # G_lk G_lk
    nl = k**3 / (eps * eps)
    b_xx = C1 * (2 * gg_xx - 2 / 3 * tr_gg) + C2 * (ggt_xx - norm2 / 3) + C3 * (gtg_xx - norm2 / 3)
    b_zz = C1 * (2 * gg_zz - 2 / 3 * tr_gg) + C2 * (ggt_zz - norm2 / 3) + C3 * (gtg_zz - norm2 / 3)
    b_xz = C1 * (gg_xz + gg_zx) + C2 * ggt_xz + C3 * gtg_xz
    r_xx = -nu_t * 2 * dudx - nl * b_xx  # Eq. (4)
    r_zz = -nu_t * 2 * dwdz - nl * b_zz
    r_xz = -nu_t * (dudz + dwdx) - nl * b_xz
    return r_xx, r_zz, r_xz, nu_t


def production(r_xx, r_zz, r_xz, k, G):
    """P_k = -<u_i'u_j'> G_ij, Eq. (6) (the isotropic part: -2k/3 div u = 0)."""
    dudx, dudz, dwdx, dwdz = G
    return -(r_xx * dudx + r_zz * dwdz + r_xz * (dudz + dwdx))


def _diffuse(q, diff, dx, dz):
    """div(diff grad q) at cell centres, zero normal gradient on all boundaries."""
    dfx = 0.5 * (diff[1:] + diff[:-1]) * (q[1:] - q[:-1]) / dx
    dfz = 0.5 * (diff[:, 1:] + diff[:, :-1]) * (q[:, 1:] - q[:, :-1]) / dz
    out = jnp.zeros_like(q).at[:-1].add(dfx / dx).at[1:].add(-dfx / dx)
    return out.at[:, :-1].add(dfz / dz).at[:, 1:].add(-dfz / dz)


def transport(k, eps, u, w, F, G, r, nu_t, nu, dt, dx, dz, c: Coefficients):
    """One step of Eqs. (6)-(7): upwind TVD advection, explicit diffusion, implicit sinks."""
    r_xx, r_zz, r_xz = r
    uc, wc = 0.5 * (u[1:] + u[:-1]), 0.5 * (w[:, 1:] + w[:, :-1])
    adv_k = upwind_derivative(k, uc, dx, 0) + upwind_derivative(k, wc, dz, 1)
    adv_e = upwind_derivative(eps, uc, dx, 0) + upwind_derivative(eps, wc, dz, 1)
    dif_k = _diffuse(k, nu + nu_t / c.sigma_k, dx, dz)
    dif_e = _diffuse(eps, nu + nu_t / c.sigma_eps, dx, dz)
    P = production(r_xx, r_zz, r_xz, k, G)
    dudx, dudz, dwdx, dwdz = G
    P_lin = nu_t * (2 * dudx**2 + 2 * dwdz**2 + (dudz + dwdx) ** 2)  # nu_t (G + G^T) : G
    P = jnp.minimum(P, PRODUCTION_LIMIT * eps)
    P_lin = jnp.minimum(P_lin, PRODUCTION_LIMIT * eps)
    Pp, Pm = jnp.maximum(P, 0.0), jnp.maximum(-P, 0.0)
    k_rhs = k + dt * (-adv_k + dif_k + Pp)
    e_rhs = eps + dt * (-adv_e + dif_e + c.C1eps * eps / k * P_lin)
    k_new = jnp.maximum(k_rhs, K_MIN) / (1 + dt * (eps + Pm) / k)
    e_new = jnp.maximum(e_rhs, EPS_MIN) / (1 + dt * c.C2eps * eps / k)
    water = (F >= 0.5).astype(k.dtype)
    k_new = water * k_new + (1 - water) * K_MIN
    e_new = water * e_new + (1 - water) * EPS_MIN
    return jnp.maximum(k_new, K_MIN), jnp.maximum(e_new, EPS_MIN)


def stresses(k, eps, u, w, F, nu, dt, dx, dz, c: Coefficients | None):
    """(k, eps) advanced one step and the face forces div(sigma) of the viscous and Reynolds
    stresses, sigma = 2 nu S - <u_i'u_j'>' (module docstring); c None: laminar, the viscous
    stress alone and k, eps unchanged."""
    G = velocity_gradient(u, w, dx, dz)
    dudx, _, _, dwdz = G
    shear_c = corner_shear(u, w, dx, dz)
    if c is None:
        return k, eps, *stress_divergence(2 * nu * dudx, 2 * nu * dwdz, nu * shear_c, dx, dz)
    nu_t_cap = DIFFUSION_NUMBER * min(dx, dz) ** 2 / dt
    r_xx, r_zz, r_xz, nu_t = reynolds_stress(k, eps, G, c, nu_t_cap=nu_t_cap)
    nu_t = nu_t * jnp.clip(F, 0.0, 1.0)
    k, eps = transport(k, eps, u, w, F, G, (r_xx, r_zz, r_xz), nu_t, nu, dt, dx, dz, c)
    lin_xz = nu_t * (G[1] + G[2])  # linear part of r_xz, taken at the corners instead
    s_xz_c = (nu + to_corners(nu_t)) * shear_c - to_corners(r_xz + lin_xz)
    fx, fz = stress_divergence(2 * nu * dudx - r_xx, 2 * nu * dwdz - r_zz, s_xz_c, dx, dz)
    return k, eps, fx, fz


def stress_divergence(s_xx, s_zz, s_xz_c, dx, dz):
    """Face forces div(sigma) for the u (x-faces) and w (z-faces) momentum equations.

    s_xx, s_zz at cell centres (nx, nz); s_xz at corners (nx+1, nz+1) (0 on free-slip walls).
    Walls: the normal stress gradient at a wall face is not used (the face velocity is set).
    """
    fx = jnp.zeros((s_xx.shape[0] + 1, s_xx.shape[1]), s_xx.dtype)
    fx = fx.at[1:-1].set((s_xx[1:] - s_xx[:-1]) / dx)
    fx = fx + (s_xz_c[:, 1:] - s_xz_c[:, :-1]) / dz
    fz = jnp.zeros((s_zz.shape[0], s_zz.shape[1] + 1), s_zz.dtype)
    fz = fz.at[:, 1:-1].set((s_zz[:, 1:] - s_zz[:, :-1]) / dz)
    fz = fz + (s_xz_c[1:, :] - s_xz_c[:-1, :]) / dx
    return fx, fz


def to_corners(q):
    """Cell values averaged to the interior corners; 0 on the boundary corners (free slip)."""
    c = 0.25 * (q[1:, 1:] + q[1:, :-1] + q[:-1, 1:] + q[:-1, :-1])
    return jnp.pad(c, 1)
