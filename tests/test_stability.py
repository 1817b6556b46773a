"""Stability (issue 8): the planned time step is inside the stable region with margin, and
a run pushed outside it stops with a clear error, not a wrong answer. The full map is
benchmarks/stability.py."""

import numpy as np
import pytest

import plungerjax as pj
from plungerjax.errors import SimulationDiverged

MARGIN = 1.15  # the planned dt must stay this factor below the CFL guard's limit


@pytest.mark.slow  # 19 tests x 2 s at the coarse grid: 12 min on 2 cores (benchmarks/sweep_speed.py --table1)
def test_planned_dt_has_margin_for_every_table1_test():
    """Coarse grid, 2 s: every Table 1 test completes, and its largest CFL number, scaled
    from the sweep's dt (one per depth, the group's shortest) to the test's own planned
    dt (the CFL number is proportional to dt), stays below 0.5 / MARGIN. Measured
    (2026-12-14): worst L5H6P3 1.19 (a bore in 6 cm of water at 0.31 s) and L10H10P3
    (Case II) 1.30 (the jet from under the box at the stop, 0.36 s)."""
    from plungerjax.sweep import table1_sweep

    for depth, sw in table1_sweep("rans", resolution="coarse", progress=False).items():
        assert not sw.failed, (depth, sw.failed)
        cfl = np.nanmax(np.asarray(sw.result.diagnostics.extra["cfl"]), axis=1)
        for i, name in enumerate(sw.labels):
            own = pj.plan(pj.from_name(name), "rans", resolution="coarse").dt
            margin = 0.5 / (cfl[i] * own / sw.result.plan.dt)
            print(f"{name}: max CFL {cfl[i]:.3f} at dt {sw.result.plan.dt:.3g} s, margin at its own dt {margin:.2f}")
            assert margin >= MARGIN, name


def test_a_step_far_beyond_the_plan_stops_with_the_cause(tmp_path):
    """Case II, coarse grid, dt x 4: the impact's outflow breaks the CFL guard; the run
    stops naming the step, the time and the cause (and the dt hint), and writes no
    results file."""
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "rans", resolution="coarse", t_end=0.3, dt_scale=4.0)
    with pytest.raises(SimulationDiverged, match=r"at step \d+ \(t = [0-9.]+ s\): CFL") as e:
        pj.simulate(scene, "rans", plan=plan, progress=False, out=tmp_path)
    assert "dt_scale" in str(e.value) and 0.078 < e.value.time < 0.3  # after the impact at 0.078 s
    assert not list(tmp_path.glob("*.h5"))


def test_an_sph_step_far_beyond_the_plan_stops_with_the_cause(tmp_path):
    """Case II, coarse SPH, dt x 8: the stability map's first multiple where SPH stops (it
    completes every drop and density up to x 6, an acoustic CFL of 1.2). The impact's
    accelerations break the force limit dt <= 0.25 sqrt(h / |a|) at t = 0.09 s (map:
    1.62); the run stops naming the step, the time and the cause, advises 0.8 of its own
    step (dt_scale 6.4: x 6 is inside the map), and writes no results file. At the planned dt the same run is far inside: it completes (tested elsewhere)."""
    scene = pj.from_name("L10H10P3")
    plan = pj.plan(scene, "sph", resolution="coarse", t_end=0.2, dt_scale=8.0)
    with pytest.raises(SimulationDiverged, match=r"at step \d+ \(t = [0-9.]+ s\): time step over its force limit"
                       ) as e:
        pj.simulate(scene, "sph", plan=plan, progress=False, out=tmp_path)
    assert "dt_scale=6.4" in str(e.value) and 0.07 < e.value.time < 0.2  # the box meets the water at 0.078 s
    assert not list(tmp_path.glob("*.h5"))


@pytest.mark.slow  # ~1 min (coarse grid, 0.8 s); benchmarks/stability.py maps drop x density x dt
def test_planned_dt_has_margin_for_the_densest_box():
    """The map's heaviest box (3000 kg/m^3), dropped from +3 cm (the drop where the
    density's effect on the stop jet was largest: CFL 0.68 at the old planned dt), through
    impact and stop: the largest CFL number stays below 0.5 / MARGIN at the planned dt,
    which the density factor of plan.speed_bound shortens (measured 0.37 predicted)."""
    import dataclasses

    scene = pj.from_name("L10H10P3")
    scene = scene.replace(box=dataclasses.replace(scene.box, density=3000.0))
    plan = pj.plan(scene, "rans", resolution="coarse", t_end=0.8)
    result = pj.simulate(scene, "rans", plan=plan, progress=False)
    cfl = float(np.nanmax(np.asarray(result.diagnostics.extra["cfl"])))
    print(f"\n3000 kg/m^3 box, coarse grid: max CFL {cfl:.3f} at dt {result.plan.dt:.3g} s")
    assert cfl <= 0.5 / MARGIN
