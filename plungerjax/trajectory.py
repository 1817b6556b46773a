"""Prescribed box motion (the paper's SPH mode, and the grid's): z(t) from a table, linear in between.

Sources: a CSV with columns `time,z` (s, m; `#` comments allowed), a plungerjax results
file (its `/body/time` and `/body/z`), arrays, or a function of time (sampled). Before the first time the box rests at
the first z; after the last, at the last z. The velocity is the slope of the table.
"""

from __future__ import annotations


import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .errors import RecordError, readable_file


class Trajectory(eqx.Module):
    """Box-bottom height z [m] above the flume bottom at times `time` [s] (increasing)."""

    time: jax.Array
    z: jax.Array

    @classmethod
    def from_arrays(cls, time, z, source="trajectory") -> Trajectory:
        t, zz = np.asarray(time, np.float64), np.asarray(z, np.float64)
        if t.ndim != 1 or t.shape != zz.shape or t.size < 2:
            raise RecordError(source, f"time and z must be 1D of equal length >= 2, got {t.shape}, {zz.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(zz))):
            raise RecordError(source, "NaN or Inf in the trajectory")
        if np.any(np.diff(t) <= 0):
            k = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
            raise RecordError(source, f"time must increase: row {k} has t = {t[k]} after {t[k - 1]}")
        return cls(time=jnp.asarray(t), z=jnp.asarray(zz))

    @classmethod
    def from_function(cls, z_of_t, t_end, dt) -> Trajectory:
        """Sample a Python function z(t) [m] every dt from 0 to t_end [s] (both included)."""
        t = np.linspace(0.0, t_end, max(2, int(round(t_end / dt)) + 1))
        return cls.from_arrays(t, [float(z_of_t(v)) for v in t], getattr(z_of_t, "__name__", "function"))

    @classmethod
    def read(cls, path) -> Trajectory:
        """From a `time,z` CSV or a results file's `/body`."""
        path = readable_file(path)
        if path.suffix in (".h5", ".hdf5"):
            import h5py

            with h5py.File(path, "r") as f:
                if "body" not in f or "z" not in f["body"]:
                    raise RecordError(path, "no /body/z in this file (not a plungerjax results file?)")
                return cls.from_arrays(f["body/time"][()], f["body/z"][()], str(path))
        lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
        header = [h.strip() for h in lines[0].split(",")] if lines else []
        if header[:2] != ["time", "z"]:
            raise RecordError(path, f"header must start with 'time,z', got {','.join(header)!r}")
        try:
            rows = np.array([[float(v) for v in ln.split(",")[:2]] for ln in lines[1:]])
        except ValueError as e:
            raise RecordError(path, f"not a number: {e}") from None
        if rows.ndim != 2 or rows.shape[0] < 2:
            raise RecordError(path, "at least two rows of time,z are needed")
        return cls.from_arrays(rows[:, 0], rows[:, 1], str(path))

    def at(self, t):
        """(z, w) at time t: linear interpolation and the table's slope."""
        t = jnp.asarray(t)
        tt, zz = self.time.astype(t.dtype), self.z.astype(t.dtype)
        z = jnp.interp(t, tt, zz)
        k = jnp.clip(jnp.searchsorted(tt, t, side="right") - 1, 0, tt.shape[0] - 2)
        slope = (zz[k + 1] - zz[k]) / (tt[k + 1] - tt[k])
        w = jnp.where((t < tt[0]) | (t > tt[-1]), 0.0, slope)
        return z, w
