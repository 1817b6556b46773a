"""notebooks/calibration_and_sweep.ipynb: a sweep of drop heights, then the grid twin of issue 6
(at the coarse preset: 0.2 s, at most 3 L-BFGS iterations, which reach mu within 2% of the
truth; its last cell asserts the misfit falls by an order of magnitude and mu moves most of
the way to the truth). The sweep and the twin's run show their progress as a bar the saved
notebook keeps, at its last state.

Executing it (nbclient, ~5 min on CI's two cores, the longest test) is `slow`: it runs with
the slow suite (benchmarks/slow_tests.py); CI checks the committed notebook, executed at the
paper preset, instead. What it calls is tested in CI by test_sweep.py (sweeps, both
strategies), test_calibrate.py (the SPH twins, a fit to a box record) and test_rans_box.py
(the grid's reverse mode in mu against central differences), and test_notebooks.py executes
a case notebook (the notebook machinery). Its own file (see notebook_runner.py)."""

import ipykernel  # noqa: F401  (the test extra installs these: a missing one fails, never skips)
import nbclient  # noqa: F401
import nbformat
import pytest
from notebook_runner import NB_DIR, run_at_the_coarse_preset

NAME = "calibration_and_sweep"
FULL_BAR = "[" + "#" * 30 + "] 100.0%"


def progress_bars(nb) -> list[dict]:
    """The progress bars (HTML <progress> with the text bar as plain text) in the outputs of
    the cells that run a sweep or a simulation."""
    return [o["data"] for c in nb.cells if c.cell_type == "code" and ("sweep(" in c.source or "simulate(" in c.source)
            for o in c.get("outputs", []) if "<progress" in o.get("data", {}).get("text/html", "")]


def test_the_committed_walkthrough_keeps_its_progress_bars_at_the_end():
    nb = nbformat.read(NB_DIR / f"{NAME}.ipynb", as_version=4)
    bars = progress_bars(nb)
    assert len(bars) == 2, "the sweep's and the twin's progress bars"
    assert all(b["text/plain"].startswith(FULL_BAR) for b in bars)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors


@pytest.mark.slow
def test_the_walkthrough_runs_at_the_coarse_preset(tmp_path):
    nb = run_at_the_coarse_preset(NAME, tmp_path)
    bars = progress_bars(nb)
    assert len(bars) == 2, "the sweep's and the twin's progress bars"
    assert all(b["text/plain"].startswith(FULL_BAR) for b in bars)
