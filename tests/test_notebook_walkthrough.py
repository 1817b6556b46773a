"""notebooks/calibration_and_sweep.ipynb runs at CI's coarse preset (nbclient): a sweep of
two drop heights, then the grid twin of issue 6 (coarse, 0.2 s, at most 3 L-BFGS
iterations, which reach mu within 2% of the truth; its last cell asserts the misfit falls
by an order of magnitude and mu moves most of the way to the truth). The sweep and the
twin's run show their progress as a bar the saved notebook keeps, at its last state. Its own file (see
notebook_runner.py): the longest test in CI, and it reads no other notebook's results."""

import ipykernel  # noqa: F401  (the test extra installs these: a missing one fails, never skips)
import nbclient  # noqa: F401
from notebook_runner import run_at_the_coarse_preset


def test_the_walkthrough_runs_at_the_coarse_preset(tmp_path):
    nb = run_at_the_coarse_preset("calibration_and_sweep", tmp_path)
    bars = [o["data"] for c in nb.cells if c.cell_type == "code" and ("sweep(" in c.source or "simulate(" in c.source)
            for o in c.get("outputs", []) if "<progress" in o.get("data", {}).get("text/html", "")]
    assert len(bars) == 2, "the sweep's and the twin's progress bars"
    assert all(b["text/plain"].startswith("[" + "#" * 30 + "] 100.0%") for b in bars)
