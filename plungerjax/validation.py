"""Validation cases of both solvers: each runs a scene and returns its numbers.

One home for the checks of the solver issues, so that `tests/` runs them at the
coarse preset and asserts, and `benchmarks/` runs the same code at the
paper preset and records the numbers as JSON. Every function takes the resolution (a
preset name or a (dx, dz) pair) and returns a dict of plain floats.

Reference data (`REFERENCE_DATA`, the package's `data/` folder, whose README gives each
file's source, licence and checksum): Martin & Moyce (1952) dam break fronts and residual
heights; exact solitary-wave profiles and celerities (Clamond & Dutykh's method).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from .plan import plan as make_plan
from .rans.vof import fractions_below
from .scene import Column, Flume, G, Gauges, Scene, Solitary, Water
from .simulate import run
from .solver import get_solver
from .waves import standing_wave_omega

REFERENCE_DATA = Path(__file__).resolve().parent / "data"


def read_reference_csv(path) -> dict:
    """A reference CSV (`REFERENCE_DATA`): `#` provenance lines, a header row, then numbers."""
    lines = [ln for ln in Path(path).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    names = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    out = {}
    for i, n in enumerate(names):
        vals = [r[i] for r in rows]
        try:
            out[n] = np.array([float(v) for v in vals])
        except ValueError:
            out[n] = np.array(vals)
    return out


# -- scenes -----------------------------------------------------------------------------
def tank(length, depth, height=0.2, gauges=(0.05,), column=None, solitary=None, name="tank") -> Scene:
    water = Water(depth=0.0, column=column) if column else Water(depth=depth, solitary=solitary)
    return Scene(name=name, flume=Flume(length=length, height=height), water=water, box=None,
                 gauges=Gauges(x=gauges))


def with_resolution(scene: Scene, resolution):
    """(scene, preset name) for a preset, or the scene with explicit (dx, dz) spacings."""
    if isinstance(resolution, str):
        return scene, resolution
    dx, dz = resolution
    run_settings = dataclasses.replace(scene.run, resolution="custom", dx=dx, dz=dz)
    return scene.replace(run=run_settings), "custom"


def setup(scene, t_end, resolution="coarse", precision="float64", snapshots=(), **switches):
    """(solver, plan, params) of a laminar grid run (turbulence off unless asked)."""
    switches = {"turbulence": "laminar", **switches}
    scene, res = with_resolution(scene, resolution)
    plan = make_plan(scene, "rans", resolution=res, precision=precision, t_end=t_end, **switches)
    plan = plan.replace(snapshot_outputs=tuple(snapshots))
    params = scene.params().astype(plan.dtype)
    return get_solver("rans", scene, plan), plan, params


def start_from(solver, state):
    """Make the solver start from `state` (a displaced surface, a bubble)."""
    solver.init = lambda p, s=state: s
    return solver


def with_surface(solver, state, surface):
    F = fractions_below(surface, solver.x_edges, solver.z_edges, n_sub=32).astype(state.F.dtype)
    return type(state)(**{**state.__dict__, "F": F})


# -- measures ---------------------------------------------------------------------------
def sharpness(F, dx, dz) -> float:
    """Fraction of mixed cells (0 < F < 1) within 1.5 cells of the F = 1/2 contour."""
    pts = []
    for axis in (0, 1):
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


def connected_volume_fraction(F, threshold=1e-6) -> float:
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


def centroid_track(solver, plan, snaps, depth, level=0.5):
    """Position of the wave: the centroid of the elevation above `level` x its maximum
    (a robust tracker for flat crests, where the argmax wanders over the plateau)."""
    xs = []
    for k in sorted(snaps):
        H = np.asarray(snaps[k]["F"]).sum(1) * plan.dz - depth
        w = np.clip(H - level * H.max(), 0.0, None)
        xs.append(float(np.sum(np.asarray(solver.xc) * w) / np.sum(w)))
    return np.array(xs)


def exact_solitary(eps, data_dir, depth=0.1):
    """(eta(x, x0) [m], c [m/s]): the exact Euler solitary wave of A/h = eps (Clamond &
    Dutykh, the `REFERENCE_DATA` table, tabulated at A/h = 0.1 ... 0.5 over |x| <= 10 h),
    cubic (Catmull-Rom) between the table's points, an exponential tail fitted to its
    last 20 points beyond; jnp-traceable."""
    table = read_reference_csv(Path(data_dir) / "solitary_wave_profiles_exact.csv")
    key = f"eta_A{eps:g}"
    if key not in table:
        raise ValueError(f"eps = {eps}: the exact profile table has A/h in "
                         f"{sorted(k[5:] for k in table if k.startswith('eta_A'))}")
    X, E = table["x_over_h"], table[key]
    step, edge = X[1] - X[0], X[-1]
    decay = -np.polyfit(X[-20:], np.log(E[-20:]), 1)[0]

    def eta(x, x0=0.0):
        x = jnp.asarray(x)
        s = (x - x0) / depth
        r = jnp.clip((s - X[0]) / step, 1.0, len(X) - 2.0 - 1e-9)
        i = jnp.floor(r).astype(int)
        t = r - i
        p0, p1, p2, p3 = (jnp.asarray(E)[i + k] for k in (-1, 0, 1, 2))
        inner = p1 + 0.5 * t * (p2 - p0 + t * (2 * p0 - 5 * p1 + 4 * p2 - p3 + t * (3 * (p1 - p2) + p3 - p0)))
        tail = E[-1] * jnp.exp(-decay * (jnp.abs(s) - edge))
        return (depth * jnp.where(jnp.abs(s) < edge - step, inner, tail)).astype(x.dtype)

    return eta, float(exact_celerity(eps, data_dir, depth))  # weakly typed: a float32 run stays float32


def exact_solitary_start(solver, eps, data_dir, depth, crest_x):
    """Make a grid solver start its solitary wave from the exact Euler wave (surface and
    celerity; the potential flow under it as always) instead of Grimshaw's third order."""
    eta, c = exact_solitary(eps, data_dir, depth)
    solver.solitary_profile = lambda params: (lambda x: eta(x, crest_x), c)
    return solver


def amplitude_track(solver, plan, snaps, depth, shape):
    """Per snapshot, the wave's amplitude and crest position: the least-squares fit of
    a shape(x - x0) to the column elevations above half their maximum (shape: the
    wave's profile over its amplitude; x0 searched within two cells of the highest
    column, then within a tenth of a cell; a in closed form). A fit over the whole
    upper half reads through the crest's cell-to-cell VOF noise, which a three-point
    crest (`crest_track`) reads as +-1-2% of A."""
    xc = np.asarray(solver.xc)
    amps, xs = [], []
    for k in sorted(snaps):
        H = np.asarray(snaps[k]["F"]).sum(1) * plan.dz - depth
        i = int(np.argmax(H))
        m = H > 0.5 * H[i]
        best = (xc[i], None)
        for width in (2.0 * plan.dx, 0.1 * plan.dx):
            x0 = best[0] + np.linspace(-width, width, 41)
            S = np.asarray(shape(xc[m][None, :] - x0[:, None]))
            a = (S @ H[m]) / np.sum(S * S, 1)
            j = int(np.argmin(np.sum((H[m][None, :] - a[:, None] * S) ** 2, 1)))
            best = (x0[j], a[j])
        xs.append(best[0])
        amps.append(best[1])
    return np.array(sorted(snaps)) * plan.output_dt, np.array(xs), np.array(amps)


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


# -- the cases --------------------------------------------------------------------------
def still_water(resolution="coarse", precision="float64", t_end=1.0, depth=0.1037, **switches) -> dict:
    """Still water (surface inside a cell): max |u|, max |eta| after t_end, and the
    hydrostatic pressure's largest relative error in the column below 0.9 h."""
    solver, plan, params = setup(tank(0.5, depth), t_end, resolution, precision, **switches)
    plan = plan.replace(snapshot_outputs=(plan.n_outputs,))
    state, obs, snaps = run(solver, params, plan, progress=False)
    p = np.asarray(snaps[plan.n_outputs]["p"])[:, : int(0.9 * depth / plan.dz)]
    z = (np.arange(p.shape[1]) + 0.5) * plan.dz
    exact = 1000 * G * (depth - z)
    return {"max_speed": float(max(jnp.max(jnp.abs(state.u)), jnp.max(jnp.abs(state.w)))),
            "max_eta": float(np.max(np.abs(obs.eta))),
            "hydrostatic_error": float(np.max(np.abs(p / exact[None, :] - 1)))}


def _sloshing(amplitude, t_end, resolution, precision="float64", length=0.4, depth=0.1, snapshots=()):
    solver, plan, params = setup(tank(length, depth), t_end, resolution, precision, snapshots)
    k = np.pi / length
    state = with_surface(solver, solver.init(params), lambda x: depth + amplitude * jnp.cos(k * x))
    return start_from(solver, state), plan, params, k


def standing_wave(resolution="coarse", amplitude=0.002, t_end=2.0) -> dict:
    """First mode of a closed tank: omega over sqrt(g k tanh(k h)), from zero crossings."""
    solver, plan, params, k = _sloshing(amplitude, t_end, resolution)
    _, obs, _ = run(solver, params, plan, progress=False)
    eta = np.asarray(obs.eta[:, 0])
    t = np.arange(eta.size) * plan.output_dt
    s = np.sign(eta)
    i = np.flatnonzero(s[1:] != s[:-1])
    crossings = t[i] - eta[i] * (t[i + 1] - t[i]) / (eta[i + 1] - eta[i])
    omega = 2 * np.pi / (2 * np.mean(np.diff(crossings)))
    return {"omega_ratio": float(omega / standing_wave_omega(k, float(params.depth))), "crossings": int(len(crossings))}


def sloshing(resolution="coarse", amplitude=0.02, t_end=2.0) -> dict:
    """Large sloshing: relative volume change (clipping apart) and VOF sharpness."""
    solver, plan, params, _ = _sloshing(amplitude, t_end, resolution, snapshots=(int(t_end * 100),))
    state, obs, snaps = run(solver, params, plan, progress=False)
    vol = np.asarray(obs.water_volume)
    return {"volume_change": float(vol[-1] / vol[0] - 1), "clipped": float(abs(state.clipped) / vol[0]),
            "sharpness": sharpness(np.asarray(snaps[max(snaps)]["F"]), plan.dx, plan.dz)}


def score_dam_break(times, front, height, n2, data_dir, a=0.1) -> dict:
    """Martin & Moyce (1952): front Z(T) RMS relative error over 0.84 <= T <= 3.33 with
    the best gate-release shift |dT| <= 0.3, and the residual height H(tau) max error
    (tau <= 2.5). front [m] from the end wall and height [m] at the wall, at `times` [s]."""
    n = np.sqrt(n2)
    T = n * np.asarray(times) * np.sqrt(G / a)
    front = np.asarray(front) / a
    ref = read_reference_csv(Path(data_dir) / f"dambreak_martin_moyce1952_n2-{n2}_front.csv")
    m = (ref["T"] >= 0.84) & (ref["T"] <= 3.33)
    shifts = np.linspace(-0.3, 0.3, 61)
    rms = [np.sqrt(np.mean(((np.interp(ref["T"][m] - dT, T, front) - ref["Z"][m]) / ref["Z"][m]) ** 2))
           for dT in shifts]
    best = int(np.argmin(rms))
    refh = read_reference_csv(Path(data_dir) / f"dambreak_martin_moyce1952_n2-{n2}_height.csv")
    mh = refh["tau"] <= 2.5
    Hw = np.asarray(height) / (n2 * a)
    err = np.max(np.abs(np.interp(refh["tau"][mh], np.asarray(times) * np.sqrt(G / a), Hw) - refh["H"][mh]))
    return {"front_rms": float(rms[best]), "shift_dT": float(shifts[best]), "height_max_error": float(err)}


def dam_break_scene(n2, a=0.1) -> Scene:
    return tank(0.6, 0.0, height=0.4, gauges=(0.55,), column=Column(a, n2 * a))


def column_front(heights, dx, dz) -> float:
    """A dam break's front [m from the end wall]: the far face of the last column holding
    half a cell of water (heights: water per column [m], from the wall)."""
    return float((np.flatnonzero(np.asarray(heights) >= 0.5 * dz).max() + 1) * dx)


def front_at_thickness(heights, dx, thickness) -> float:
    """A dam break's front [m from the end wall] where the water last thins to `thickness`
    [m], the column heights (water per column, from the wall) linearly interpolated
    between cell centres. Unlike `column_front`, whose half-a-cell threshold thins as the
    grid is refined (and so reads ever more of a free-slip front's thin tongue), this is
    one physical reading at every spacing, so fronts on different grids converge to one
    answer. 0 where no column is that deep; the tank's length once the last one is."""
    h = np.asarray(heights, float)
    deep = np.flatnonzero(h >= thickness)
    if deep.size == 0:
        return 0.0
    i = int(deep.max())
    if i == h.size - 1:
        return float(h.size * dx)
    return float((i + 0.5 + (h[i] - thickness) / (h[i] - h[i + 1])) * dx)


def dam_break_history(n2, resolution="coarse", a=0.1, precision="float64", **switches):
    """Grid solver on the dam break to T = 3.4: (times [s], column water heights [m]
    (outputs, nx), the last volume fraction field, water volume per output, plan)."""
    t_end = 3.4 / np.sqrt(n2) / np.sqrt(G / a)
    solver, plan, params = setup(dam_break_scene(n2, a), t_end, resolution, precision, chunk_outputs=100, **switches)
    plan = plan.replace(snapshot_outputs=tuple(range(plan.n_outputs + 1)))
    _, obs, snaps = run(solver, params, plan, progress=False)
    times = np.array(sorted(snaps)) * plan.output_dt
    F = np.stack([np.asarray(snaps[k]["F"]) for k in sorted(snaps)])
    return times, F.sum(2) * plan.dz, F[-1], np.asarray(obs.water_volume), plan


def dam_break(n2, data_dir, resolution="coarse", a=0.1, precision="float64", **switches) -> dict:
    """Grid solver on Martin & Moyce (1952) (`score_dam_break`); also the share of water
    connected to the main body and the volume change."""
    times, H, F_last, vol, plan = dam_break_history(n2, resolution, a, precision, **switches)
    front = np.array([column_front(h, plan.dx, plan.dz) for h in H])
    return {**score_dam_break(times, front, H[:, 0], n2, data_dir, a),
            "connected_fraction": connected_volume_fraction(F_last), "volume_change": float(vol[-1] / vol[0] - 1)}


def solitary_scene(eps, flume, gauges, depth=0.1, crest=0.7) -> Scene:
    return tank(flume, depth, height=0.3, gauges=gauges, solitary=Solitary(eps * depth, crest), name="solitary")


def solitary_run(eps, flume, gauges, t_end, resolution="coarse", precision="float64", depth=0.1, crest=0.7,
                 every=2, exact_from=None, **switches):
    """A solitary wave run; exact_from: the data folder to start from the exact wave
    (`exact_solitary_start`), else Grimshaw's."""
    scene = solitary_scene(eps, flume, gauges, depth, crest)
    solver, plan, params = setup(scene, t_end, resolution, precision, chunk_outputs=20, **switches)
    plan = plan.replace(snapshot_outputs=tuple(range(0, plan.n_outputs + 1, every)))
    solver = get_solver("rans", solver.scene, plan)
    if exact_from is not None:
        solver = exact_solitary_start(solver, eps, exact_from, depth, crest)
    state, obs, snaps = run(solver, params, plan, progress=False)
    return solver, plan, obs, snaps


def exact_celerity(eps, data_dir, depth=0.1):
    t = read_reference_csv(Path(data_dir) / "solitary_wave_celerity_exact_vs_theories.csv")
    return float(t["Fr_exact"][np.isclose(t["A_over_h"], eps)][0]) * np.sqrt(G * depth)


def solitary_flume(depths, depth=0.1):
    """(flume length, gauge x) of `solitary` for a travel of `depths` depths."""
    travel = depths * depth
    return 1.6 + travel, (1.0 + travel,)


def solitary(eps, data_dir, resolution="coarse", depths=10.0, precision="float64", **switches) -> dict:
    """A solitary wave of A/h = eps in a flat channel, started from the exact Euler wave
    (`exact_solitary_start`), travelling `depths` depths. Celerity over the exact value
    - 1 (a line fit of the path of the wave's upper-half centroid after 0.15 s). The
    amplitude a(t) from `amplitude_track` (the exact profile fitted to the upper half):
    a at the end over a at the start (crest_ratio), the loss per 10 depths from it,
    a at the end over A - 1 (crest_error), and the RMS of a(t)/A - 1 over the run
    (amplitude_rms_error: the whole history, not one sample; the grid's wave used to
    breathe by 1-2% of A from a start too fast at its surface faces, rans/initial.py, and
    still carries its VOF noise). shape_error: the
    RMS over |x - x0| < 4 h of the surface minus the exact wave at the fitted x0, over A,
    at the end. And the volume change (domain + outflow)."""
    depth = 0.1
    A = eps * depth
    eta, c_exact = exact_solitary(eps, data_dir, depth)
    travel = depths * depth
    solver, plan, obs, snaps = solitary_run(eps, *solitary_flume(depths, depth), travel / c_exact + 0.1,
                                            resolution, precision, exact_from=data_dir, **switches)
    time, x, a = amplitude_track(solver, plan, snaps, depth, lambda s: eta(s) / A)
    m = time > 0.15
    c = np.polyfit(time[m], centroid_track(solver, plan, snaps, depth)[m], 1)[0]
    travelled = (x[-1] - x[0]) / depth
    total = np.asarray(obs.water_volume) + np.asarray(obs.diagnostics["outflow_volume"])
    crest = a[-1] / a[0]
    xc = np.asarray(solver.xc)
    H = np.asarray(snaps[max(snaps)]["F"]).sum(1) * plan.dz - depth
    near = np.abs(xc - x[-1]) < 4 * depth
    shape = np.sqrt(np.mean((H[near] - np.asarray(eta(xc[near], x[-1]))) ** 2)) / A
    return {"celerity_error": float(c / c_exact - 1), "crest_ratio": float(crest),
            "amplitude_loss_per_10_depths": float((1 - crest) * 10 / travelled), "travelled_depths": float(travelled),
            "crest_error": float(a[-1] / A - 1), "amplitude_rms_error": float(np.sqrt(np.mean((a / A - 1) ** 2))),
            "shape_error": float(shape), "volume_change": float(total[-1] / total[0] - 1)}


def outlet_reflection(resolution="coarse", eps=0.3) -> dict:
    """Reflection from the radiation outlet, as a fraction of A: the gauge record of a
    cropped domain with the outlet minus that of a long closed tank (same wave, same grid)."""
    A = eps * 0.1
    open_solver, open_plan, open_obs, _ = solitary_run(eps, 12.0, (1.0,), 2.0, resolution, crest=0.6, every=1000)
    _, _, long_obs, _ = solitary_run(eps, 4.0, (1.0, 3.9), 2.0, resolution, crest=0.6, every=1000)
    diff = np.abs(np.asarray(open_obs.eta[:, 0]) - np.asarray(long_obs.eta[:, 0]))
    total = np.asarray(open_obs.water_volume) + np.asarray(open_obs.diagnostics["outflow_volume"])
    return {"reflection": float(diff.max() / A), "outlet": open_plan.outlet, "domain_length": open_plan.length,
            "volume_change": float(total[-1] / total[0] - 1),
            "outflow_volume": float(open_obs.diagnostics["outflow_volume"][-1])}


def observed_order(spacings, errors) -> list:
    """Observed orders log(e_i / e_{i+1}) / log(h_i / h_{i+1}) between successive grids."""
    e, h = np.abs(np.asarray(errors, float)), np.asarray(spacings, float)
    return [float(np.log(e[i] / e[i + 1]) / np.log(h[i] / h[i + 1])) for i in range(len(e) - 1)]


def solitary_convergence(data_dir, grids, eps=0.3, depths=5.0) -> dict:
    """Grid convergence of the solitary wave (`solitary`, exact start) over grids (dx, dz)
    refined by 2: the amplitude's RMS error over the run (the claim's error), the end
    crest error, the shape and celerity errors, and the observed orders between
    successive grids."""
    runs = [solitary(eps, data_dir, tuple(g), depths=depths) for g in grids]
    h = [g[1] for g in grids]
    out = {"grids": [list(g) for g in grids]}
    for key in ("amplitude_rms_error", "crest_error", "shape_error", "celerity_error"):
        out[key + "s"] = [r[key] for r in runs]
        out["orders_" + key] = observed_order(h, out[key + "s"])
    return out


# -- the particle solver ------------------------------------------------------------------
def sph_setup(scene, t_end, resolution="coarse", precision="float64", trajectory=None, **switches):
    """(solver, plan, params) of an SPH run; resolution: a preset name or the spacing dp [m]."""
    if not isinstance(resolution, str):
        scene = scene.replace(run=dataclasses.replace(scene.run, resolution="custom", dp=float(resolution)))
        resolution = "custom"
    plan = make_plan(scene, "sph", resolution=resolution, precision=precision, t_end=t_end, **switches)
    params = scene.params().astype(plan.dtype)
    return get_solver("sph", scene, plan, trajectory=trajectory), plan, params


def sph_still_water(resolution="coarse", precision="float64", t_end=1.0, depth=0.1, length=0.4, **switches) -> dict:
    """Still water in a closed tank: after t_end, the mean water speed over sqrt(g h); the
    bottom wall's load (the repellent reactions) over rho g h times its length, i.e. the
    mean bottom pressure; the particle pressure against rho g (h - z), summed over all
    water and in the lowest row alone (row-to-row density noise next to a repellent wall:
    reported, see docs/validation.md, "In brief"); the largest |eta| in the last 10 records; escapes."""
    from .sph.forces import pressure

    scene = tank(length, depth, height=0.2, gauges=(0.5 * length,))
    solver, plan, params = sph_setup(scene, t_end, resolution, precision, **switches)
    state, obs, _ = run(solver, params, plan, progress=False)
    x, z = np.asarray(state.x), np.asarray(state.z)
    speed = np.hypot(np.asarray(state.u), np.asarray(state.w))
    p = np.asarray(pressure(state.rho, solver.k.B))
    low = (z < z.min() + 0.5 * plan.dp) & (x > 2 * plan.h) & (x < plan.length - 2 * plan.h)
    exact = 1000.0 * G * (depth - z[low])
    r = jax.jit(lambda s, q: solver.pair_sums(solver.refresh(s), q).r)(state, params)  # one program, not ~80 op by op
    bottom = np.asarray(state.bz) < 0
    load = -float(np.sum(np.asarray(r.fz)[bottom]))
    return {"mean_speed": float(speed.mean() / np.sqrt(G * depth)),
            "lowest_row_pressure_error": float(np.mean(p[low]) / np.mean(exact) - 1),
            "mean_pressure_error": float(np.sum(p) / np.sum(1000.0 * G * np.maximum(depth - z, 0.0)) - 1),
            "bottom_load_error": load / (1000.0 * G * depth * plan.length) - 1,
            "max_eta": float(np.max(np.abs(np.asarray(obs.eta)[-10:]))),
            "escaped": float(solver.escaped(state))}


def _sph_snapshots(solver, plan, params):
    plan = plan.replace(snapshot_outputs=tuple(range(plan.n_outputs + 1)))
    state, obs, snaps = run(solver, params, plan, progress=False)
    return state, obs, [snaps[k] for k in sorted(snaps)], np.array(sorted(snaps)) * plan.output_dt


def sph_dam_break(n2, data_dir, resolution="coarse", a=0.1, precision="float64", **switches) -> dict:
    """SPH on Martin & Moyce (1952) (`score_dam_break`): the front is the farthest water
    particle plus half a spacing (its area's edge); the residual height is the highest
    particle within one spacing of the wall plus half a row."""
    n = np.sqrt(n2)
    t_end = 3.4 / n / np.sqrt(G / a)
    solver, plan, params = sph_setup(dam_break_scene(n2, a), t_end, resolution, precision, **switches)
    state, obs, snaps, times = _sph_snapshots(solver, plan, params)
    row = n2 * a / max(1, round(n2 * a / plan.dp))
    front = np.array([np.max(s["x"]) + 0.5 * plan.dp for s in snaps])
    height = np.array([np.max(np.where(s["x"] < plan.dp, s["z"], 0.0)) + 0.5 * row for s in snaps])
    vol = np.asarray(obs.water_volume)
    return {**score_dam_break(times, front, height, n2, data_dir, a), "volume_change": float(vol[-1] / vol[0] - 1),
            "escaped": float(solver.escaped(state))}


def sph_floating_box(density=500.0, resolution="coarse", t_end=1.5, start=-0.03, precision="float64",
                     flume=0.4) -> dict:
    """A box of `density` (friction 0) released at `start` below the SWL floats: its
    draft (mean water level at x = 0.2 m minus the box bottom, averaged over the last
    third of the run) against Archimedes' rho_b H / rho."""
    from .scene import Box

    scene = Scene(name="floating", flume=Flume(length=flume, height=0.3), water=Water(depth=0.1),
                  box=Box(length=0.1, density=density, friction=0.0, start=start), gauges=Gauges(x=(0.2,)))
    solver, plan, params = sph_setup(scene, t_end, resolution, precision, friction_model="none")
    state, obs, _ = run(solver, params, plan, progress=False)
    tail = slice(2 * len(obs.z) // 3, None)
    level = 0.1 + np.asarray(obs.eta)[tail, 0]
    draft = float(np.mean(level - np.asarray(obs.z)[tail]))
    exact = density * scene.box.height / 1000.0
    return {"draft": draft, "exact": exact, "error": draft / exact - 1,
            "z_range": float(np.ptp(np.asarray(obs.z)[tail])), "inside_box": float(solver.inside_box(state))}
