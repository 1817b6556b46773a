"""The grid solver without the box: still water, hydrostatics, waves, dam break, VOF."""

import jax.numpy as jnp
import numpy as np
import pytest
from conftest import read_shared_csv

import plungerjax as pj
from plungerjax.rans.vof import fractions_below
from plungerjax.scene import Column, G
from plungerjax.simulate import run
from plungerjax.solver import get_solver


def tank(length, depth, height=0.2, gauges=(0.05,), column=None):
    water = pj.Water(depth=0.0, column=column) if column else pj.Water(depth=depth)
    return pj.Scene(name="tank", flume=pj.Flume(length=length, height=height), water=water, box=None,
                    gauges=pj.Gauges(x=gauges))


def make(scene, t_end, resolution="coarse", snapshots=(), **kw):
    kw = {"turbulence": "laminar", **kw}
    plan = pj.plan(scene, "rans", resolution=resolution, precision="float64", t_end=t_end, **kw)
    plan = plan.replace(snapshot_outputs=tuple(snapshots))
    return get_solver("rans", scene, plan), plan, scene.params().astype(jnp.float64)


def with_surface(solver, state, surface):
    F = fractions_below(surface, solver.x_edges, solver.z_edges, n_sub=32).astype(state.F.dtype)
    return type(state)(**{**state.__dict__, "F": F})


def test_still_water_stays_still_and_is_hydrostatic():
    scene = tank(0.5, 0.1037)  # a surface inside a cell
    solver, plan, params = make(scene, 1.0, snapshots=(100,))
    state, obs, snaps = run(solver, params, plan, progress=False)
    assert float(jnp.max(jnp.abs(state.u))) < 1e-6 and float(jnp.max(jnp.abs(state.w))) < 1e-6
    assert np.max(np.abs(obs.eta)) < 1e-6
    p = np.asarray(snaps[100]["p"])[:, : int(0.09 / plan.dz)]
    z = (np.arange(p.shape[1]) + 0.5) * plan.dz
    exact = 1000 * G * (0.1037 - z)
    assert np.max(np.abs(p / exact[None, :] - 1)) < 0.005


def _sloshing(amplitude, t_end, length=0.4, depth=0.1, snapshots=()):
    scene = tank(length, depth, gauges=(0.05,))
    solver, plan, params = make(scene, t_end, snapshots=snapshots)
    k = np.pi / length
    state = with_surface(solver, solver.init(params), lambda x: depth + amplitude * jnp.cos(k * x))
    solver.init = lambda p, s=state: s  # start from the displaced surface
    return solver, plan, params, k


def test_standing_wave_frequency():
    """First mode of a closed tank: omega^2 = g k tanh(k h) within 1%."""
    solver, plan, params, k = _sloshing(0.002, 2.0)
    _, obs, _ = run(solver, params, plan, progress=False)
    eta = np.asarray(obs.eta[:, 0])
    t = np.arange(eta.size) * plan.output_dt
    s = np.sign(eta)
    i = np.flatnonzero(s[1:] != s[:-1])
    crossings = t[i] - eta[i] * (t[i + 1] - t[i]) / (eta[i + 1] - eta[i])
    period = 2 * np.mean(np.diff(crossings))
    omega = 2 * np.pi / period
    exact = np.sqrt(G * k * np.tanh(k * 0.1))
    assert len(crossings) >= 4
    assert abs(omega / exact - 1) < 0.01, (omega, exact)


def test_sloshing_conserves_volume_and_stays_sharp():
    solver, plan, params, _ = _sloshing(0.02, 2.0, snapshots=(200,))
    state, obs, snaps = run(solver, params, plan, progress=False)
    vol = np.asarray(obs.water_volume)
    clipped = float(state.clipped)
    assert abs(vol[-1] / vol[0] - 1) < 1e-6
    assert abs(clipped) / vol[0] < 1e-6  # reported apart
    assert sharpness(np.asarray(snaps[200]["F"]), plan.dx, plan.dz) >= 0.95


def sharpness(F, dx, dz):
    """Fraction of mixed cells (0 < F < 1) within 1.5 cells of the F = 1/2 contour."""
    pts = []
    for axis, h in ((0, dx), (1, dz)):
        a = np.take(F, np.arange(F.shape[axis] - 1), axis)
        b = np.take(F, np.arange(1, F.shape[axis]), axis)
        i, j = np.nonzero((a - 0.5) * (b - 0.5) < 0)
        frac = (0.5 - a[i, j]) / (b[i, j] - a[i, j])
        x = (i + 0.5 + (frac if axis == 0 else 0)) * dx
        z = (j + 0.5 + (frac if axis == 1 else 0)) * dz
        pts.append(np.column_stack([x, z]))
    pts = np.concatenate(pts)
    mi, mj = np.nonzero((F > 1e-6) & (F < 1 - 1e-6))
    cells = np.column_stack([(mi + 0.5) * dx, (mj + 0.5) * dz])
    d = np.sqrt((((cells[:, None, :] - pts[None, :, :]) / np.array([dx, dz])) ** 2).sum(-1)).min(1)
    return float(np.mean(d <= 1.5))


def connected_volume_fraction(F, threshold=1e-6):
    """Share of the water volume in cells connected (4-neighbours) to the largest body."""
    wet = F > threshold
    label = -np.ones(F.shape, int)
    sizes = []
    for start in zip(*np.nonzero(wet)):
        if label[start] >= 0:
            continue
        stack, lab, vol = [start], len(sizes), 0.0
        label[start] = lab
        while stack:
            i, j = stack.pop()
            vol += F[i, j]
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if 0 <= a < F.shape[0] and 0 <= b < F.shape[1] and wet[a, b] and label[a, b] < 0:
                    label[a, b] = lab
                    stack.append((a, b))
        sizes.append(vol)
    return max(sizes) / sum(sizes)


@pytest.mark.parametrize("n2", [1, 2])
def test_dam_break_against_martin_moyce(shared_data, n2):
    """Front Z(T) RMS error <= 10% at the coarse preset (fitted gate shift |dT| <= 0.3);
    residual height H(tau) within 0.05; no flotsam; volume conserved."""
    a = 0.1
    n = np.sqrt(n2)
    scene = tank(0.6, 0.0, height=0.4, gauges=(0.55,), column=Column(a, n2 * a))
    t_end = 3.4 / n / np.sqrt(G / a)
    solver, plan, params = make(scene, t_end, chunk_outputs=100)
    plan = plan.replace(snapshot_outputs=tuple(range(plan.n_outputs + 1)))
    solver, _, _ = get_solver("rans", scene, plan), None, None
    state, obs, snaps = run(solver, params, plan, progress=False)
    times = np.array(sorted(snaps)) * plan.output_dt
    F = np.stack([np.asarray(snaps[k]["F"]) for k in sorted(snaps)])
    H = F.sum(2) * plan.dz
    front = np.array([(np.flatnonzero(h >= 0.5 * plan.dz).max() + 1) * plan.dx for h in H]) / a
    T = n * times * np.sqrt(G / a)
    ref = read_shared_csv(shared_data / f"dambreak_martin_moyce1952_n2-{n2}_front.csv")
    m = (ref["T"] >= 0.84) & (ref["T"] <= 3.33)
    shifts = np.linspace(-0.3, 0.3, 61)
    rms = [np.sqrt(np.mean(((np.interp(ref["T"][m] - dT, T, front) - ref["Z"][m]) / ref["Z"][m]) ** 2))
           for dT in shifts]
    best = int(np.argmin(rms))
    print(f"\ndam break n^2={n2}: front RMS {rms[best]:.3f} at dT = {shifts[best]:+.2f}")
    assert rms[best] < 0.10
    refh = read_shared_csv(shared_data / f"dambreak_martin_moyce1952_n2-{n2}_height.csv")
    mh = refh["tau"] <= 2.5
    Hw = H[:, 0] / (n2 * a)
    assert np.max(np.abs(np.interp(refh["tau"][mh], times * np.sqrt(G / a), Hw) - refh["H"][mh])) < 0.05
    assert connected_volume_fraction(F[-1]) > 0.999
    vol = np.asarray(obs.water_volume)
    assert abs(vol[-1] / vol[0] - 1) < 1e-6


def solitary_run(eps, flume, gauges, t_end, resolution="coarse", depth=0.1, crest=0.7, every=2):
    scene = pj.Scene(name="solitary", flume=pj.Flume(length=flume, height=0.3),
                     water=pj.Water(depth=depth, solitary=pj.scene.Solitary(eps * depth, crest)), box=None,
                     gauges=pj.Gauges(x=gauges))
    solver, plan, params = make(scene, t_end, resolution=resolution, chunk_outputs=20)
    plan = plan.replace(snapshot_outputs=tuple(range(0, plan.n_outputs + 1, every)))
    solver = get_solver("rans", scene, plan)
    state, obs, snaps = run(solver, params, plan, progress=False)
    return solver, plan, obs, snaps


def crest_track(solver, plan, snaps, depth):
    """Crest position and height from the column heights (parabola through the top 3)."""
    xs, hs = [], []
    for k in sorted(snaps):
        H = np.asarray(snaps[k]["F"]).sum(1) * plan.dz - depth
        i = int(np.argmax(H))
        y0, y1, y2 = H[i - 1], H[i], H[i + 1]
        d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
        xs.append(float(solver.xc[i]) + d * plan.dx)
        hs.append(y1 - 0.25 * (y0 - y2) * d)
    return np.array(sorted(snaps)) * plan.output_dt, np.array(xs), np.array(hs)


def test_solitary_wave_celerity_and_amplitude(shared_data):
    """A/h = 0.3 over 10 depths: celerity within 1% of the exact Euler value, crest kept
    within 3% (the coarse grid; benchmarks/ runs the paper grid)."""
    t = read_shared_csv(shared_data / "solitary_wave_celerity_exact_vs_theories.csv")
    c_exact = float(t["Fr_exact"][np.isclose(t["A_over_h"], 0.3)][0]) * np.sqrt(G * 0.1)
    solver, plan, obs, snaps = solitary_run(0.3, 2.6, (2.0,), 1.0 / c_exact + 0.1)
    time, x, a = crest_track(solver, plan, snaps, 0.1)
    m = time > 0.15
    c = np.polyfit(time[m], x[m], 1)[0]
    travelled = (x[-1] - x[0]) / 0.1
    print(f"\nsolitary A/h=0.3 coarse: c/c_exact - 1 = {c / c_exact - 1:+.4f}, crest {a[-1] / a[0]:.4f} "
          f"after {travelled:.1f} depths")
    assert travelled >= 10
    assert abs(c / c_exact - 1) < 0.01
    assert abs(a[-1] / a[0] - 1) < 0.03
    total = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics["outflow_volume"])
    assert abs(total[-1] / total[0] - 1) < 1e-6


def test_outlet_passes_a_solitary_wave():
    """Reflection from the radiation outlet under 3% of A: the gauge record of a cropped
    domain with the outlet minus that of a long closed tank (same wave, same grid)."""
    open_solver, open_plan, open_obs, _ = solitary_run(0.3, 12.0, (1.0,), 2.0, crest=0.6, every=1000)
    assert open_plan.outlet == "radiation" and open_plan.length < 1.7
    _, _, long_obs, _ = solitary_run(0.3, 4.0, (1.0, 3.9), 2.0, crest=0.6, every=1000)
    diff = np.abs(np.asarray(open_obs.eta[:, 0]) - np.asarray(long_obs.eta[:, 0]))
    print(f"\noutlet reflection: {diff.max() / 0.03:.4f} of A")
    assert diff.max() < 0.03 * 0.03
    total = np.asarray(open_obs.water_volume) + np.asarray(open_obs.diagnostics["outflow_volume"])
    assert abs(total[-1] / total[0] - 1) < 1e-6
    assert float(open_obs.diagnostics["outflow_volume"][-1]) > 0.9 * 0.03 * 0.1 * 1.37  # the wave's mass left


def test_vented_air_is_connected_to_the_atmosphere():
    """Flood fill: a bubble is enclosed, air reaching the top through a channel is vented,
    and a closed face (the box) cuts the connection."""
    from plungerjax.rans.freesurface import vented

    air = np.ones((12, 10), bool)
    air[:, :5] = False
    air[3:6, 1:3] = True  # bubble
    air[8, 2:5] = True  # a channel from the surface down...
    air[8:11, 1] = True  # ...and along the bottom
    v = np.asarray(vented(jnp.asarray(air)))
    assert v[:, 5:].all() and not v[3:6, 1:3].any()
    assert v[8, 2:5].all() and v[8:11, 1].all()
    Az = np.ones((12, 11))
    Az[8, 5] = 0.0  # close the channel's mouth
    v = np.asarray(vented(jnp.asarray(air), Az=jnp.asarray(Az)))
    assert not v[8, 2:5].any() and not v[8:11, 1].any()


def test_a_trapped_bubble_keeps_its_volume_and_the_water_stays_still():
    """Air enclosed by water carries the water's pressure (freesurface.py): still water
    with a bubble stays still. Held at p = 0, the bubble would suck the water in."""
    scene = tank(0.3, 0.1)
    solver, plan, params = make(scene, 0.3)
    state = solver.init(params)
    i0, j0 = int(0.1 / plan.dx), int(0.04 / plan.dz)
    F = state.F.at[i0:i0 + 3, j0:j0 + 4].set(0.0)
    solver.init = lambda p, s=type(state)(**{**state.__dict__, "F": F}): s
    state, obs, _ = run(solver, params, plan, progress=False)
    assert float(jnp.max(jnp.abs(state.u))) < 1e-6 and float(jnp.max(jnp.abs(state.w))) < 1e-6
    assert abs(float(jnp.sum(state.F[i0:i0 + 3, j0:j0 + 4]))) < 1e-9  # the void is still empty
