import jax
import jax.numpy as jnp
import numpy as np
import pytest

from plungerjax.rans.pressure import Stencil, solve


def free_surface_stencil(nx, nz, dx, dz, h, dtype=jnp.float64):
    """A Case II-like operator: water under a crest eta(x), the box in the corner above
    z = 0.08 m, p = 0 half a cell beyond every liquid-air face and at the domain top."""
    X, Z = jnp.meshgrid((jnp.arange(nx) + 0.5) * dx, (jnp.arange(nz) + 0.5) * dz, indexing="ij")
    liquid = (Z < h + 0.04 * jnp.exp(-(((X - 0.3) / 0.1) ** 2))) & ~((X < 0.1) & (Z > 0.08))
    liq = liquid.astype(dtype)
    air = 1 - liq
    nb_x = jnp.zeros_like(liq).at[1:].add(air[:-1]).at[:-1].add(air[1:])
    nb_z = jnp.zeros_like(liq).at[:, 1:].add(air[:, :-1]).at[:, :-1].add(air[:, 1:])
    top = jnp.zeros_like(liq).at[:, -1].set(1.0)
    d = liq * (2 * nb_x / dx**2 + 2 * (nb_z + top) / dz**2) + air / dx**2
    return Stencil(bx=liq[1:] * liq[:-1], bz=liq[:, 1:] * liq[:, :-1], d=d, dx=dx, dz=dz), liq


def dense(a):
    n = a.d.size
    return np.asarray(jax.vmap(a.apply)(jnp.eye(n).reshape((n,) + a.shape)).reshape(n, n))


def random_stencil(key, nx=24, nz=16):
    k1, k2, k3 = jax.random.split(key, 3)
    bx = jax.random.uniform(k1, (nx - 1, nz), minval=0.1, maxval=2.0)
    bz = jax.random.uniform(k2, (nx, nz - 1), minval=0.1, maxval=2.0)
    d = jnp.zeros((nx, nz)).at[:, -1].set(2.0 / 0.01**2) * jax.random.uniform(k3, (nx, nz), minval=0.5, maxval=1.5)
    return Stencil(bx=bx, bz=bz, d=d, dx=0.02, dz=0.01)


def test_operator_is_symmetric_positive_definite():
    m = dense(random_stencil(jax.random.PRNGKey(1)))
    assert np.allclose(m, m.T, rtol=1e-13, atol=0)
    assert np.linalg.eigvalsh(m).min() > 0


@pytest.mark.parametrize("pc", ["multigrid", "transform", "jacobi", "none"])
def test_pcg_matches_a_dense_solve(pc):
    a = random_stencil(jax.random.PRNGKey(2))
    f = jax.random.normal(jax.random.PRNGKey(3), a.shape)
    p, info = solve(a, f, tol=1e-12, maxiter=2000, preconditioner=pc)
    ref = np.linalg.solve(dense(a), np.asarray(f).ravel()).reshape(a.shape)
    assert np.max(np.abs(np.asarray(p) - ref)) < 1e-9 * np.max(np.abs(ref))
    assert float(info.residual) <= 1e-12


def test_multigrid_iterations_on_the_papers_grid():
    """280 x 160, dz = dx/2, free surface and box: few iterations to 1e-8 (docs/design.md, choice 3: 9-12)."""
    a, liq = free_surface_stencil(280, 160, 0.005, 0.0025, 0.10)
    its = []
    for k in range(3):
        f = liq * jax.random.normal(jax.random.PRNGKey(k), liq.shape)
        p, info = solve(a, f, tol=1e-8, maxiter=500)
        its.append(int(info.iterations))
        assert float(jnp.linalg.norm(a.apply(p) - f) / jnp.linalg.norm(f)) <= 1e-8
    _, jac = solve(a, f, tol=1e-8, maxiter=5000, preconditioner="jacobi")
    print(f"\nMG-PCG iterations to 1e-8 at 280x160: mean {np.mean(its):.1f}, max {max(its)}; "
          f"Jacobi-PCG {int(jac.iterations)}")
    assert max(its) <= 15 and int(jac.iterations) > 20 * max(its)


def full_tank_stencil(nx, nz, dx, dz, dtype=jnp.float64):
    """The constant-coefficient operator: water everywhere, walls, p = 0 at the top face."""
    d = jnp.zeros((nx, nz), dtype).at[:, -1].set(2.0 / dz**2)
    return Stencil(bx=jnp.ones((nx - 1, nz), dtype), bz=jnp.ones((nx, nz - 1), dtype), d=d, dx=dx, dz=dz)


def test_transform_preconditioner_is_the_full_tanks_inverse():
    """The cosine transforms invert the full tank's operator: CG converges in one
    iteration; with a free surface (the air cells' identity rows) it needs many more
    than the multigrid V-cycle (docs/design.md, choice 3: 56 against 9-12 on 280 x 160)."""
    a = full_tank_stencil(280, 160, 0.005, 0.0025)
    f = jax.random.normal(jax.random.PRNGKey(11), a.shape)
    p, info = solve(a, f, tol=1e-10, preconditioner="transform")
    assert int(info.iterations) == 1
    assert float(jnp.linalg.norm(a.apply(p) - f) / jnp.linalg.norm(f)) <= 1e-10
    fs, liq = free_surface_stencil(280, 160, 0.005, 0.0025, 0.10)
    g = liq * f
    _, tr = solve(fs, g, tol=1e-8, maxiter=1000, preconditioner="transform")
    _, mg = solve(fs, g, tol=1e-8, maxiter=1000)
    assert int(tr.iterations) > 3 * int(mg.iterations) and float(tr.residual) <= 1e-8


def test_float32_solution_against_float64():
    a64, liq = free_surface_stencil(280, 160, 0.005, 0.0025, 0.10)
    a32, _ = free_surface_stencil(280, 160, 0.005, 0.0025, 0.10, dtype=jnp.float32)
    f = liq * jax.random.normal(jax.random.PRNGKey(7), liq.shape)
    p64, _ = solve(a64, f, tol=1e-12)
    p32, _ = solve(a32, f.astype(jnp.float32), tol=1e-6)
    err = float(jnp.linalg.norm(p32.astype(jnp.float64) - p64) / jnp.linalg.norm(p64))
    assert err <= 1e-6


def test_second_order_against_a_manufactured_solution():
    """p = cos(pi x/L) cos(pi z/(2H)): Neumann walls and bottom, p = 0 at the top."""
    errs, hs = [], []
    for n in (16, 32, 64):
        L, H = 1.0, 0.5
        nx, nz = n, n
        dx, dz = L / nx, H / nz
        X, Z = jnp.meshgrid((jnp.arange(nx) + 0.5) * dx, (jnp.arange(nz) + 0.5) * dz, indexing="ij")
        exact = jnp.cos(jnp.pi * X / L) * jnp.cos(jnp.pi * Z / (2 * H))
        f = (jnp.pi**2 / L**2 + jnp.pi**2 / (4 * H**2)) * exact
        d = jnp.zeros((nx, nz)).at[:, -1].set(2.0 / dz**2)
        a = Stencil(bx=jnp.ones((nx - 1, nz)), bz=jnp.ones((nx, nz - 1)), d=d, dx=dx, dz=dz)
        p, _ = solve(a, f, tol=1e-12)
        errs.append(float(jnp.max(jnp.abs(p - exact))))
        hs.append(dx)
    order = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert order > 1.9, (errs, order)


def test_gradients_match_finite_differences():
    a = random_stencil(jax.random.PRNGKey(4), nx=12, nz=8)
    f = jax.random.normal(jax.random.PRNGKey(5), a.shape)
    w = jax.random.normal(jax.random.PRNGKey(6), a.shape)

    def loss(f, scale):
        s = Stencil(bx=a.bx * scale, bz=a.bz, d=a.d, dx=a.dx, dz=a.dz)
        return jnp.sum(w * solve(s, f, tol=1e-13)[0])

    gf, gs = jax.grad(loss, argnums=(0, 1))(f, 1.3)
    e = jnp.zeros_like(f).at[3, 2].set(1.0)
    h = 1e-6
    fd_f = (loss(f + h * e, 1.3) - loss(f - h * e, 1.3)) / (2 * h)
    fd_s = (loss(f, 1.3 + h) - loss(f, 1.3 - h)) / (2 * h)
    assert float(gf[3, 2]) == pytest.approx(float(fd_f), rel=1e-6)
    assert float(gs) == pytest.approx(float(fd_s), rel=1e-6) and abs(float(gs)) > 0


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_warm_started_solves_of_a_zero_rhs_stay_finite(dtype):
    """The box-velocity response of a box that has left the water: f = 0 for many steps,
    each solve warm-started from the last. The warm start decays by the tolerance each
    step until |r|^2 underflows; CG then divided 0 by 0 (a light box went NaN 12 steps
    after bouncing out, float64; sooner in float32). Now it stops at zero."""
    jax.config.update("jax_enable_x64", True)
    a, liq = free_surface_stencil(48, 32, 0.01, 0.005, 0.1, dtype)
    tol = 1e-10 if dtype == jnp.float64 else 1e-6
    x = jax.random.normal(jax.random.PRNGKey(0), a.shape, dtype) * liq
    f = jnp.zeros(a.shape, dtype)
    for _ in range(60):
        x, _ = solve(a, f, x0=x, tol=tol, maxiter=200)
        assert bool(jnp.all(jnp.isfinite(x)))
    assert float(jnp.max(jnp.abs(x))) < 1e3 * float(jnp.sqrt(jnp.finfo(dtype).tiny))  # decayed to the underflow floor
