"""Progress in simulated time, where people run: a bar on a terminal, a line every few
seconds elsewhere (a notebook cell, a batch log), and the `plungerjax` logger.

The first chunk of a run compiles it: until that chunk is done the progress says
"compiling", and the rate (hence the ETA) is measured from the end of that chunk on, so
the compile time does not inflate it. Each update also goes to `logging.getLogger(
"plungerjax")` at DEBUG (the CLI's `--log-level`). Why not tqdm: its notebook form needs
ipywidgets and a live kernel to show anything (a committed notebook keeps no widget),
and neither knows a compile step; these lines print in a notebook, a log and a terminal
alike.
"""

from __future__ import annotations

import logging
import sys
import time

LOG = logging.getLogger("plungerjax")
LINE_EVERY = 5.0  # [s] between progress lines when the stream is not a terminal


class ProgressBar:
    """`enabled=None`: shown (a bar on a terminal, lines elsewhere) unless False."""

    def __init__(self, total: float, enabled: bool | None = None, width: int = 30, stream=None,
                 line_every: float = LINE_EVERY):
        self.stream = stream or sys.stderr
        self.enabled = True if enabled is None else bool(enabled)
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.total, self.width, self.line_every = total, width, line_every
        self.t0 = time.perf_counter()
        self.start = None  # (clock, value) once the first chunk (the compile) is done
        self.first_value = None
        self.last_line = -float("inf")
        self.shown = False

    def update(self, value: float) -> None:
        now = time.perf_counter()
        if self.first_value is None:
            self.first_value = value  # the start (0, or where a resumed run begins)
        elif self.start is None and value > self.first_value:
            self.start = (now, value)  # the first chunk is done: compiled
        text = self.describe(value, now)
        LOG.debug("progress: %s", text)
        if not self.enabled:
            return
        if self.tty:
            frac = min(1.0, value / self.total) if self.total > 0 else 1.0
            fill = int(round(frac * self.width))
            self.stream.write(f"\r[{'#' * fill}{'.' * (self.width - fill)}] {text}")
        elif now - self.last_line >= self.line_every or value >= self.total:
            self.stream.write(text + "\n")
            self.last_line = now
        else:
            return
        self.stream.flush()
        self.shown = True

    def describe(self, value: float, now: float) -> str:
        frac = min(1.0, value / self.total) if self.total > 0 else 1.0
        elapsed = now - self.t0
        head = f"{100 * frac:5.1f}%  t = {value:.3f}/{self.total:.3f} s  elapsed {elapsed:6.1f} s"
        if self.start is None:
            return head + ("  compiling" if value < self.total else "")
        t1, v1 = self.start
        rate = (value - v1) / (now - t1) if now > t1 and value > v1 else None  # simulated s per wall s
        eta = (self.total - value) / rate if rate else float("nan")
        return head + f"  eta {eta:6.1f} s"

    def close(self) -> None:
        if self.shown and self.tty:
            self.stream.write("\n")
            self.stream.flush()
