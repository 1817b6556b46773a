"""Progress in simulated time, where people run: a bar on a terminal, a bar updated in
place in a notebook (Jupyter's display updates: the saved notebook keeps its last state),
a line every few seconds elsewhere (a batch log), and the `plungerjax` logger.

The first chunk of a run compiles it: until that chunk is done the progress says
"compiling", and the rate (hence the ETA) is measured from the end of that chunk on, so
the compile time does not inflate it. Each update also goes to `logging.getLogger(
"plungerjax")` at DEBUG (the CLI's `--log-level`). Why not tqdm: its notebook form needs
ipywidgets and a live kernel to show anything (a committed notebook keeps no widget), and
neither knows a compile step; a display updated in place shows in a live notebook, in
nbconvert's and nbclient's saved output and on a repository's notebook viewer alike (HTML
`<progress>` with the text bar as its plain-text form).
"""

from __future__ import annotations

import logging
import sys
import time

LOG = logging.getLogger("plungerjax")
LINE_EVERY = 5.0  # [s] between progress lines when the stream is not a terminal
NOTEBOOK_EVERY = 0.5  # [s] between updates of a notebook's bar


def bar_text(frac: float, width: int = 30) -> str:
    fill = int(round(min(1.0, max(0.0, frac)) * width))
    return f"[{'#' * fill}{'.' * (width - fill)}]"


class NotebookDisplay:
    """One output of the running notebook cell, updated in place (IPython's display_id)."""

    def __init__(self):
        from IPython.display import display

        self._display, self.handle = display, None

    @staticmethod
    def running() -> NotebookDisplay | None:
        """The display of the notebook kernel this runs in; None in a terminal or a script."""
        shell = sys.modules.get("IPython") and sys.modules["IPython"].get_ipython()
        return NotebookDisplay() if shell is not None and getattr(shell, "kernel", None) is not None else None

    def show(self, frac: float, text: str) -> None:
        bundle = {"text/plain": f"{bar_text(frac)} {text}",
                  "text/html": f'<progress value="{frac:.4f}" max="1" style="width: 24em"></progress> '
                               f"<code>{text}</code>"}
        if self.handle is None:
            self.handle = self._display(bundle, raw=True, display_id=True)
        else:
            self.handle.update(bundle, raw=True)


class ProgressBar:
    """`enabled=None`: shown (a bar on a terminal, lines elsewhere) unless False."""

    def __init__(self, total: float, enabled: bool | None = None, width: int = 30, stream=None,
                 line_every: float = LINE_EVERY, notebook: NotebookDisplay | None = None):
        self.stream = stream or sys.stderr
        self.enabled = True if enabled is None else bool(enabled)
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        # a notebook's bar where stderr is the kernel's (not a stream the caller gave)
        self.notebook = notebook or (NotebookDisplay.running() if stream is None and not self.tty else None)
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
        frac = min(1.0, value / self.total) if self.total > 0 else 1.0
        if self.notebook is not None:
            if now - self.last_line >= NOTEBOOK_EVERY or value >= self.total:
                self.notebook.show(frac, text)
                self.last_line, self.shown = now, True
            return
        if self.tty:
            self.stream.write(f"\r{bar_text(frac, self.width)} {text}")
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
        if not rate:  # the first chunk after the compile: no rate yet
            return head + "  eta after the next output"
        return head + f"  eta {(self.total - value) / rate:6.1f} s"

    def close(self) -> None:
        if self.shown and self.tty:
            self.stream.write("\n")
            self.stream.flush()
