import math

import pytest

import plungerjax as pj
from plungerjax.errors import SceneError
from plungerjax.plan import Plan, speed_bound
from plungerjax.rans.plan import CFL_GRID
from plungerjax.scene import TABLE1, G
from plungerjax.sph.plan import CFL_SPH


def test_paper_preset_is_the_papers_grid():
    p = pj.plan(pj.from_name("L10H10P3"), "rans", resolution="paper")
    assert (p.dx, p.dz, p.nx) == (0.005, 0.0025, 280) and p.length == pytest.approx(1.4)
    assert p.nz % 16 == 0 and p.height >= 0.23 + 0.05  # box top at release + headroom
    assert p.outlet == "radiation" and p.precision == "float32"


@pytest.mark.parametrize("name", TABLE1)
@pytest.mark.parametrize("res", ["coarse", "paper"])
def test_dt_respects_the_a_priori_bounds(name, res):
    s = pj.from_name(name)
    g = pj.plan(s, "rans", resolution=res)
    assert g.dt <= CFL_GRID * min(g.dx, g.dz) / g.u_max * (1 + 1e-12)
    assert g.steps_per_output * g.dt == pytest.approx(0.01)
    assert g.n_steps * g.dt == pytest.approx(2.0) and g.n_outputs == 200
    sph = pj.plan(s, "sph", resolution=res)
    assert sph.dt <= CFL_SPH * sph.h / (sph.c0 + sph.u_max) * (1 + 1e-12)
    assert sph.c0 >= 10 * sph.u_max * (1 - 1e-12)
    # the SPH tank has no outlet: the far-wall reflection reaches no gauge before t_end,
    # the gauge nearest the wall included (a crest of A/h = 0.5 runs at sqrt(1.5 g h))
    c = math.sqrt(G * 1.5 * s.water.depth)
    for x_gauge in s.gauges.x:
        assert (sph.length - s.box.length) + (sph.length - x_gauge) >= c * 2.0


def test_presets_scale_the_spacing():
    s = pj.from_name("L10H10P3")
    c, p, f = (pj.plan(s, "rans", resolution=r) for r in ("coarse", "paper", "fine"))
    assert c.dx == 2 * p.dx == 4 * f.dx and c.dz == 2 * p.dz
    assert pj.plan(s, "sph", resolution="paper").dp == 0.004


def test_speed_bound_is_free_fall_or_long_wave():
    s = pj.from_name("L10H23P3")
    assert speed_bound(s) == pytest.approx(max(1.5 * math.sqrt(2 * G * 0.26), 2 * math.sqrt(G * 0.23)))


def test_plan_is_static_printable_and_round_trips():
    p = pj.plan(pj.from_name("L10H18P3"), "rans", resolution="coarse")
    hash(p)
    assert Plan.from_dict(p.to_dict()) == p
    assert "280" not in p.describe() and "dt =" in p.describe()


def test_bad_switches_and_solvers_are_named():
    s = pj.from_name("L10H18P3")
    with pytest.raises(SceneError, match="turbulence"):
        pj.plan(s, "rans", turbulence="les")
    with pytest.raises(SceneError, match="solver"):
        pj.plan(s, "fem")
    with pytest.raises(SceneError, match="t_end"):
        pj.plan(s, "rans", t_end=-1.0)


def test_snapshots_and_t_end_override():
    s = pj.from_name("L10H10P3", snapshots=(0.2, 0.4))
    p = pj.plan(s, "rans", t_end=0.5)
    assert p.snapshot_outputs == (20, 40) and p.n_outputs == 50


def test_dt_scale_shortens_the_step_and_is_bounded():
    from plungerjax.errors import SimulationDiverged

    scene = pj.from_name("L10H10P3")
    base = pj.plan(scene, "rans", resolution="coarse")
    half = pj.plan(scene, "rans", resolution="coarse", dt_scale=0.5)
    assert half.dt <= 0.5 * base.dt * (1 + 1e-12) and half.dt > 0.4 * base.dt
    assert half.steps_per_output * half.dt == pytest.approx(base.steps_per_output * base.dt)
    for bad in (0.0, -1.0, 11.0):
        with pytest.raises(pj.SceneError, match="dt_scale"):
            pj.plan(scene, "rans", resolution="coarse", dt_scale=bad)
    assert "dt_scale=0.8" in str(SimulationDiverged(9, 0.1, "CFL (per VOF sweep)", 0.52, "<= 0.5", step_limited=True))
    # the advice is relative to the run's own step: a run at dt x 4 is told x 3.2, not 0.8
    assert half.dt_scale == 0.5 and base.dt_scale == 1.0
    assert "dt_scale=3.2" in str(SimulationDiverged(9, 0.1, "CFL (per VOF sweep)", 0.52, "<= 0.5", dt_scale=4.0,
                                                    step_limited=True))
    assert "dt_scale" not in str(SimulationDiverged(9, 0.1, "water particles through a wall", 1, "<= 0"))


@pytest.mark.parametrize("solver", ["rans", "sph", "hydrostatic"])
def test_every_guard_is_typed_and_says_whether_a_shorter_step_relieves_it(solver):
    """The solvers' guards are protocol.Guard records with static limits; the speed and step
    bounds (CFL, Mach, density deviation, force time step) are step-limited, the others
    (walls crossed, lists overfull, the bottom) are not: the advice to shorten the step comes
    from the guard, not from its name's first word."""
    from plungerjax.driver import guard_limits
    from plungerjax.protocol import Guard
    from plungerjax.solver import get_solver

    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, solver, resolution="coarse", t_end=0.01)
    limits = guard_limits(get_solver(solver, scene, plan), scene.params())
    assert limits and all(isinstance(g, Guard) and isinstance(g.limit, float) for g in limits.values())
    limited = {name for name, g in limits.items() if g.step_limited}
    expected = {"rans": {"CFL (per VOF sweep)"}, "hydrostatic": set(),
                "sph": {"Mach number max|v| / c0", "density deviation max|rho/rho0 - 1|",
                        "time step over its force limit dt / (0.25 sqrt(h/|a|max))"}}
    assert limited == expected[solver]


def test_outlet_buffer_crops_the_grid_domain_and_is_bounded():
    scene = pj.from_name("L10H10P3")
    base = pj.plan(scene, "rans", resolution="coarse")
    short = pj.plan(scene, "rans", resolution="coarse", outlet_buffer=0.25)
    assert short.length < base.length - 0.25 and short.length >= max(scene.gauges.x) + 0.25
    assert short.outlet == "radiation"
    with pytest.raises(pj.SceneError, match="outlet_buffer"):
        pj.plan(scene, "rans", resolution="coarse", outlet_buffer=0.0)


def test_u_max_switch_replaces_the_speed_bound():
    scene = pj.from_name("L10H10P3")
    base = pj.plan(scene, "rans", resolution="coarse")
    faster = pj.plan(scene, "rans", resolution="coarse", u_max=2 * base.u_max)
    assert faster.u_max == 2 * base.u_max and faster.dt < 0.6 * base.dt
    with pytest.raises(pj.SceneError, match="u_max"):
        pj.plan(scene, "rans", resolution="coarse", u_max=-1.0)


def test_the_grid_puts_the_box_front_on_a_cell_face():
    """A spacing with L / dx not whole (the front inside a column: 0.51 of the crest
    gauge error against 0.17-0.22 on a face, benchmarks/work_precision.py) is refused,
    naming dx, L / dx and spacings that work; whole counts (also in float-rounded form,
    0.1 / (0.005 * 20/14)) pass, and SPH has no such constraint."""
    scene = pj.from_name("L10H10P3")
    custom = lambda dx: scene.replace(run=scene.run.__class__(resolution="custom", dx=dx, dz=dx / 2, dp=0.004))
    with pytest.raises(SceneError, match=r"dx.*0\.00705.*14\.18 cells must be whole.*dx = 0\.00714286"):
        pj.plan(custom(0.00705), "rans")
    assert pj.plan(custom(0.005 * 20 / 14), "rans").dx == pytest.approx(0.1 / 14)
    assert pj.plan(custom(0.00705), "sph").dp == 0.004
    for L in (0.05, 0.10, 0.15):  # every Table 1 length at both presets
        for res in ("coarse", "paper"):
            pj.plan(pj.from_name(f"L{round(L * 100)}H10P3"), "rans", resolution=res)


def test_a_closed_tank_gets_a_cell_count_multigrid_can_coarsen():
    """A domain that reaches the end wall takes dx = L / n; n is the nearest to L / dx
    whose multigrid hierarchy ends at a level the dense solve takes (<= COARSEST_CELLS):
    the dam break at 1.41 x the paper spacing asked for 85.1 cells (odd: an 85 x 12
    coarsest level, 3.7x slower than the finer paper grid) and now gets 86; spacings
    that coarsen keep their count, and a dx that divides L is kept as asked."""
    from plungerjax import validation as v
    from plungerjax.rans.pressure import COARSEST_CELLS, coarsening_factors

    def planned(dx, dz):
        scene, res = v.with_resolution(v.dam_break_scene(1), (dx, dz))
        return pj.plan(scene, "rans", resolution=res, t_end=0.1)

    p = planned(0.00705, 0.003525)
    assert p.nx == 86 and p.dx == pytest.approx(0.6 / 86)
    nx, nz = p.nx, p.nz
    for cx, cz in coarsening_factors(p.nx, p.nz, p.dx, p.dz):
        nx, nz = nx // cx, nz // cz
    assert nx * nz <= COARSEST_CELLS
    assert planned(0.005, 0.0025).nx == 120 and planned(0.01, 0.005).nx == 60
    assert planned(0.0048, 0.0025).nx == 125  # 0.6 / 125 exactly: odd, coarsest 125 x 16, kept


def test_the_bed_switch_is_a_grid_option():
    scene = pj.from_name("L10H10P3")
    assert pj.plan(scene, "rans", resolution="coarse").bottom == "free-slip"
    assert pj.plan(scene, "rans", resolution="coarse", bottom="smooth-wall").bottom == "smooth-wall"
    with pytest.raises(pj.SceneError, match="bottom = 'smooth-wall'.*free-slip for SPH"):
        pj.plan(scene, "sph", resolution="coarse", bottom="smooth-wall")
    with pytest.raises(pj.SceneError, match="bottom"):
        pj.plan(scene, "rans", resolution="coarse", bottom="rough")
