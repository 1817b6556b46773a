"""Sweeps: many members of one scene as one vmapped computation, sharded over devices.

`sweep(scene, solver, start=[...], depth=[...], ...)` runs the product (or, with
`mode="zip"`, the zip) of the values given for the swept parameters:

    start     drop height: initial box bottom above the still-water level [m] (alias drop_height)
    friction  box-wall friction coefficient mu [-]                           (alias mu)
    alpha     SPH artificial viscosity alpha (Eq. 16) [-]
    density   box density rho_b [kg m^-3]
    depth     still-water depth h [m]
    length    box length L [m] (alias box_length)

All members share one plan, the *envelope*: the domain of the scene with the largest depth,
start and box length, the tallest (and, for SPH, longest) of them all, planned for the
largest of the members' speed bounds (so the shortest of their dt). A member therefore equals a single run
of its parameters with that plan (tests/test_sweep.py: to 1e-10 in float64), not a run
with its own, longer dt. Sweeps whose members differ a lot in speed bound are better split
into several sweeps: `table1_sweep` runs one per water depth.

Geometry per member. Grid: the same cells, a different fill (depth) and cut-cell
footprint (length, rans/box.py: traced in params.length). SPH: each member's particles
(its water lattice, its box) are laid out on the host and padded to the largest counts
with inactive particles (mass 0, in no cell, no candidates, never moved: sph/solver.py
`Layout`, sph/neighbours.py), so the members are one static shape.

Members run in batches (`batch_size`, default: what fits `memory_budget`); the batch axis
is sharded over `jax.devices()` (`jax.sharding`, one mesh axis "sweep"); with several
hosts, call `jax.distributed.initialize()` first and the same code spans them. Time
advances in jitted, vmapped chunks, so the progress bar and the guards work as in a
single run. A member that breaks a guard is reported with its parameters and the step,
time and cause; `on_failure="mark"` keeps the others (the failed ones are listed in
`SweepResult.failed` and masked to NaN in the arrays, never silently).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from pathlib import Path

import equinox as eqx
import h5py
import jax
import jax.numpy as jnp
import numpy as np

from .driver import check_guards, chunk_program, chunks, guard_limits, record
from .errors import SceneError, SimulationDiverged, SweepMemberFailed
from .io import Result, atomic_path, write_result_into
from .params import Params
from .progress import ProgressBar
from .simulate import state_bytes

AXES = ("start", "friction", "alpha", "density", "depth", "length")
ALIASES = {"drop_height": "start", "mu": "friction", "box_length": "length"}
UNITS = {"start": "m", "friction": "1", "alpha": "1", "density": "kg m^-3", "depth": "m", "length": "m"}
POSITIVE = ("density", "depth", "length")
MEMORY_BUDGET = 4 * 2**30  # [bytes] per batch, default
WORK_FACTOR = 24  # live arrays of a step over the state size (measured: see batch_size)


class SweepResult(eqx.Module):
    """A sweep: `result` is a `Result` whose series have a leading sweep axis;
    `values[name]` holds each member's value of each swept parameter; `failed` maps a
    member index to the reason it stopped (its series are NaN)."""

    result: Result
    values: dict
    failed: dict = eqx.field(static=True, default_factory=dict)
    labels: tuple = eqx.field(static=True, default=())  # optional member names (Table 1 tests)
    devices: int = eqx.field(static=True, default=1)  # devices the batches were sharded over

    @property
    def n(self) -> int:
        return len(next(iter(self.values.values())))


def canonical_axes(axes: dict) -> dict:
    """{name: 1-D float array}, aliases resolved; errors name the axis and the allowed set."""
    out = {}
    for name, vals in axes.items():
        key = ALIASES.get(name, name)
        if key not in AXES:
            raise SceneError("sweep axis", name, f"one of {', '.join(AXES + tuple(ALIASES))}")
        if key in out:
            raise SceneError("sweep axis", name, f"given once ({key} is also given)")
        v = np.atleast_1d(np.asarray(vals, float))
        if v.ndim != 1 or v.size == 0:
            raise SceneError(f"sweep.{key}", vals, "a non-empty list of numbers")
        if not np.all(np.isfinite(v)):
            raise SceneError(f"sweep.{key}", list(v), "finite numbers")
        bad = v[v <= 0] if key in POSITIVE else v[v < 0] if key in ("friction", "alpha") else v[:0]
        if bad.size:
            raise SceneError(f"sweep.{key}", float(bad[0]), "> 0" if key in POSITIVE else ">= 0")
        out[key] = v
    if not out:
        raise SceneError("sweep axes", "none", f"at least one of {', '.join(AXES)}")
    return out


def members(axes: dict, mode: str = "product") -> dict:
    """The members' values, {name: (n,)}: the Cartesian product or the zip of the axes."""
    names = list(axes)
    if mode == "product":
        rows = list(itertools.product(*(axes[n] for n in names)))
        return {n: np.array([r[i] for r in rows]) for i, n in enumerate(names)}
    if mode == "zip":
        sizes = {n: len(axes[n]) for n in names}
        if len(set(sizes.values())) != 1:
            raise SceneError("sweep (mode='zip')", sizes, "axes of equal length")
        return {n: np.asarray(axes[n]) for n in names}
    raise SceneError("sweep mode", mode, "'product' or 'zip'")


GEOMETRY = ("depth", "start", "length")  # the axes that change a member's scene


def member_scene(scene, depth=None, start=None, length=None):
    """`scene` with another still-water depth, start and/or box length (validated)."""
    from .scene import validate

    water = scene.water if depth is None else dataclasses.replace(scene.water, depth=float(depth))
    box = scene.box
    for name, value in (("start", start), ("length", length)):
        if value is not None:
            if box is None:
                raise SceneError(f"sweep.{name}", value, "a scene with a box")
            box = dataclasses.replace(box, **{name: float(value)})
    s = scene.replace(water=water, box=box)
    validate(s)
    return s


def _geometry(values: dict, i: int) -> dict:
    return {k: (float(values[k][i]) if k in values else None) for k in GEOMETRY}


def envelope_scene(scene, values: dict):
    """The member scene with the largest depth, start and length: its plan covers every
    member."""
    return member_scene(scene, **{k: (float(np.max(values[k])) if k in values else None) for k in GEOMETRY})


def member_scenes(scene, values: dict) -> list:
    """Every member's scene (errors name the member)."""
    n = len(next(iter(values.values())))
    out = []
    for i in range(n):
        try:
            out.append(member_scene(scene, **_geometry(values, i)))
        except SceneError as e:
            raise SceneError(f"sweep member {i}: {e.field}", e.value, e.allowed) from None
    return out


def with_densities(scenes: list, values: dict) -> list:
    """The member scenes with their swept box density (a parameter, not geometry, but the
    plan's speed bound grows with it: plan.speed_bound)."""
    if "density" not in values:
        return scenes
    return [s if s.box is None else s.replace(box=dataclasses.replace(s.box, density=float(values["density"][i])))
            for i, s in enumerate(scenes)]


def member_params(base: Params, values: dict, dtype) -> Params:
    """`base` broadcast to (n,) with the swept parameters replaced."""
    n = len(next(iter(values.values())))
    p = jax.tree_util.tree_map(lambda a: jnp.full((n,), a, dtype), base)
    return p.replace(**{k: jnp.asarray(v, dtype) for k, v in values.items()})


def default_batch_size(solver, params1, n: int, n_devices: int, budget: int = MEMORY_BUDGET) -> int:
    """Members per batch: the budget over WORK_FACTOR states each, a multiple of the devices."""
    per = WORK_FACTOR * state_bytes(jax.eval_shape(solver.init, params1))  # shapes suffice
    b = max(1, min(n, budget // max(per, 1)))
    if b >= n_devices:
        b -= b % n_devices
    return int(b)


def _sharding(n_devices: int):
    if n_devices <= 1:
        return None
    mesh = jax.sharding.Mesh(np.array(jax.devices()[:n_devices]), ("sweep",))
    return jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("sweep"))


def _place(tree, sharding):
    return tree if sharding is None else jax.device_put(tree, sharding)


def _take(tree, idx):
    return jax.tree_util.tree_map(lambda a: a[idx], tree)


def _vectorized(f, in_axes=0):
    return jax.jit(jax.vmap(f, in_axes=in_axes))


def _one_by_one(f, in_axes=0):
    """Like jit(vmap(f, in_axes)), but the members run one after another through one
    compiled f. in_axes: 0 (every argument has the member axis) or a tuple of 0 / None."""
    jf = jax.jit(f)

    def g(*args):
        axes = (0,) * len(args) if in_axes == 0 else in_axes
        n = jax.tree_util.tree_leaves([a for a, ax in zip(args, axes) if ax == 0])[0].shape[0]
        outs = [jf(*(_take(a, i) if ax == 0 else a for a, ax in zip(args, axes))) for i in range(n)]
        return jax.tree_util.tree_map(lambda *a: jnp.stack(a), *outs)

    return g


def _run_batch(solver, params, plan, sharding, bar, t_done: float, strategy: str = "vmap", inputs=None):
    """One batch in chunks of time, the members vmapped (or, strategy "loop", one after
    another through the same compiled chunk); returns (obs with a leading member axis,
    {member: reason it stopped}). inputs: the batch's rows of the solver's member_inputs."""
    limits = guard_limits(solver, _take(params, 0))
    params = _place(params, sharding)
    batched = _vectorized if strategy == "vmap" else _one_by_one
    init = batched(solver.init)
    recorded = batched(lambda s, p: record(solver, s, p))
    state = init(params) if inputs is None else init(params, _place(inputs, sharding))
    first_obs, first_guard = recorded(state, params)
    parts, guards = [jax.tree_util.tree_map(lambda a: np.asarray(a)[:, None], first_obs)], [first_guard]
    chunk = batched(chunk_program(solver, plan.chunk_outputs, plan.steps_per_output), in_axes=(0, 0, None))
    for c in chunks(chunk, state, params, plan, bar=bar, t_done=t_done, members=True):  # (members, records)
        parts.append(c.obs)
        guards.append(c.guards)
    obs = jax.tree_util.tree_map(lambda *a: np.concatenate(a, axis=1), *parts)
    failed = {}
    for i in range(obs.z.shape[0]):
        finite = np.concatenate([np.atleast_1d(np.asarray(g[0])[i]) for g in guards])
        vals = {k: np.concatenate([np.atleast_1d(np.asarray(g[1][k])[i]) for g in guards]) for k in limits}
        try:
            check_guards(finite, vals, limits, plan)
        except SimulationDiverged as e:
            failed[i] = str(e)
    return obs, failed


def _mask_failed(obs, failed: dict):
    if not failed:
        return obs
    idx = np.array(sorted(failed))

    def nan_rows(a):
        a = np.array(a)
        if np.issubdtype(a.dtype, np.floating):
            a[idx] = np.nan
        return a

    return jax.tree_util.tree_map(nan_rows, obs)


def sweep(scene, solver: str = "rans", *, mode: str = "product", plan=None, resolution=None, precision=None,
          t_end=None, batch_size: int | None = None, n_devices: int | None = None, on_failure: str = "raise",
          progress=None, out=None, base_params: Params | None = None, switches: dict | None = None,
          labels=(), strategy: str = "vmap", **axes) -> SweepResult:
    """Run the members of a sweep of `scene` (module docstring); returns a `SweepResult`.

    axes: name=values for the swept parameters (AXES, or the aliases drop_height, mu).
    plan: a plan to share (default: the envelope scene's, from resolution/precision/t_end
    and the physics `switches`). on_failure: "raise" (SimulationDiverged naming the member)
    or "mark". out: a folder that receives `<scene>-<solver>-sweep.h5`. strategy: "vmap"
    (one batched computation) or "loop" (the members one after another through one
    compiled chunk: faster on a few CPU cores, benchmarks/sweep_speed.py).
    """
    from .plan import plan as make_plan
    from .solver import get_solver

    if on_failure not in ("raise", "mark"):
        raise SceneError("on_failure", on_failure, "'raise' or 'mark'")
    if strategy not in ("vmap", "loop"):
        raise SceneError("strategy", strategy, "'vmap' or 'loop'")
    values = members(canonical_axes(axes), mode)
    n = len(next(iter(values.values())))
    scenes = member_scenes(scene, values)
    env = envelope_scene(scene, values)
    if plan is None:
        from .plan import speed_bound

        switches = {"u_max": max(speed_bound(s) for s in with_densities(scenes, values)), **(switches or {})}
        plan = make_plan(env, solver, resolution=resolution, precision=precision, t_end=t_end, **switches)
    if plan.precision == "float64" and not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
    sol = get_solver(solver, env, plan, members=scenes)  # checks the members, prepares their inputs
    base = (scene.params() if base_params is None else base_params).astype(plan.dtype)
    params = member_params(base, values, plan.dtype)
    n_dev = len(jax.devices()) if n_devices is None else int(n_devices)
    if not 1 <= n_dev <= len(jax.devices()):
        raise SceneError("n_devices", n_devices, f"1 to {len(jax.devices())} (jax.devices())")
    if batch_size is None:
        batch_size = default_batch_size(sol, _take(params, 0), n, n_dev)
    if not batch_size >= 1:
        raise SceneError("batch_size", batch_size, ">= 1")
    n_batches = math.ceil(n / batch_size)
    bar = ProgressBar(n_batches * plan.t_end, enabled=progress)
    obs_parts, failed, used = [], {}, 1
    try:
        for b in range(n_batches):
            lo, hi = b * batch_size, min(n, (b + 1) * batch_size)
            idx = np.arange(lo, hi)
            pad = (-len(idx)) % n_dev if n_dev > 1 else 0  # equal shards: repeat the last member
            idx_run = np.concatenate([idx, np.full(pad, idx[-1])])
            sharding = _sharding(n_dev) if len(idx_run) % n_dev == 0 and n_dev > 1 else None
            used = max(used, n_dev if sharding is not None else 1)
            obs, bad = _run_batch(sol, _take(params, idx_run), plan, sharding if strategy == "vmap" else None, bar,
                                  b * plan.t_end, strategy, _take(sol.member_inputs, idx_run))
            obs_parts.append(_take(obs, slice(0, len(idx))))
            failed.update({lo + i: why for i, why in bad.items() if i < len(idx)})
            if failed and on_failure == "raise":
                i = min(failed)
                raise SweepMemberFailed(i, {k: float(values[k][i]) for k in values}, failed[i])
    finally:
        bar.close()
    obs = jax.tree_util.tree_map(lambda *a: np.concatenate(a, axis=0), *obs_parts)
    obs = _mask_failed(obs, failed)
    result = Result.from_observations(jax.tree_util.tree_map(jnp.asarray, obs), env, plan, solver)
    out_result = SweepResult(result=result, values=values, failed=failed, labels=tuple(labels), devices=used)
    if out is not None:
        write_sweep(out_result, Path(out) / f"{scene.name}-{solver}-sweep.h5")
    return out_result


def write_sweep(sweep_result: SweepResult, path) -> Path:
    """The results layout with a leading sweep axis, plus /sweep/<name> (each member's
    value), /sweep/failed (the reason, "" where the member completed); atomic."""
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        write_result_into(f, sweep_result.result)
        g = f.create_group("sweep")
        g.attrs["n"] = sweep_result.n
        g.attrs["axes"] = json.dumps(list(sweep_result.values))
        for name, v in sweep_result.values.items():
            g.create_dataset(name, data=np.asarray(v)).attrs["units"] = UNITS[name]
        if sweep_result.labels:
            g.create_dataset("label", data=list(sweep_result.labels), dtype=h5py.string_dtype())
        g.create_dataset("failed", data=[sweep_result.failed.get(i, "") for i in range(sweep_result.n)],
                         dtype=h5py.string_dtype())
        for ds in g.values():  # one value per member (io.label_dimensions' root `member`)
            ds.dims[0].attach_scale(f["member"])
    return path


def is_sweep_file(path) -> bool:
    """A results file with a /sweep group (written by `write_sweep`)."""
    from .io import _results_file

    with _results_file(path) as f:
        return "sweep" in f


def read_sweep(path) -> SweepResult:
    from .io import read_result

    result = read_result(path)
    with h5py.File(path, "r") as f:
        g = f["sweep"]
        values = {k: np.asarray(g[k][()]) for k in json.loads(g.attrs["axes"])}
        text = lambda a: [s.decode() if isinstance(s, bytes) else str(s) for s in a]  # noqa: E731
        failed = {i: s for i, s in enumerate(text(g["failed"][()])) if s}
        labels = tuple(text(g["label"][()])) if "label" in g else ()
    return SweepResult(result=result, values=values, failed=failed, labels=labels)


def leading_waves(sweep_result: SweepResult) -> dict:
    """Per member and gauge (n, n_g): the leading wave's crest / depth, crest time and
    arrival time (gauges.leading_wave); NaN for failed members."""
    from .gauges import leading_wave

    r = sweep_result.result
    n, n_g = r.gauges.eta.shape[0], r.gauges.eta.shape[2]
    depth = sweep_result.values.get("depth", np.full(n, r.scene.water.depth))
    out = {k: np.full((n, n_g), np.nan) for k in ("height", "crest_time", "arrival")}
    t = np.asarray(r.gauges.time)
    for i in range(n):
        if i in sweep_result.failed:
            continue
        for g in range(n_g):
            h, tc, ta = leading_wave(t, np.asarray(r.gauges.eta[i, :, g]), float(depth[i]))
            out["height"][i, g], out["crest_time"][i, g], out["arrival"][i, g] = h, tc, ta
    return out


def parse_values(spec: str, name: str) -> np.ndarray:
    """`START:STOP:COUNT` (both ends included) or a comma list -> values."""
    try:
        if ":" in spec:
            a, b, c = spec.split(":")
            count = int(c)
            if count < 1:
                raise ValueError
            return np.linspace(float(a), float(b), count)
        return np.array([float(v) for v in spec.split(",") if v.strip()])
    except ValueError:
        raise SceneError(f"--{name}", spec, "START:STOP:COUNT (COUNT >= 1) or a comma list of numbers") from None


def table1_sweep(solver: str = "rans", *, resolution="coarse", precision=None, t_end=None, progress=None,
                 out=None, on_failure="mark", strategy: str = "vmap") -> dict:
    """All 19 Table 1 tests, one vmapped sweep (box length and start zipped) per water
    depth: each depth gets its own plan (the domain height and the speed bound, so dt,
    follow the depth), where one envelope plan for all 19 would run every test at the
    deepest test's dt in its tallest domain. Returns {depth [m]: SweepResult}; with
    `out`, writes `table1-H<cm>-<solver>-sweep.h5` per depth and `table1-<solver>.csv`."""
    from .scene import TABLE1, from_name

    groups: dict = {}
    for name in TABLE1:
        s = from_name(name)
        groups.setdefault(s.water.depth, []).append(s)
    results = {}
    for depth, scenes in sorted(groups.items()):
        base = scenes[0].replace(name=f"table1-H{round(100 * depth)}")
        results[depth] = sweep(base, solver, mode="zip", resolution=resolution, precision=precision, t_end=t_end,
                               progress=progress, on_failure=on_failure, labels=[s.name for s in scenes],
                               strategy=strategy, length=[s.box.length for s in scenes],
                               start=[s.box.start for s in scenes])
    if out is not None:
        _write_table1(results, solver, Path(out))
    return results


def _write_table1(results: dict, solver: str, out: Path) -> None:
    rows = ["test,length_m,depth_m,start_m," + ",".join(
        f"{k}_{x:g}" for x in next(iter(results.values())).result.scene.gauges.x
        for k in ("height_over_depth", "crest_time_s", "arrival_s")) + ",t_stop_s,failed"]
    for depth, sw in results.items():
        write_sweep(sw, out / f"table1-H{round(100 * depth)}-{solver}-sweep.h5")
        lw = leading_waves(sw)
        t_stop = np.asarray(sw.result.body.t_stop)
        for i, name in enumerate(sw.labels):
            cells = [f"{lw[k][i, g]:.5g}" for g in range(lw["height"].shape[1])
                     for k in ("height", "crest_time", "arrival")]
            rows.append(",".join([name, f"{sw.values['length'][i]:g}", f"{depth:g}", f"{sw.values['start'][i]:g}",
                                  *cells, f"{t_stop[i]:.4g}", str(i in sw.failed).lower()]))
    with atomic_path(out / f"table1-{solver}.csv") as tmp:
        Path(tmp).write_text("\n".join(rows) + "\n")
