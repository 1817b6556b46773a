"""The errors plungerjax raises: each names the field or quantity, its value and the limit."""

from __future__ import annotations

import os
from pathlib import Path


class PlungerError(Exception):
    """Base class of plungerjax's own errors."""


class SceneError(PlungerError, ValueError):
    """An invalid scene: names the field, the value given and the allowed range."""

    def __init__(self, field: str, value, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"{field} = {value!r}: allowed {allowed}")


class RecordError(PlungerError, ValueError):
    """A malformed gauge record: names the file, what is wrong and where."""

    def __init__(self, path, problem: str):
        self.path, self.problem = str(path), problem
        super().__init__(f"{path}: {problem}")


def readable_file(path) -> Path:
    """`path` as a Path when it names a file this process can read; otherwise a RecordError
    that says which of missing, a directory, unreadable or empty it is (every reader of a
    user's file calls this first, so none of them dies in h5py's or the OS's traceback)."""
    path = Path(path)
    if not path.exists():
        raise RecordError(path, "no such file")
    if path.is_dir():
        raise RecordError(path, "a folder, not a file")
    if not os.access(path, os.R_OK):
        raise RecordError(path, "not readable (permission denied)")
    try:
        with open(path, "rb") as f:
            empty = not f.read(1)
    except OSError as e:
        raise RecordError(path, f"cannot be read ({e.strerror or e})") from None
    if empty:
        raise RecordError(path, "empty file")
    return path


class ResultsExist(PlungerError, FileExistsError):
    """A results file that another run wrote is in the way: names it and what differs."""

    def __init__(self, path, differences: list[str]):
        self.path, self.differences = str(path), differences
        super().__init__(f"{path} holds a different run ({'; '.join(differences)}): not replaced; "
                         "give --force to replace it, or another --out folder")


class SolverNotAvailable(PlungerError, NotImplementedError):
    """The requested solver is not implemented yet."""


class SimulationDiverged(PlungerError, RuntimeError):
    """A run stopped by a guard: names step, time, quantity, value and limit; where a shorter
    step may cure it (the guard's `step_limited`, protocol.Guard), suggests DT_HINT_FACTOR
    times the run's dt_scale."""

    def __init__(self, step: int, time: float, quantity: str, value: float, limit: str, dt_scale: float = 1.0,
                 step_limited: bool = False):
        self.step, self.time, self.quantity, self.value, self.limit = step, time, quantity, value, limit
        self.dt_scale, self.step_limited = dt_scale, step_limited
        super().__init__(
            f"simulation diverged at step {step} (t = {time:.6g} s): {quantity} = {value:.6g}, limit {limit}"
            f"{dt_hint(dt_scale) if step_limited else ''}"
        )


DT_HINT_FACTOR = 0.8  # a step-limited guard's advice: this times the run's dt_scale


def dt_hint(dt_scale: float = 1.0) -> str:
    """The advice for a run at `dt_scale` (plan switch) stopped by a step-limited guard."""
    new = f"{DT_HINT_FACTOR * dt_scale:.3g}"
    return (f"; a shorter time step may cure it: plan(..., dt_scale={new}) or --dt-scale {new} "
            f"(this run's dt_scale: {dt_scale:g}; the plan's speed bound was exceeded)")


class SweepMemberFailed(PlungerError, RuntimeError):
    """A member of a sweep stopped by a guard: names the member, its parameters and why."""

    def __init__(self, index: int, values: dict, reason: str):
        self.index, self.values, self.reason = index, values, reason
        member = ", ".join(f"{k} = {v:g}" for k, v in values.items())
        super().__init__(f"sweep member {index} ({member}): {reason}")
