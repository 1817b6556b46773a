"""The particle solver (issue #5): kernels, neighbours, conservation, still water, dam
break, floating box, gauges, gradients, the paper's cases. Coarse spacing, float64."""


import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import plungerjax as pj
from plungerjax import validation as v
from plungerjax.errors import RecordError, SceneError, SimulationDiverged
from plungerjax.scene import Column
from plungerjax.simulate import run
from plungerjax.sph.forces import Constants, continuity, water_sums
from plungerjax.sph.kernels import johnson, line_kernel, wendland
from plungerjax.sph.neighbours import (
    CellGrid,
    brute_force_pairs,
    candidate_pairs,
    candidates,
    listed_pairs,
    pair_list,
    sort_order,
)
from plungerjax.trajectory import Trajectory


# -- kernels ---------------------------------------------------------------------------
@pytest.mark.parametrize("kernel", [johnson, wendland])
def test_kernel_integrates_to_one_and_its_slope_is_its_derivative(kernel):
    h = 0.0052
    r = np.linspace(0.0, 2.0 * h, 200001)
    w, dw = kernel(jnp.asarray(r), h)
    w, dw = np.asarray(w), np.asarray(dw)
    integral = np.sum(0.5 * (w[1:] * r[1:] + w[:-1] * r[:-1]) * np.diff(r)) * 2 * np.pi
    assert abs(integral - 1) < 1e-6
    fd = np.gradient(w, r)
    assert np.max(np.abs(dw[1:-1] - fd[1:-1])) < 1e-6 * np.max(np.abs(dw))
    assert w[-1] == 0 and abs(dw[-1]) < 1e-9 * np.max(np.abs(dw))  # zero at the support edge


LATTICE_XFAIL = pytest.mark.xfail(strict=True, reason="at h = 1.3 dp the lattice sum is 1.050 (Johnson: its cusp "
                                  "at r = 0; within 1% only from h = 2.2 dp) and 1.0105 (Wendland); the sum enters no "
                                  "equation of motion (sph/solver.py)")


@pytest.mark.parametrize("kernel", [pytest.param(johnson, marks=LATTICE_XFAIL),
                                    pytest.param(wendland, marks=LATTICE_XFAIL)])
def test_lattice_sum_of_the_kernel_is_one_in_the_interior(kernel):
    dp = 0.004
    h = pj.plan(pj.from_name("L10H10P3"), "sph").h
    k = np.arange(-5, 6)
    x, z = np.meshgrid(k * dp, k * dp)
    total = float(np.sum(np.asarray(kernel(jnp.asarray(np.hypot(x, z)), h)[0])) * dp * dp)
    print(f"\nlattice sum of V W at h/dp = {h / dp:.2f}: {total:.4f}")
    assert abs(total - 1) < 0.01


def test_lattice_sum_reaches_one_with_a_wider_johnson_kernel():
    """The bias of the Johnson sum is its central cusp, not an error in Eq. 17: at
    h = 2.2 dp the sum is within 1%."""
    dp = 0.004
    k = np.arange(-10, 11)
    x, z = np.meshgrid(k * dp, k * dp)
    total = float(np.sum(np.asarray(johnson(jnp.asarray(np.hypot(x, z)), 2.2 * dp)[0])) * dp * dp)
    assert abs(total - 1) < 0.01


def test_line_kernel_integrates_to_one():
    h = 0.0104
    x = np.linspace(-2 * h, 2 * h, 100001)
    w = np.asarray(line_kernel(jnp.asarray(x), h))
    assert abs(np.trapezoid(w, x) - 1) < 1e-8


# -- neighbours --------------------------------------------------------------------------
def _configurations(rng, support):
    n = 400
    uniform = rng.uniform(0, 10 * support, (n, 2))
    edges = (rng.integers(0, 10, (n, 2)) * support).astype(float)  # exactly on cell edges
    edges[: n // 2] += rng.choice([-1e-12, 0.0, 1e-12], (n // 2, 2))
    cluster = 5 * support + rng.normal(0, 0.4 * support, (n, 2))  # crowded, some outside
    wall = np.column_stack([rng.uniform(0, 10 * support, n), np.where(rng.random(n) < 0.5, -0.25 * support,
                                                                       rng.uniform(0, support, n))])
    return {"uniform": uniform, "cell edges": edges, "cluster": cluster, "wall": wall}


def _sorted_configuration(name, support):
    """A cell grid (windows of 256) over one of `_configurations` and its points sorted by cell."""
    pts = _configurations(np.random.default_rng(7), support)[name]
    grid = CellGrid.covering(0.0, 10 * support, 0.0, 10 * support, support, 256)
    x, z = jnp.asarray(pts[:, 0]), jnp.asarray(pts[:, 1])
    order = sort_order(grid, x, z)
    return grid, x[order], z[order]


@pytest.mark.parametrize("name", ["uniform", "cell edges", "cluster", "wall"])
def test_sorted_cells_find_exactly_the_brute_force_pairs(name):
    support = 0.01
    grid, xs, zs = _sorted_configuration(name, support)
    nb = candidates(grid, xs, zs)
    assert int(nb.occupancy) <= grid.width
    assert candidate_pairs(nb, xs, zs, support) == brute_force_pairs(xs, zs, support)


def test_inactive_particles_are_in_no_pair():
    """The padding of a sweep member: inactive particles sort last, and the candidates
    hold exactly the brute-force pairs among the active ones (as queries the inactive
    have none, and none of them is anybody's candidate), also for boundary queries."""
    support = 0.01
    pts = _configurations(np.random.default_rng(7), support)["uniform"]
    active = np.random.default_rng(1).random(len(pts)) < 0.7
    grid = CellGrid.covering(0.0, 10 * support, 0.0, 10 * support, support, 256)
    x, z, on = jnp.asarray(pts[:, 0]), jnp.asarray(pts[:, 1]), jnp.asarray(active)
    order = sort_order(grid, x, z, on)
    xs, zs, ons = x[order], z[order], np.asarray(on[order])
    assert ons[: active.sum()].all() and not ons[active.sum():].any()
    nb = candidates(grid, xs, zs, active=jnp.asarray(ons))
    n = int(active.sum())
    assert candidate_pairs(nb, xs, zs, support) == brute_force_pairs(xs[:n], zs[:n], support)
    q_on = jnp.asarray(np.arange(len(pts)) % 2 == 0)
    nbb = candidates(grid, xs, zs, x, z, active=jnp.asarray(ons), q_active=q_on)
    idx = np.asarray(nbb.index)
    assert (idx[~np.asarray(q_on)] == -1).all() and idx.max() < n


def test_window_overflow_is_reported_not_silent():
    support = 0.01
    pts = _configurations(np.random.default_rng(7), support)["cluster"]
    grid = CellGrid.covering(0.0, 10 * support, 0.0, 10 * support, support, 8)
    x, z = jnp.asarray(pts[:, 0]), jnp.asarray(pts[:, 1])
    order = sort_order(grid, x, z)
    nb = candidates(grid, x[order], z[order])
    assert int(nb.occupancy) > grid.width  # what the solver's guard compares


@pytest.mark.parametrize("name", ["uniform", "cell edges", "cluster", "wall"])
def test_pair_lists_hold_exactly_the_brute_force_pairs(name):
    """The packed lists (radius below the cell side, as the solver uses them: support
    plus skin) hold the brute-force pairs, and their count is the longest list; a width
    below it is reported by the count, never silently met."""
    support = 0.01
    grid, xs, zs = _sorted_configuration(name, support)
    radius = 0.87 * support
    exact = brute_force_pairs(xs, zs, radius)
    longest = max(np.bincount([i for i, _ in exact], minlength=len(xs)))
    pl = pair_list(grid, xs, zs, radius, int(longest))
    assert listed_pairs(pl) == exact and int(pl.count) == longest
    assert int(pair_list(grid, xs, zs, radius, int(longest) - 1).count) > int(longest) - 1
    with pytest.raises(ValueError, match="exceeds the cells"):
        pair_list(grid, xs, zs, 1.01 * support, 8)


def test_carried_pair_lists_miss_no_pair():
    """Between list builds the solver sums over the lists of the last build: after a
    dam break's first 0.15 s (fast, disordered flow, many builds), the rates from the
    carried lists equal those after a fresh build (the pairs in range are the same; only
    the summation order differs) and the lists were rebuilt at least once."""
    scene = v.dam_break_scene(2)
    solver, plan, params = v.sph_setup(scene, 0.15, "coarse", "float64")
    s, _, _ = run(solver, params, plan, progress=False)
    step = jax.jit(solver.step)
    moved = lambda s: float(jnp.max(jnp.hypot(s.x - s.x_ref, s.z - s.z_ref)))
    for _ in range(200):  # on to the oldest lists: the last state that still sums over them
        nxt = step(s, params)
        if bool(solver.lists_stale(nxt)) and not bool(solver.lists_stale(s)):
            break
        s = nxt
    assert not bool(solver.lists_stale(s)) and moved(s) > 0.4 * solver.skin and 1 < int(s.builds) < int(s.n)
    carried = step(s, params)
    fresh = step(jax.jit(solver.rebuild)(s), params)
    order = jnp.argsort(fresh.pid)[carried.pid]  # fresh, in carried's order
    for name in ("u", "w", "rho"):
        a, b = np.asarray(getattr(carried, name)), np.asarray(getattr(fresh, name))[np.asarray(order)]
        assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, np.max(np.abs(a))), name


def test_vmapped_members_rebuild_their_lists_together_in_a_branch():
    """In a vmapped sweep the rebuild stays a lax.cond (not a select that would rebuild
    at every step): all members rebuild when any member's lists are stale, the others'
    lists stay as they were when none is."""
    scene = v.tank(0.2, 0.05, height=0.1, gauges=(0.1,))
    solver, _, params = v.sph_setup(scene, 0.02)
    s0 = solver.init(params)
    pair = jax.tree_util.tree_map(lambda a: jnp.stack([a, a]), s0)
    jaxpr = str(jax.make_jaxpr(jax.vmap(solver.refresh))(pair))
    assert "cond[" in jaxpr
    moved = eqx.tree_at(lambda q: q.x, pair, pair.x.at[0, 0].add(solver.skin))  # member 0 stale
    after = jax.jit(jax.vmap(solver.refresh))(moved)
    assert [int(b) for b in after.builds] == [int(s0.builds) + 1] * 2
    kept = jax.jit(jax.vmap(solver.refresh))(pair)
    assert [int(b) for b in kept.builds] == [int(s0.builds)] * 2


# -- conservation ------------------------------------------------------------------------
def test_pair_forces_conserve_momentum_to_round_off():
    """A disordered blob of water, no walls, no gravity: sum m a = 0 (Eq. 15 is
    antisymmetric pair by pair, also with the viscosity of Eq. 16)."""
    rng = np.random.default_rng(3)
    dp, h = 0.004, 0.0052
    k = np.arange(20)
    x, z = np.meshgrid(k * dp, k * dp)
    x = x.ravel() + rng.normal(0, 0.1 * dp, x.size)
    z = z.ravel() + rng.normal(0, 0.1 * dp, z.size)
    n = x.size
    rho = 1000 * (1 + rng.uniform(-0.01, 0.01, n))
    u, w = rng.normal(0, 0.3, n), rng.normal(0, 0.3, n)
    mass = 1000 * dp * dp * np.ones(n)
    grid = CellGrid.covering(-0.01, 0.09, -0.01, 0.09, 2 * h, 64)
    order = np.asarray(sort_order(grid, jnp.asarray(x), jnp.asarray(z)))
    a = [jnp.asarray(q[order]) for q in (x, z, u, w, rho, mass)]
    nb = candidates(grid, a[0], a[1])
    k = Constants(h=h, c0=24.0, B=24.0**2 * 1000 / 7, D=5.76, r0=dp, spacing=dp / 2)
    ax, az = water_sums(k, 0.07, *a, nb.index)
    px, pz = float(jnp.sum(a[5] * ax)), float(jnp.sum(a[5] * az))
    scale = float(jnp.sum(a[5] * jnp.abs(ax)))
    assert scale > 1.0 and abs(px) < 1e-12 * scale and abs(pz) < 1e-12 * scale


def test_coincident_particles_exert_no_force_and_no_nan():
    """Two water particles at one point (negative pressure merged such a pair in Case III
    at the paper spacing, float32): finite rates (NaN before r = 0 was excluded), and
    momentum still conserved to round-off."""
    rng = np.random.default_rng(4)
    dp, h = 0.004, 0.0052
    k = np.arange(12)
    x, z = np.meshgrid(k * dp, k * dp)
    x, z = x.ravel() + rng.normal(0, 0.1 * dp, x.size), z.ravel() + rng.normal(0, 0.1 * dp, x.size)
    n = x.size
    rho = 1000 * (1 + rng.uniform(-0.01, 0.01, n))
    u, w, mass = rng.normal(0, 0.3, n), rng.normal(0, 0.3, n), 1000 * dp * dp * np.ones(n)
    grid = CellGrid.covering(-0.01, 0.06, -0.01, 0.06, 2 * h, 64)
    kc = Constants(h=h, c0=24.0, B=24.0**2 * 1000 / 7, D=5.76, r0=dp, spacing=dp / 2)

    def rates(x, z):
        order = np.asarray(sort_order(grid, jnp.asarray(x), jnp.asarray(z)))
        a = [jnp.asarray(q[order]) for q in (x, z, u, w, rho, mass)]
        nb = candidates(grid, a[0], a[1])
        ax, az = water_sums(kc, 0.07, *a, nb.index)
        drho = continuity(kc, *a, nb.index)
        back = np.argsort(order)
        return np.asarray(ax)[back], np.asarray(az)[back], np.asarray(drho)[back]

    i, m = 60, 61
    x2, z2 = x.copy(), z.copy()
    x2[m], z2[m] = x2[i], z2[i]
    ax, az, drho = rates(x2, z2)
    assert np.all(np.isfinite(ax)) and np.all(np.isfinite(az)) and np.all(np.isfinite(drho))
    assert abs(np.sum(mass * ax)) < 1e-12 * np.sum(mass * np.abs(ax))


# -- still water, dam break, floating box ------------------------------------------------------
def test_still_water_settles_and_the_bottom_carries_its_weight():
    out = v.sph_still_water(t_end=1.0)
    print(f"\nSPH still water: {out}")
    assert out["mean_speed"] < 0.01  # of sqrt(g h)
    assert abs(out["bottom_load_error"]) < 0.05  # mean bottom pressure vs rho g h
    assert abs(out["mean_pressure_error"]) < 0.05
    assert out["max_eta"] < 1e-3  # gauges read still water as 0 within 1 mm
    assert out["escaped"] == 0


_DAM = {}


def dam_break(n2, data):
    if n2 not in _DAM:
        _DAM[n2] = v.sph_dam_break(n2, data)
    return _DAM[n2]


@pytest.mark.parametrize("n2", [1, 2])
def test_dam_break_front_against_martin_moyce(n2, reference_data):
    out = dam_break(n2, reference_data)
    print(f"\nSPH dam break n^2 = {n2}: {out}")
    assert out["front_rms"] < 0.10
    assert abs(out["shift_dT"]) < 0.3
    assert out["escaped"] == 0 and abs(out["volume_change"]) < 0.01


RESIDUAL_XFAIL = pytest.mark.xfail(strict=True, reason="a film of water clings to the end wall above the "
                                   "collapsing column (held by negative pressure, WCSPH's tensile instability): "
                                   "max error 0.052 (n^2 = 1) and 0.155 (n^2 = 2) at tau ~ 2.4; Monaghan's (2000) "
                                   "artificial pressure (eps = 0.2) brought n^2 = 2 to 0.079 but the front to 4.7% "
                                   "(measured before the wall dashpot); delta-SPH and Wendland are worse (0.11-0.23)")


@pytest.mark.parametrize("n2", [pytest.param(1, marks=RESIDUAL_XFAIL), pytest.param(2, marks=RESIDUAL_XFAIL)])
def test_dam_break_residual_height(n2, reference_data):
    assert dam_break(n2, reference_data)["height_max_error"] < 0.05


@pytest.mark.slow  # ~30 s; benchmarks/sph_validation.py runs it
def test_floating_box_settles_at_its_archimedes_draft():
    out = v.sph_floating_box(density=500.0, t_end=1.0)
    print(f"\nSPH floating box: {out}")
    assert abs(out["error"]) < 0.05
    assert out["inside_box"] == 0


# -- gradients ---------------------------------------------------------------------------
def test_gauge_misfit_gradient_in_alpha_matches_finite_differences():
    """d(misfit)/d(alpha), dam break n^2 = 1, coarse, float64, 0.15 s, gauge at 0.15 m:
    reverse mode through the checkpointed rollout against central differences, 2%."""
    from plungerjax.simulate import rollout

    scene = v.tank(0.6, 0.0, height=0.4, gauges=(0.15,), column=Column(0.1, 0.1))
    solver, plan, p0 = v.sph_setup(scene, 0.15)

    @jax.jit
    def gauge(alpha):
        _, obs, _ = rollout(solver, p0.replace(alpha=alpha), plan)
        return obs.eta[:, 0]

    target = 0.9 * gauge(p0.alpha)

    def misfit(alpha):
        return jnp.mean((gauge(alpha) - target) ** 2) / 1e-6  # [cm^2]

    ad = float(jax.grad(misfit)(p0.alpha))
    delta = 1e-4
    fd = float(misfit(p0.alpha + delta) - misfit(p0.alpha - delta)) / (2 * delta)
    print(f"\nd misfit / d alpha: reverse {ad:.6g}, central difference {fd:.6g}")
    assert abs(ad) > 1e-3 * float(misfit(p0.alpha)) / 0.07  # nonzero
    assert abs(ad / fd - 1) < 0.02


def test_reverse_mode_keeps_particle_arrays_not_pair_arrays_per_step():
    """The pair sums are recomputed in the backward pass (forces.recomputed_in_reverse):
    what a step keeps for reverse mode is of the order of one (water, list width) array,
    not the ~60 pair-sized intermediates plain reverse mode keeps (measured here: 1.09
    against 64 such arrays, float64)."""
    from plungerjax.simulate import step_residual_bytes

    scene = v.tank(0.6, 0.0, height=0.4, gauges=(0.15,), column=Column(0.1, 0.1))
    solver, _, p0 = v.sph_setup(scene, 0.15)
    pair_array = solver.n_water * solver.list_width * 8
    assert step_residual_bytes(solver, p0) <= 2 * pair_array


# -- the paper's cases, both box modes -------------------------------------------------------
_DYNAMIC = {}
T_END = {"L10H10M3": 0.45, "L10H10P3": 0.45, "L10H18P3": 0.9}  # past each coarse stop time (Case III's
# box, when its film drains, stops at 0.88-0.91 s and in 3 of 5 runs jams: benchmarks/sph_bottom_stop.py)
SLOW = pytest.mark.slow  # beyond CI's budget; run by benchmarks/sph_cases.py --tests


def _case(name, trajectory=None):
    """Float32 (the default precision): these are claims of robustness, not accuracy."""
    scene = pj.from_name(name)
    switches = {"box_motion": "prescribed"} if trajectory is not None else {}
    solver, plan, params = v.sph_setup(scene, T_END[name], "coarse", "float32", trajectory=trajectory, **switches)
    state, obs, _ = run(solver, params, plan, progress=False)
    return scene, plan, solver, state, obs


@pytest.mark.parametrize("name", [pytest.param("L10H10M3", marks=SLOW), "L10H10P3",
                                  pytest.param("L10H18P3", marks=SLOW)])
def test_the_papers_cases_reach_the_bottom_with_a_dynamic_box(name):
    """Cases I-III, coarse: the box falls to the bottom and is held; no water particle
    inside the box or through a wall (the guards would have stopped the run); a wave
    reaches x = 0.40 m; the water volume changes by less than 1%."""
    scene, plan, solver, state, obs = _case(name)
    _DYNAMIC[name] = obs
    assert float(state.body.held) == 1.0 and 0.1 < float(state.body.t_stop) < T_END[name]
    assert 0 < float(state.body.z) < plan.stop_length
    assert float(solver.inside_box(state)) == 0 and float(solver.escaped(state)) == 0
    assert np.max(np.asarray(obs.eta)[:, 0]) > 0.05 * scene.water.depth
    vol = np.asarray(obs.water_volume)
    assert abs(vol[-1] / vol[0] - 1) < 0.01


@SLOW
def test_density_diffusion_drains_the_film_under_the_case_iii_box():
    """The paper's scheme can jam the last 2-3 particle rows under the Case III box (their
    continuity densities are frozen noise: benchmarks/sph_bottom_stop.py, 2 of 5 coarse
    runs reach the bottom); delta-SPH 0.1 smooths that noise, and the box reaches a gap
    below dp well before the paper scheme's fastest member (0.879 s; delta-SPH's five:
    0.647-0.665 s). A member the ensemble did not have (t_end 0.9: another domain, so other
    round-off); the other claims of the dynamic-box test hold too. A claim of the coarse
    spacing only: at the paper's, delta-SPH's box jams too (9.7 mm, docs/paper.md)."""
    scene = pj.from_name("L10H18P3")
    solver, plan, params = v.sph_setup(scene, 0.9, "coarse", "float32", density_diffusion=0.1)
    state, obs, _ = run(solver, params, plan, progress=False)
    assert float(state.body.held) == 1.0 and 0.1 < float(state.body.t_stop) < 0.75
    assert 0 < float(state.body.z) < plan.stop_length
    assert float(solver.inside_box(state)) == 0 and float(solver.escaped(state)) == 0
    vol = np.asarray(obs.water_volume)
    assert abs(vol[-1] / vol[0] - 1) < 0.01


@pytest.mark.parametrize("name", [pytest.param("L10H10M3", marks=SLOW), "L10H10P3",
                                  pytest.param("L10H18P3", marks=SLOW)])
def test_the_papers_cases_with_the_box_prescribed_from_a_trajectory(name, tmp_path):
    """The same cases with the box moved along the dynamic run's trajectory, read back
    from a time,z CSV: the box follows it exactly, nothing penetrates, and the gauges
    agree with the dynamic run (same motion, same water) to a few percent of h."""
    if name not in _DYNAMIC:
        _DYNAMIC[name] = _case(name)[4]
    dyn = _DYNAMIC[name]
    t = np.arange(len(dyn.z)) * 0.01
    path = tmp_path / "trajectory.csv"
    path.write_text("# box bottom from the dynamic run\ntime,z\n" + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(t, np.asarray(dyn.z).astype(float))))
    scene, plan, solver, state, obs = _case(name, trajectory=Trajectory.read(path))
    assert np.max(np.abs(np.asarray(obs.z) - np.asarray(dyn.z))) < 1e-6  # float32 positions
    assert float(solver.inside_box(state)) == 0 and float(solver.escaped(state)) == 0
    assert np.max(np.abs(np.asarray(obs.eta) - np.asarray(dyn.eta))) < 0.1 * scene.water.depth


def test_prescribed_mode_needs_a_trajectory_and_a_good_one():
    scene = pj.from_name("L10H10P3")
    with pytest.raises(SceneError, match="trajectory"):
        v.sph_setup(scene, 0.1, box_motion="prescribed")
    with pytest.raises(RecordError, match="time must increase"):
        Trajectory.from_arrays([0.0, 0.2, 0.1], [0.1, 0.1, 0.1])
    with pytest.raises(RecordError, match="NaN"):
        Trajectory.from_arrays([0.0, 0.1], [0.1, np.nan])
    z, w = Trajectory.from_arrays([0.0, 0.1], [0.13, 0.11]).at(jnp.asarray(0.05))
    assert abs(float(z) - 0.12) < 1e-12 and abs(float(w) + 0.2) < 1e-12
    fall = Trajectory.from_function(lambda t: 0.13 - 0.5 * 9.81 * t * t, 0.1, 1e-3)
    z, w = fall.at(jnp.asarray(0.05))
    assert abs(float(z) - (0.13 - 0.5 * 9.81 * 0.05**2)) < 1e-6 and abs(float(w) + 9.81 * 0.05) < 0.01


def test_a_clustered_start_overflows_the_window_and_the_run_says_so():
    """Water packed far denser than the lattice the window and the lists were sized on:
    the run stops with the neighbour-run or the neighbour-list guard, naming the count
    and the limit."""
    scene = v.tank(0.2, 0.05, height=0.1, gauges=(0.1,))
    solver, plan, params = v.sph_setup(scene, 0.02)
    s0 = solver.init(params)
    squeezed = type(s0)(**{**s0.__dict__, "x": 0.02 + 0.2 * s0.x})
    solver.init = lambda p: squeezed
    with pytest.raises(SimulationDiverged, match=r"neighbour (run|list) .* = \d+, limit <= \d+"):
        run(solver, params, plan, progress=False)


def test_an_interrupted_run_resumes_to_identical_results(tmp_path):
    scene = v.tank(0.2, 0.05, height=0.1, gauges=(0.1,))
    solver, plan, params = v.sph_setup(scene, 0.06, chunk_outputs=2)
    ck = tmp_path / "ck.h5"
    s_full, o_full, _ = run(solver, params, plan, progress=False)
    with pytest.raises(KeyboardInterrupt):
        run(solver, params, plan, progress=False, checkpoint_path=ck, checkpoint_every=1, stop_after_chunks=1)
    s2, o2, _ = run(solver, params, plan, progress=False, checkpoint_path=ck, checkpoint_every=1, resume=True)
    assert np.array_equal(np.asarray(o_full.eta), np.asarray(o2.eta))
    assert np.array_equal(np.asarray(s_full.x), np.asarray(s2.x))
