"""Results files (HDF5), gauge records (CSV, HDF5), state checkpoints.

Results layout (names other tools may rely on; every dataset has a `units` attribute):

    /                  attrs: scene (JSON), plan (JSON), solver, version, created,
                       provenance (JSON: version, git commit, jax, backend, devices, command line)
    /gauges/time       (n_t,)            s
    /gauges/eta        (n_t, n_gauges)   m above the SWL (dam break: above the flume bottom);
                                         attr x: gauge positions [m] from the end wall
    /body/time, /body/z (box bottom above the flume bottom, m), /body/w (m/s),
    /body/forces       (n_t, 4) N/m, attr names = fluid, friction, contact, normal;
                       attr t_stop (s, -1 if the box never stopped)
    /body/trajectory/time, /z   the table a prescribed box followed (s, m), when it did
    /diagnostics/time, /diagnostics/water_volume (m^2 per unit width), /diagnostics/<name>
        (grid: enclosed_air, m^2 per unit width, the air the water has closed off)
    /fields/time       (n_snap,) s and /fields/<name> (n_snap, ...) snapshots

Every group is a labelled dataset for netCDF tools (`label_dimensions`: dimension scales
for time, gauge x, force names, cell centres x_centre / z_centre or the particle index of
snapshots, and a root `member` for sweeps; `long_name` and `units` on every dataset;
Conventions CF-1.8): `xarray.open_dataset(path, engine="h5netcdf", group="gauges")`.

Every file is written to a temporary name in the same folder and renamed when complete,
so a crash never leaves a truncated file under the final name.

A run's records as CSV (`write_gauges_csv`, `write_body_csv`, `write_forces_csv`); reading
measured records is records.py.
"""

from __future__ import annotations

import datetime
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import equinox as eqx
import h5py
import jax
import jax.numpy as jnp
import numpy as np

from .choices import BoxMotion
from .errors import RecordError, SceneError, readable_file
from .plan import Plan
from .protocol import FORCE_NAMES
from .provenance import provenance
from .scenefile import scene_from_dict, scene_to_dict

UNITS = {"time": "s", "eta": "m", "z": "m", "w": "m s^-1", "forces": "N m^-1", "water_volume": "m^2",
         "t_stop": "s", "x": "m", "enclosed_air": "m^2", "max_speed": "m s^-1", "outflow_volume": "m^2",
         "clipped_volume": "m^2"}
FIELD_COORDINATES = ("time", "x_centre", "z_centre", "particle", "corners", "corner", "axis")  # /fields datasets that are not snapshots
LONG_NAMES = {
    ("gauges", "time"): "time", ("gauges", "x"): "gauge position from the end wall",
    ("gauges", "eta"): "free-surface elevation above the still-water level",
    ("body", "time"): "time", ("body", "z"): "box bottom above the flume bottom", ("body", "w"): "box velocity (up)",
    ("body", "forces"): "forces on the box per unit width", ("body", "force"): "force component",
    ("diagnostics", "time"): "time", ("diagnostics", "water_volume"): "water volume per unit width",
    ("diagnostics", "enclosed_air"): "air enclosed by the water per unit width",
    ("diagnostics", "outflow_volume"): "water out through the outlet per unit width",
    ("diagnostics", "clipped_volume"): "VOF fraction clipped to [0, 1], per unit width",
    ("diagnostics", "max_speed"): "largest flow speed", ("diagnostics", "cfl"): "CFL number per VOF sweep",
    ("fields", "time"): "time of the snapshot", ("fields", "x_centre"): "cell centre x",
    ("fields", "z_centre"): "cell centre z", ("fields", "corners"): "cell corner (x, z)", ("fields", "particle"): "water particle (initial order)",
    ("fields", "x"): "particle x", ("fields", "z"): "particle z", ("fields", "F"): "water fraction of the cell",
    ("fields", "p"): "pressure", ("fields", "u"): "horizontal velocity", ("fields", "w"): "vertical velocity",
    ("fields", "k"): "turbulent kinetic energy", ("fields", "eps"): "its dissipation rate",
}  # the rest: their name
FIELD_UNITS = {"F": "1", "p": "Pa", "u": "m s^-1", "w": "m s^-1", "k": "m^2 s^-2", "eps": "m^2 s^-3",
               "x": "m", "z": "m"}


def _version() -> str:
    from . import __version__

    return __version__


class GaugeSeries(eqx.Module):
    time: jax.Array  # (n_t,) s
    eta: jax.Array  # (n_t, n_gauges) m
    x: jax.Array  # (n_gauges,) m


class BodySeries(eqx.Module):
    time: jax.Array
    z: jax.Array
    w: jax.Array
    forces: jax.Array  # (n_t, 4), FORCE_NAMES
    t_stop: jax.Array  # () s, -1 if not stopped


class Diagnostics(eqx.Module):
    time: jax.Array
    water_volume: jax.Array
    extra: dict  # name -> (n_t,) series


class Result(eqx.Module):
    """A run's records; a pytree (arrays) with the scene, plan and solver as static data."""

    gauges: GaugeSeries
    body: BodySeries
    diagnostics: Diagnostics
    fields: dict  # name -> (n_snap, ...) arrays
    field_time: jax.Array
    scene: object = eqx.field(static=True)
    plan: Plan = eqx.field(static=True)
    solver: str = eqx.field(static=True)
    version: str = eqx.field(static=True, default="")

    @classmethod
    def from_observations(cls, obs, scene, plan, solver, snapshots=None) -> Result:
        n_t = obs.z.shape[-1]
        time = jnp.arange(n_t, dtype=plan.dtype) * plan.output_dt
        extra = dict(obs.diagnostics)
        t_stop = extra.pop("t_stop", None)
        t_stop = jnp.asarray(-1.0, plan.dtype) if t_stop is None else t_stop[..., -1]
        snapshots = snapshots or {}
        keys = sorted(snapshots)
        names = sorted(snapshots[keys[0]]) if keys else []
        fields = {n: jnp.stack([jnp.asarray(snapshots[k][n]) for k in keys]) for n in names}
        return cls(
            gauges=GaugeSeries(time=time, eta=obs.eta, x=jnp.asarray(scene.gauges.x, plan.dtype)),
            body=BodySeries(time=time, z=obs.z, w=obs.w, forces=obs.forces, t_stop=t_stop),
            diagnostics=Diagnostics(time=time, water_volume=obs.water_volume, extra=extra),
            fields=fields, field_time=jnp.asarray([k * plan.output_dt for k in keys], plan.dtype),
            scene=scene, plan=plan, solver=solver, version=_version(),
        )  # fmt: skip

    def to_xarray(self):
        """The records as an `xarray.Dataset` (needs xarray; the package does not): gauge
        eta (time, x), the box's z, w (time) and forces (time, force), the water volume
        and the solver's diagnostics (time), a sweep's leading axis as `member`; units and
        long names as attributes, the scene's name, the solver and the plan (JSON) on the
        Dataset. Field snapshots are left out (the results file and its XDMF sidecar hold
        them)."""
        try:
            import xarray as xr
        except ImportError:
            raise ImportError("Result.to_xarray needs xarray: pip install xarray") from None
        lead = ("member",) if np.ndim(self.body.z) == 2 else ()

        def var(value, dims, units, name):
            return xr.Variable(lead + dims, np.asarray(value), {"units": units, "long_name": name})

        data = {"eta": var(self.gauges.eta, ("time", "x"), "m", "free-surface elevation above the still water"),
                "z": var(self.body.z, ("time",), "m", "box bottom above the flume bottom"),
                "w": var(self.body.w, ("time",), "m s-1", "box vertical velocity"),
                "forces": var(self.body.forces, ("time", "force"), "N m-1", "forces on the box per metre of width"),
                "water_volume": var(self.diagnostics.water_volume, ("time",), "m2", "water volume per metre of width")}
        for name, series in self.diagnostics.extra.items():
            if np.ndim(series) == len(lead) + 1:
                data[name] = var(series, ("time",), "", name)
        coords = {"time": ("time", np.asarray(self.gauges.time), {"units": "s"}),
                  "x": ("x", np.asarray(self.gauges.x).reshape(-1)[: np.shape(self.gauges.eta)[-1]], {"units": "m"}),
                  "force": ("force", list(FORCE_NAMES))}
        return xr.Dataset(data, coords=coords, attrs={"scene": getattr(self.scene, "name", ""), "solver": self.solver,
                                                      "plan": json.dumps(self.plan.to_dict()),
                                                      "t_stop_s": np.asarray(self.body.t_stop).tolist()})


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside `path`; rename it onto `path` only on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it 0600; a finished file gets the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _dataset(group, name, data, units):
    ds = group.create_dataset(name, data=np.asarray(data))
    ds.attrs["units"] = units
    return ds


def write_result(result: Result, path: str | os.PathLike, trajectory=None) -> Path:
    """Write `result` to `path` (HDF5, atomically); returns the path. trajectory: the
    table a prescribed box followed (trajectory.Trajectory), kept in the file."""
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        write_result_into(f, result)
        if trajectory is not None:
            t = f.create_group("body/trajectory")
            _dataset(t, "time", trajectory.time, "s")
            _dataset(t, "z", trajectory.z, "m")
    return path


def write_result_into(f, result: Result) -> None:
    """The results layout (module docstring) into an open HDF5 file; series may carry a
    leading sweep axis (sweep.py)."""
    f.attrs["scene"] = json.dumps(scene_to_dict(result.scene))
    f.attrs["plan"] = json.dumps(result.plan.to_dict())
    f.attrs["solver"] = result.solver
    f.attrs["version"] = result.version
    f.attrs["provenance"] = json.dumps(provenance())
    f.attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
    f.attrs["gauge_origin"] = "x from the end wall the box slides on (assumed; the paper does not say)"
    g = f.create_group("gauges")
    _dataset(g, "time", result.gauges.time, "s")
    _dataset(g, "eta", result.gauges.eta, "m").attrs["x"] = np.asarray(result.gauges.x)
    b = f.create_group("body")
    for name in ("time", "z", "w", "forces"):
        _dataset(b, name, getattr(result.body, name), UNITS[name])
    b["forces"].attrs["names"] = list(FORCE_NAMES)
    t_stop = np.asarray(result.body.t_stop)
    b.attrs["t_stop"] = float(t_stop) if t_stop.ndim == 0 else t_stop
    d = f.create_group("diagnostics")
    _dataset(d, "time", result.diagnostics.time, "s")
    _dataset(d, "water_volume", result.diagnostics.water_volume, "m^2")
    for name, v in result.diagnostics.extra.items():
        _dataset(d, name, v, UNITS.get(name, "1"))
    fl = f.create_group("fields")
    _dataset(fl, "time", result.field_time, "s")
    for name, v in result.fields.items():
        _dataset(fl, name, v, FIELD_UNITS.get(name, "1"))
    label_dimensions(f, result)


def label_dimensions(f, result: Result) -> None:
    """netCDF-style dimension scales, coordinates and long names (xarray and netCDF tools
    read the groups as labelled datasets): time in each group, gauge x, force names, cell
    centres or particle index for snapshots, and `member` (at the root) for a sweep."""
    f.attrs["Conventions"] = "CF-1.8"
    eta = f["gauges/eta"]
    member = ("member",) if eta.ndim == 3 else ()
    if member:
        member_ds = f.create_dataset("member", data=np.arange(eta.shape[0]))
        member_ds.attrs.update(long_name="sweep member", units="1")
    _dataset(f["gauges"], "x", np.asarray(result.gauges.x), "m")
    f["body"].create_dataset("force", data=list(FORCE_NAMES), dtype=h5py.string_dtype()).attrs["units"] = "1"
    _attach(f, "gauges/eta", (*member, "gauges/time", "gauges/x"))
    for name in ("z", "w"):
        _attach(f, f"body/{name}", (*member, "body/time"))
    _attach(f, "body/forces", (*member, "body/time", "body/force"))
    for name, ds in f["diagnostics"].items():
        if name != "time":
            _attach(f, f"diagnostics/{name}", (*member, "diagnostics/time")[-ds.ndim:])
    _label_fields(f, result, member)
    for group in ("gauges", "body", "diagnostics", "fields"):
        for name, ds in f[group].items():
            if isinstance(ds, h5py.Dataset):
                ds.attrs["long_name"] = LONG_NAMES.get((group, name), name)


def _label_fields(f, result: Result, member) -> None:
    """Snapshot dims: (time, x, z) on the grid's cell centres, (time, particle) for SPH."""
    fl, p = f["fields"], result.plan
    fl["time"].make_scale("time")
    names = [n for n in fl if n not in FIELD_COORDINATES]
    if not names or member:
        return
    shape = fl[names[0]].shape
    if len(shape) == 3 and p.nx and shape[1:] == (p.nx, p.nz):  # grid fields on cell centres
        fl.create_dataset("x_centre", data=(np.arange(p.nx) + 0.5) * p.dx).attrs["units"] = "m"
        fl.create_dataset("z_centre", data=(np.arange(p.nz) + 0.5) * p.dz).attrs["units"] = "m"
        xc, zc = np.meshgrid(np.arange(p.nx + 1) * p.dx, np.arange(p.nz + 1) * p.dz, indexing="ij")
        corners = fl.create_dataset("corners", data=np.stack([xc.ravel(), zc.ravel()], axis=1))
        corners.attrs["units"] = "m"  # (x, z) of each cell corner, z fastest: the XDMF mesh (xdmf.py)
        fl.create_dataset("corner", data=np.arange(corners.shape[0])).attrs["units"] = "1"
        fl.create_dataset("axis", data=["x", "z"], dtype=h5py.string_dtype()).attrs["units"] = "1"
        _attach(f, "fields/corners", ("fields/corner", "fields/axis"))
        dims = ("fields/time", "fields/x_centre", "fields/z_centre")
    elif len(shape) == 2:  # particles (SPH): x and z are fields of their own
        fl.create_dataset("particle", data=np.arange(shape[1])).attrs["units"] = "1"
        dims = ("fields/time", "fields/particle")
    else:
        return
    for name in names:
        if fl[name].shape == shape:
            _attach(f, f"fields/{name}", dims)


def _attach(f, path: str, dims: tuple[str, ...]) -> None:
    """Make each of `dims` a dimension scale (named by its last path part) and attach it to
    the dataset at `path`, axis by axis."""
    ds = f[path]
    for axis, dim in enumerate(dims):
        scale = f[dim]
        if not scale.is_scale:
            scale.make_scale(dim.rsplit("/", 1)[-1])
        ds.dims[axis].attach_scale(scale)


def run_differences(path: str | os.PathLike, scene, plan: Plan, solver: str) -> list[str]:
    """What differs between the run a results file holds and (scene, plan, solver): one
    'key: old -> new' line per differing solver, scene value or plan field; [] when the
    same run (its attributes alone are read)."""
    with _results_file(path) as f:
        old_solver = str(f.attrs["solver"])
        old_scene = json.loads(f.attrs["scene"])
        old_plan = Plan.from_dict(json.loads(f.attrs["plan"])).to_dict()
    out = [] if old_solver == solver else [f"solver: {old_solver} -> {solver}"]
    out += _dict_differences("scene.", old_scene, scene_to_dict(scene))
    return out + _dict_differences("plan.", old_plan, plan.to_dict())


def _dict_differences(prefix: str, old: dict, new: dict) -> list[str]:
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out += _dict_differences(f"{prefix}{key}.", a, b)
        elif a != b:
            out.append(f"{prefix}{key}: {a!r} -> {b!r}")
    return out


def _results_file(path):
    """The open HDF5 file of a plungerjax results file; RecordError for anything else."""
    readable_file(path)
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise RecordError(path, f"not a readable HDF5 results file ({e})") from None
    if not {"scene", "plan", "solver"} <= set(f.attrs) or "gauges" not in f:
        f.close()
        raise RecordError(path, "an HDF5 file, but not a plungerjax results file (no scene, plan or gauges)")
    return f


def snapshot_index(result, t: float, tol: float = 0.006):
    """Index of the snapshot at t (within tol seconds), or None."""
    times = np.asarray(result.field_time)
    if times.size == 0:
        return None
    k = int(np.argmin(np.abs(times - t)))
    return k if abs(times[k] - t) <= tol else None


def read_run(path: str | os.PathLike):
    """What a results file's run was made of, to run it again: (scene, plan, solver,
    trajectory or None)."""
    from .trajectory import Trajectory

    with _results_file(path) as f:
        if "sweep" in f:
            raise RecordError(path, "a sweep's results file: one run is rerun from one run's file")
        scene = scene_from_dict(json.loads(f.attrs["scene"]))
        plan = Plan.from_dict(json.loads(f.attrs["plan"]))
        solver = str(f.attrs["solver"])
        table = f["body"].get("trajectory")
        if plan.box_motion == BoxMotion.PRESCRIBED and table is None:
            raise RecordError(path, "its box was prescribed, but the file predates keeping the trajectory")
        trajectory = None if table is None else Trajectory.from_arrays(table["time"][()], table["z"][()], str(path))
    return scene, plan, solver, trajectory


def read_result(path: str | os.PathLike) -> Result:
    """Read a results file back into the `Result` that was written."""
    with _results_file(path) as f:
        scene = scene_from_dict(json.loads(f.attrs["scene"]))
        plan = Plan.from_dict(json.loads(f.attrs["plan"]))
        arr = lambda ds: jnp.asarray(ds[()])  # noqa: E731
        gauges = GaugeSeries(time=arr(f["gauges/time"]), eta=arr(f["gauges/eta"]),
                             x=jnp.asarray(f["gauges/eta"].attrs["x"]))
        b = f["body"]
        body = BodySeries(time=arr(b["time"]), z=arr(b["z"]), w=arr(b["w"]), forces=arr(b["forces"]),
                          t_stop=jnp.asarray(b.attrs["t_stop"], b["z"].dtype))
        d = f["diagnostics"]
        extra = {k: arr(d[k]) for k in d if k not in ("time", "water_volume")}
        diag = Diagnostics(time=arr(d["time"]), water_volume=arr(d["water_volume"]), extra=extra)
        fl = f["fields"]
        fields = {k: arr(fl[k]) for k in fl if k not in FIELD_COORDINATES}
        return Result(gauges=gauges, body=body, diagnostics=diag, fields=fields, field_time=arr(fl["time"]),
                      scene=scene, plan=plan, solver=str(f.attrs["solver"]), version=str(f.attrs["version"]))


# ---------------------------------------------------------------- exporting records


def write_gauges_csv(result: Result, path: str | os.PathLike, member: int | None = None) -> Path:
    """The gauges of a result in the record format (atomically); of a sweep's result, those
    of member `member` (required there: a record holds one run)."""
    x = np.asarray(result.gauges.x)
    eta = _one_member(np.asarray(result.gauges.eta), 2, member)
    data = np.column_stack([np.asarray(result.gauges.time), eta])
    return _write_csv(path, result, "time," + ",".join(f"{v:g}" for v in x), data, "# units: m")


def write_body_csv(result: Result, path: str | os.PathLike, member: int | None = None) -> Path:
    """The box's record, `time,z,w` (s, m, m/s; z the bottom above the flume bottom): the
    `--trajectory` format, so another run can be driven along it."""
    z = _one_member(np.asarray(result.body.z), 1, member)
    w = _one_member(np.asarray(result.body.w), 1, member)
    return _write_csv(path, result, "time,z,w", np.column_stack([np.asarray(result.body.time), z, w]),
                      "# units: s, m, m/s")


def write_forces_csv(result: Result, path: str | os.PathLike, member: int | None = None) -> Path:
    """The forces on the box per unit width, `time,fluid,friction,contact,normal` (N/m)."""
    forces = _one_member(np.asarray(result.body.forces), 2, member)
    return _write_csv(path, result, "time," + ",".join(FORCE_NAMES),
                      np.column_stack([np.asarray(result.body.time), forces]), "# units: s, N/m")


def _one_member(series: np.ndarray, ndim: int, member: int | None) -> np.ndarray:
    """A series of one run (`ndim` dimensions): a sweep's carries a leading member axis,
    from which `member` is taken (required there, refused for one run)."""
    if series.ndim == ndim:
        if member is not None:
            raise SceneError("--member", member, "only for a sweep's results file (this one holds one run)")
        return series
    n = series.shape[0]
    if member is None or not 0 <= member < n:
        raise SceneError("--member", member, f"a member index 0 ... {n - 1} (a sweep's file: one member a record)")
    return series[member]


def _write_csv(path, result: Result, header: str, data: np.ndarray, units: str) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(f"# plungerjax {result.version}: {result.scene.name}, solver {result.solver}\n")
            f.write(units + "\n")
            f.write(header + "\n")
            np.savetxt(f, data, delimiter=",", fmt="%.9g")
    return path


# ---------------------------------------------------------------- state checkpoints


def save_checkpoint(path, state, obs_parts, snapshots, chunks_done: int, plan: Plan) -> None:
    """The run's state after `chunks_done` chunks, and its records so far (atomically)."""
    obs = jax.tree_util.tree_map(lambda *a: np.concatenate(a), *obs_parts)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["plan"] = json.dumps(plan.to_dict())
        f.attrs["chunks_done"] = chunks_done
        for i, leaf in enumerate(jax.tree_util.tree_leaves(state)):
            f[f"state/{i}"] = np.asarray(leaf)
        for i, leaf in enumerate(jax.tree_util.tree_leaves(obs)):
            f[f"obs/{i}"] = np.asarray(leaf)
        for k, fields in snapshots.items():
            for name, v in fields.items():
                f[f"snapshots/{k}/{name}"] = np.asarray(v)


def load_checkpoint(path, template_state, template_obs, plan: Plan):
    """(state, [records], snapshots, chunks_done) from a checkpoint of the same plan."""
    with h5py.File(path, "r") as f:
        saved = Plan.from_dict(json.loads(f.attrs["plan"]))
        if saved != plan:
            diff = {k: (v, getattr(plan, k)) for k, v in saved.to_dict().items() if plan.to_dict()[k] != v}
            raise RecordError(path, f"checkpoint of a different plan (saved vs now: {diff}); remove it or rerun")
        leaves, treedef = jax.tree_util.tree_flatten(template_state)
        state = jax.tree_util.tree_unflatten(
            treedef, [jnp.asarray(f[f"state/{i}"][()], jnp.asarray(x).dtype) for i, x in enumerate(leaves)])
        oleaves, otree = jax.tree_util.tree_flatten(template_obs)
        obs = jax.tree_util.tree_unflatten(otree, [f[f"obs/{i}"][()] for i in range(len(oleaves))])
        snaps = {}
        for k in f.get("snapshots", {}):
            snaps[int(k)] = {n: f[f"snapshots/{k}/{n}"][()] for n in f[f"snapshots/{k}"]}
        return state, [obs], snaps, int(f.attrs["chunks_done"])

