r"""The pressure Poisson equation: matrix-free stencil, multigrid-preconditioned CG.

The projection step (Chorin 1968) needs, every time step,

$$ -\nabla\cdot(\beta \nabla p) + d\,p = f $$

on the cell centres of a uniform, anisotropic MAC grid (dx != dz). beta lives on the
interior faces (0 on walls: Neumann; 0 across a face into air), d on the cells: it carries
the Dirichlet conditions p = 0 (the atmosphere at the free surface, ghost-fluid style,
and the identity rows of air cells). The operator is symmetric positive definite.

Solver: preconditioned conjugate gradients, warm-started, stopped at a relative residual
`tol`; preconditioner: one geometric multigrid V-cycle (cell-centred; coarsen z alone
while dz < dx / 1.5, then both; coefficients averaged onto the coarse faces; 2 + 2
red-black Gauss-Seidel sweeps in symmetric order; a dense Cholesky solve at the coarsest
level), which keeps the iteration count near 10 where the constant-coefficient fast
transform preconditioner needs 50-100 (docs/design.md, choice 3: the prototype, measured on 280 x 160). The baselines
are options of `solve` for comparison (`benchmarks/pressure_solve.py`): "transform" (the
constant-coefficient operator of the full tank solved exactly, `transform_preconditioner`),
"jacobi" and "none".

Reverse mode goes through `lax.custom_linear_solve`, so the adjoint is one more
preconditioned solve with the same (symmetric) operator; CG is never unrolled.
"""

from __future__ import annotations

from functools import partial

import equinox as eqx
import jax
import jax.numpy as jnp
from jax import lax

COARSEST_CELLS = 512  # dense Cholesky below this many unknowns
SMOOTH_SWEEPS = 2


class Stencil(eqx.Module):
    """-div(beta grad p) + d p on an (nx, nz) cell grid.

    bx: (nx-1, nz) interior x-face coefficients; bz: (nx, nz-1) interior z-face
    coefficients; d: (nx, nz) cell diagonal terms [same units as beta / length^2].
    """

    bx: jax.Array
    bz: jax.Array
    d: jax.Array
    dx: float = eqx.field(static=True)
    dz: float = eqx.field(static=True)

    @property
    def shape(self):
        return self.d.shape

    def apply(self, p):
        fx = self.bx * (p[1:, :] - p[:-1, :]) / self.dx**2  # face fluxes beta dp/dx / dx
        fz = self.bz * (p[:, 1:] - p[:, :-1]) / self.dz**2
        div = jnp.zeros_like(p).at[:-1, :].add(fx).at[1:, :].add(-fx)
        div = div.at[:, :-1].add(fz).at[:, 1:].add(-fz)
        return self.d * p - div

    def diagonal(self):
        cx = jnp.zeros_like(self.d).at[:-1, :].add(self.bx).at[1:, :].add(self.bx) / self.dx**2
        cz = jnp.zeros_like(self.d).at[:, :-1].add(self.bz).at[:, 1:].add(self.bz) / self.dz**2
        return self.d + cx + cz

    def offdiag_sum(self, p):
        """sum over neighbours of beta p_nb / h^2 (for Gauss-Seidel)."""
        s = jnp.zeros_like(p)
        s = s.at[1:, :].add(self.bx * p[:-1, :] / self.dx**2).at[:-1, :].add(self.bx * p[1:, :] / self.dx**2)
        s = s.at[:, 1:].add(self.bz * p[:, :-1] / self.dz**2).at[:, :-1].add(self.bz * p[:, 1:] / self.dz**2)
        return s


def coarsening_factors(nx: int, nz: int, dx: float, dz: float) -> list[tuple[int, int]]:
    """Static list of (cx, cz) factors from the fine grid down to the coarsest."""
    out = []
    while nx * nz > COARSEST_CELLS:
        cz = 2 if (dz < dx * 1.5 and nz % 2 == 0) else 1
        cx = 2 if (dx < dz * 1.5 and nx % 2 == 0) else 1
        if cx == cz == 1:
            break
        out.append((cx, cz))
        nx, nz, dx, dz = nx // cx, nz // cz, dx * cx, dz * cz
    return out


def coarsen(a: Stencil, cx: int, cz: int) -> Stencil:
    """Average the coefficients onto the coarse faces and cells (rediscretisation: the
    coarse faces keep beta, the spacing grows). The diagonal d (the Dirichlet terms of the
    free surface, 2 beta / h^2 or 1 / (theta h^2)) scales with 1 / h^2 like the faces, so
    its block mean is divided by the coarsening factor: the mean alone (the Galerkin
    value of piecewise-constant transfers, whose faces are twice ours) made the surface
    twice too stiff on every coarse level (measured on Case II's systems at the paper
    grid: 15.5 -> 14.3 iterations a solve to 1e-8, benchmarks/pressure_solve.py)."""
    nx, nz = a.shape
    nxc, nzc = nx // cx, nz // cz
    bx = a.bx[cx - 1 :: cx][: nxc - 1] if cx > 1 else a.bx
    bx = bx.reshape(bx.shape[0], nzc, cz).mean(-1)
    bz = a.bz[:, cz - 1 :: cz][:, : nzc - 1] if cz > 1 else a.bz
    bz = bz.reshape(nxc, cx, bz.shape[1]).mean(1)
    d = a.d.reshape(nxc, cx, nzc, cz).mean((1, 3)) / max(cx, cz)
    return Stencil(bx=bx, bz=bz, d=d, dx=a.dx * cx, dz=a.dz * cz)


def restrict(r, cx, cz):
    nx, nz = r.shape
    return r.reshape(nx // cx, cx, nz // cz, cz).mean((1, 3))


def prolong(e, cx, cz):
    return jnp.repeat(jnp.repeat(e, cx, axis=0), cz, axis=1)


def _colour_masks(shape, dtype):
    i, j = jnp.meshgrid(jnp.arange(shape[0]), jnp.arange(shape[1]), indexing="ij")
    red = ((i + j) % 2 == 0).astype(dtype)
    return red, 1 - red


def _gauss_seidel(a: Stencil, inv_diag, p, b, colours):
    for c in colours:
        p = p + c * ((b + a.offdiag_sum(p)) * inv_diag - p)
    return p


class Hierarchy(eqx.Module):
    """Operators on every level, inverse diagonals, and the coarsest Cholesky factor."""

    levels: list
    inv_diag: list
    chol: jax.Array
    factors: tuple = eqx.field(static=True)


@jax.custom_batching.custom_vmap
def _cholesky(m):
    return jnp.linalg.cholesky(m)


@_cholesky.def_vmap
def _cholesky_one_at_a_time(axis_size, in_batched, m):
    """Under vmap (sweeps), factor the members one after another: jaxlib's batched LAPACK
    potrf (its ParallelBatchMap over the thread pool) stalled inside XLA:CPU's loops here
    (a vmapped 6-step coarse grid run of 2 members: 0.28 s when it ran, over 80 s when it
    stalled; gdb showed the workers waiting in BlockingCounter::Wait under dpotrf)."""
    if not in_batched[0]:
        return _cholesky(m), False
    return lax.map(_cholesky, m), True


def build_hierarchy(a: Stencil) -> Hierarchy:
    """The V-cycle's levels of `a`, built from its values alone (no tangents: a
    preconditioner needs none)."""
    a = lax.stop_gradient(a)
    factors = tuple(coarsening_factors(*a.shape, a.dx, a.dz))
    levels = [a]
    for cx, cz in factors:
        levels.append(coarsen(levels[-1], cx, cz))
    coarse = levels[-1]
    n = coarse.d.size
    eye = jnp.eye(n, dtype=a.d.dtype).reshape((n,) + coarse.shape)
    dense = jax.vmap(coarse.apply)(eye).reshape(n, n)
    chol = _cholesky(dense)
    return Hierarchy(levels=levels, inv_diag=[1.0 / lv.diagonal() for lv in levels], chol=chol, factors=factors)


def v_cycle(h: Hierarchy, r, level: int = 0):
    """One V-cycle for A e = r from e = 0 (symmetric: usable as a CG preconditioner)."""
    a = h.levels[level]
    if level == len(h.factors):
        y = jax.scipy.linalg.cho_solve((h.chol, True), r.reshape(-1))
        return y.reshape(r.shape)
    red, black = _colour_masks(a.shape, r.dtype)
    e = jnp.zeros_like(r)
    for _ in range(SMOOTH_SWEEPS):
        e = _gauss_seidel(a, h.inv_diag[level], e, r, (red, black))
    cx, cz = h.factors[level]
    rc = restrict(r - a.apply(e), cx, cz)
    e = e + prolong(v_cycle(h, rc, level + 1), cx, cz)
    for _ in range(SMOOTH_SWEEPS):
        e = _gauss_seidel(a, h.inv_diag[level], e, r, (black, red))
    return e


def _cosine_matrix(n: int, shift: float, dtype):
    """Orthonormal rows cos(pi (k + shift)(j + 1/2) / n): shift 0 is the DCT-II (the
    eigenvectors of the cell-centred Laplacian with Neumann ends), 1/2 the DCT-IV
    (Neumann at the low end, p = 0 on the face beyond the high end)."""
    k = jnp.arange(n)[:, None] + shift
    c = jnp.cos(jnp.pi * k * (jnp.arange(n)[None, :] + 0.5) / n) * jnp.sqrt(2.0 / n)
    if shift == 0:
        c = c.at[0].multiply(jnp.sqrt(0.5))
    return c.astype(dtype)


def transform_preconditioner(a: Stencil):
    """M r: the full tank's constant-coefficient operator (beta = 1, walls at the sides and
    bottom, p = 0 at the top face) inverted exactly by cosine transforms, in the cells
    that carry an unknown; 1/d in the identity rows (air, solid). Symmetric positive
    definite. The baseline the multigrid V-cycle is measured against: exact for the full
    tank (one iteration), but blind to the free surface and the box, which it sees as
    water. The transforms are dense (n x n) matrices, applied as matmuls."""
    a = lax.stop_gradient(a)
    nx, nz = a.shape
    dtype = a.d.dtype
    cx, cz = _cosine_matrix(nx, 0.0, dtype), _cosine_matrix(nz, 0.5, dtype)
    lam_x = (2 - 2 * jnp.cos(jnp.pi * jnp.arange(nx) / nx)) / a.dx**2
    lam_z = (2 - 2 * jnp.cos(jnp.pi * (jnp.arange(nz) + 0.5) / nz)) / a.dz**2
    inv_lam = (1.0 / (lam_x[:, None] + lam_z[None, :])).astype(dtype)
    faces = (jnp.zeros_like(a.d).at[:-1].add(a.bx).at[1:].add(a.bx)
             + jnp.zeros_like(a.d).at[:, :-1].add(a.bz).at[:, 1:].add(a.bz))
    unknown = (faces > 0).astype(dtype)
    inv_d = (1 - unknown) / jnp.where(a.d > 0, a.d, 1.0)

    def apply(r):
        y = cx.T @ ((cx @ (unknown * r) @ cz.T) * inv_lam) @ cz
        return unknown * y + inv_d * r

    return apply


class SolveInfo(eqx.Module):
    iterations: jax.Array
    residual: jax.Array  # final relative residual |b - A x| / |b|


def pcg(matvec, b, precond, x0, tol, maxiter):
    """Preconditioned CG from x0 to |r| <= tol |b|; returns (x, SolveInfo).

    The loop body applies the preconditioner first (z = M r, then the new direction), so
    one V-cycle is traced, not two (one before the loop and one in it): the same
    iterates, half the preconditioner's code to compile."""
    dot = lambda u, v: jnp.sum(u * v)  # noqa: E731
    bnorm = jnp.sqrt(dot(b, b))
    bnorm = jnp.where(bnorm > 0, bnorm, 1.0)
    r = b - matvec(x0)
    zero = jnp.zeros((), b.dtype)
    state = (x0, r, jnp.zeros_like(b), zero, jnp.asarray(0), jnp.asarray(True))

    def cond(s):
        _, r, _, _, k, alive = s
        return (jnp.sqrt(dot(r, r)) > tol * bnorm) & (k < maxiter) & alive

    def body(s):
        x, r, q, rz, k, _ = s
        z = precond(r)
        rz_new = dot(r, z)
        q = z + jnp.where(rz != 0, rz_new / jnp.where(rz != 0, rz, 1.0), 0.0) * q
        aq = matvec(q)
        qaq = dot(q, aq)
        # breakdown-safe: a residual that underflows (|r|^2 below the smallest normal
        # float, e.g. a warm start decaying for many steps of f = 0) gives 0/0 here
        alpha = jnp.where(qaq > 0, rz_new / jnp.where(qaq > 0, qaq, 1.0), 0.0)
        return (x + alpha * q, r - alpha * aq, q, rz_new, k + 1, rz_new != 0)

    x, r, _, _, k, _ = lax.while_loop(cond, body, state)
    return x, SolveInfo(iterations=k, residual=jnp.sqrt(dot(r, r)) / bnorm)


WARM_START_GAIN_MAX = 1e3  # caps how much a warm start loosens the tangent solves


@partial(jax.jit, static_argnames=("tol", "maxiter", "preconditioner"))
def solve(a: Stencil, f, x0=None, tol: float = 1e-8, maxiter: int = 200, preconditioner: str = "multigrid",
          hierarchy: Hierarchy | None = None):
    """p with A p = f to |f - A p| <= tol |f|; (p, SolveInfo). Differentiable in f and
    in a's coefficients (implicit: the tangent and adjoint are linear solves too).

    A warm start x0 enters as p = x0 + d, A d = f - A x0, with every CG run (primal,
    tangent, adjoint) starting from zero: the tangent solves, started from the primal's
    x0, stopped at a relative residual of the wrong system, and the velocity tangent was
    not divergence-free (a 1e-5 drift of the water-volume tangent in 0.3 s). The residual
    criterion is relative to each solve's own right-hand side, loosened by the warm
    start's gain |f| / |f - A x0| (at most WARM_START_GAIN_MAX), which keeps the primal
    criterion |f - A p| <= tol |f|.
    """
    if preconditioner == "multigrid":
        if hierarchy is None:  # a hierarchy passed in is one of `a` (two solves with one operator share it)
            hierarchy = build_hierarchy(a)
        precond = partial(v_cycle, hierarchy)  # built without tangents (build_hierarchy)
    elif preconditioner == "jacobi":
        inv = lax.stop_gradient(1.0 / a.diagonal())
        precond = lambda r: inv * r  # noqa: E731
    elif preconditioner == "transform":
        precond = transform_preconditioner(a)
    elif preconditioner == "none":
        precond = lambda r: r  # noqa: E731
    else:
        raise ValueError(f"preconditioner = {preconditioner!r}: allowed multigrid, transform, jacobi, none")
    if x0 is None:
        x0, b, gain = jnp.zeros_like(f), f, 1.0
    else:
        x0 = lax.stop_gradient(x0)
        b = f - a.apply(x0)
        gain = lax.stop_gradient(jnp.clip(_norm(f) / jnp.maximum(_norm(b), 1e-300), 1.0, WARM_START_GAIN_MAX))
    rtol = tol * gain

    def _solve(matvec, rhs):
        return pcg(matvec, rhs, precond, jnp.zeros_like(rhs), rtol, maxiter)

    d, info = lax.custom_linear_solve(a.apply, b, _solve, symmetric=True, has_aux=True)
    return x0 + d, info


def _norm(x):
    return jnp.sqrt(jnp.sum(x * x))
