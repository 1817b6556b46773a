"""The case notebooks and the comparison run at the coarse preset without an error
(nbclient; the walkthrough: test_notebook_walkthrough.py).

These notebooks share one results folder (pytest-xdist keeps a file's tests on one worker:
`--dist=loadfile`), so the comparison reads the runs the case notebooks wrote (as it does
at the paper preset). CI's budget cuts the runs to 0.3 s (impact and the 0.2 s
snapshot; the later panels say that no snapshot exists), the sweep to two members, and the
cases to Case II: the three case notebooks are one template (build.py) with another case
name, so Cases I and III are `slow` and the comparison is run for Case II alone. The
physics of the full runs is tested in test_rans_box.py, test_sph.py and test_calibrate.py,
and the notebooks' paper-preset outputs are committed.
"""

import ipykernel  # noqa: F401  (the test extra installs these three: a missing one fails, never skips)
import nbclient  # noqa: F401
import nbformat
import pytest
from notebook_runner import BUILD, NB_DIR, run_at_the_coarse_preset

CI_CASES = ("case_II",)  # the other case notebooks are `slow`
WALKTHROUGH = "calibration_and_sweep"  # test_notebook_walkthrough.py


def test_committed_notebooks_are_the_built_ones():
    """notebooks/*.ipynb hold the cells build.py writes (outputs aside): edit build.py or
    discussion.md, then run `python notebooks/build.py --execute`."""
    for name, nb in BUILD.build().items():
        committed = nbformat.read(NB_DIR / f"{name}.ipynb", as_version=4)
        assert [c.source for c in committed.cells] == [c.source for c in nb.cells], name


@pytest.fixture(scope="session")  # one per worker; "module" would be rebuilt if a worker came back to this file
def shared(tmp_path_factory):
    return tmp_path_factory.mktemp("notebooks")


def _param(name: str):
    slow = name.startswith("case_") and name not in CI_CASES
    return pytest.param(name, marks=[pytest.mark.slow] if slow else [])


@pytest.mark.parametrize("name", [_param(n) for n in BUILD.NOTEBOOKS if n != WALKTHROUGH])
def test_notebook_runs_at_the_coarse_preset(name, shared):
    run_at_the_coarse_preset(name, shared)
