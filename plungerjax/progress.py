"""A terminal progress bar in simulated time (quiet when not a TTY or when disabled)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """`enabled=None` shows the bar only when stderr is a terminal."""

    def __init__(self, total: float, enabled: bool | None = None, width: int = 30, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else bool(enabled)
        self.total, self.width = total, width
        self.t0 = time.perf_counter()
        self.shown = False

    def update(self, value: float) -> None:
        if not self.enabled:
            return
        frac = min(1.0, value / self.total) if self.total > 0 else 1.0
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        fill = int(round(frac * self.width))
        self.stream.write(
            f"\r[{'#' * fill}{'.' * (self.width - fill)}] {100 * frac:5.1f}%  "
            f"t = {value:.3f}/{self.total:.3f} s  elapsed {elapsed:6.1f} s  eta {eta:6.1f} s"
        )
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
