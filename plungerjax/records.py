"""Gauge records: measured (or exported) water-level series to compare a run with or to
calibrate against (`read_records`, `Records`).

A record is a CSV with a header `time,0.4,0.85` (time in s, then one column per gauge named
by its x in m; values in m above the SWL; `#` comment lines; an optional
`# units: m|cm|mm` line), or a results file (its /gauges). Every record is checked
(finite, time increasing, one column per scene gauge, plausible units) and a bad one
raises a RecordError naming the file, the row and the problem.
"""

from __future__ import annotations

import os
from pathlib import Path

import equinox as eqx
import h5py
import jax
import jax.numpy as jnp
import numpy as np

from .errors import RecordError, readable_file


class Records(eqx.Module):
    """Measured (or exported) gauge series: time (n_t,) s, eta (n_t, n_g) m, x (n_g,) m."""

    time: jax.Array
    eta: jax.Array
    x: jax.Array
    source: str = eqx.field(static=True, default="")
    note: str = eqx.field(static=True, default="")


_UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001}
PLAUSIBLE_ETA = 1.0  # [m]: a laboratory flume record above this is not in metres


def _check_records(path, time, eta, x, expected_x, note) -> Records:
    if time.size == 0:
        raise RecordError(path, "no data rows")
    if not np.all(np.isfinite(time)):
        i = int(np.flatnonzero(~np.isfinite(time))[0])
        raise RecordError(path, f"time is NaN/Inf at row {i + 1}")
    bad = np.flatnonzero(~np.isfinite(eta))
    if bad.size:
        r, c = np.unravel_index(bad[0], eta.shape)
        raise RecordError(path, f"eta at gauge x = {x[c]:g} m is NaN/Inf at row {r + 1} (t = {time[r]:g} s)")
    dt = np.diff(time)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        kind = "duplicated" if dt[i] == 0 else "not increasing"
        raise RecordError(path, f"time is {kind} at rows {i + 1}-{i + 2} (t = {time[i]:g}, {time[i + 1]:g} s)")
    if len(set(np.round(x, 9))) != len(x):
        raise RecordError(path, f"duplicated gauge columns: {list(x)}")
    if expected_x is not None:
        exp = np.asarray(expected_x, float)
        for xi in x:
            if not np.any(np.isclose(exp, xi, atol=1e-6)):
                raise RecordError(path, f"unknown gauge position x = {xi:g} m; the scene's gauges: {list(exp)}")
        for xe in exp:
            if not np.any(np.isclose(x, xe, atol=1e-6)):
                raise RecordError(path, f"missing column for gauge x = {xe:g} m (columns: {list(x)})")
        order = [int(np.flatnonzero(np.isclose(x, xe, atol=1e-6))[0]) for xe in exp]
        eta, x = eta[:, order], x[order]
    return Records(time=jnp.asarray(time), eta=jnp.asarray(eta), x=jnp.asarray(x), source=str(path), note=note)


def _units_from_comments(comments: list[str]) -> str | None:
    for c in comments:
        body = c.lstrip("#").strip()
        if body.lower().startswith("units"):
            unit = body.split(":", 1)[-1].strip().lower()
            if unit not in _UNIT_SCALE:
                raise RecordError("", f"unknown units {unit!r} (allowed: m, cm, mm)")
            return unit
    return None


def _read_csv(path: Path):
    text = path.read_text()
    rows, comments, header = [], [], None
    for n, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            comments.append(s)
            continue
        cells = [c.strip() for c in s.split(",")]
        if header is None:
            header = cells
            continue
        if len(cells) != len(header):
            raise RecordError(path, f"row at line {n} has {len(cells)} values, the header has {len(header)}")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise RecordError(path, f"a value at line {n} is not a number: {s!r}") from None
    if header is None:
        raise RecordError(path, "empty file: no header `time,<x1>,<x2>,...`")
    if header[0].lower() != "time":
        raise RecordError(path, f"first column is {header[0]!r}; expected `time` (seconds)")
    if len(header) < 2:
        raise RecordError(path, "missing gauge columns: the header has only `time`")
    try:
        x = np.array([float(h) for h in header[1:]])
    except ValueError:
        raise RecordError(path, f"gauge columns must be named by their x in metres, got {header[1:]}") from None
    data = np.array(rows, float).reshape(-1, len(header))
    try:
        unit = _units_from_comments(comments)
    except RecordError as e:
        raise RecordError(path, e.problem) from None
    return data[:, 0], data[:, 1:], x, unit


def read_records(path: str | os.PathLike, gauges_x=None) -> Records:
    """Read a gauge record (CSV or a results HDF5); check it; eta in metres.

    gauges_x: the scene's gauge positions; every column must be one of them and each
    must have a column (the columns are returned in that order).
    """
    path = readable_file(path)
    if h5py.is_hdf5(path):
        with h5py.File(path, "r") as f:
            if "gauges/eta" not in f or "gauges/time" not in f:
                raise RecordError(path, "HDF5 without /gauges/time and /gauges/eta (not a results file)")
            time, eta = f["gauges/time"][()], f["gauges/eta"][()]
            x = np.asarray(f["gauges/eta"].attrs.get("x", []), float)
            unit = str(f["gauges/eta"].attrs.get("units", "m"))
        if eta.ndim != 2 or eta.shape != (time.size, x.size):
            raise RecordError(path, f"/gauges/eta has shape {eta.shape}, expected ({time.size}, {x.size})")
    else:
        time, eta, x, unit = _read_csv(path)
    note = ""
    if unit is None:
        peak = float(np.max(np.abs(eta))) if eta.size and np.all(np.isfinite(eta)) else 0.0
        if peak > PLAUSIBLE_ETA:
            guess = "centimetres" if peak < 100 else "millimetres"
            raise RecordError(path, f"values up to {peak:g} look like {guess}, not metres above the SWL; "
                                    "convert them or add a `# units: cm` (or mm) line")
        note = "units: m (no `# units:` line; inferred from magnitudes below 1 m)"
    else:
        eta = eta * _UNIT_SCALE[unit]
        note = f"units: {unit} (declared)"
    return _check_records(path, np.asarray(time, float), np.asarray(eta, float), x, gauges_x, note)
