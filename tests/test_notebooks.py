"""Every notebook in notebooks/ runs at the coarse preset without an error (nbclient).

The notebooks share one results folder (pytest-xdist keeps a file's tests on one worker:
`--dist=loadfile`), so the comparison reads the runs the case notebooks wrote (as it does
at the paper preset). CI's budget cuts the runs to 0.3 s (impact and the 0.2 s
snapshot; the later panels say that no snapshot exists), the sweep to two members, and the
cases to Case II: the three case notebooks are one template (build.py) with another case
name, so Cases I and III are `slow` and the comparison is run for Case II alone. The
walkthrough's calibration is the grid twin of issue 6 as CI runs it (coarse, 0.2 s, at most
3 L-BFGS iterations, which reach mu within 2% of the truth; its last cell asserts the misfit
falls by an order of magnitude and mu moves most of the way to the truth), so
test_calibrate.py's copy of it is `slow`: one twin in CI, not two (~3 min each). The
physics of the full runs is tested in test_rans_box.py, test_sph.py and test_calibrate.py,
and the notebooks' paper-preset outputs are committed.
"""

import importlib.util
import json
from pathlib import Path

import ipykernel  # noqa: F401  (the test extra installs these three: a missing one fails, never skips)
import nbclient  # noqa: F401
import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
NB_DIR = ROOT / "notebooks"
CI_PARAMS = {"resolution": "coarse", "t_end": 0.3, "frames": 0.05, "n_drops": 2, "calib_t_end": 0.2,
             "calib_iterations": 3, "cases": ("II",)}
CI_CASES = ("case_II",)  # the other case notebooks are `slow`


def _build():
    spec = importlib.util.spec_from_file_location("nb_build", NB_DIR / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


BUILD = _build()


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


@pytest.mark.parametrize("name", [_param(n) for n in BUILD.NOTEBOOKS])
def test_notebook_runs_at_the_coarse_preset(name, shared):
    nb = nbformat.read(NB_DIR / f"{name}.ipynb", as_version=4)
    params = dict(CI_PARAMS, results_dir=str(shared / "results"), figures_dir=str(shared / "figures"))
    nb = BUILD.inject(nb, **{k: v for k, v in params.items() if _declares(nb, k)})
    BUILD.execute(nb, timeout=900)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors, json.dumps(errors)[:2000]


def _declares(nb, name: str) -> bool:
    cell = next(c for c in nb.cells if "parameters" in c.metadata.get("tags", []))
    return any(line.split("=")[0].strip() == name for line in cell.source.splitlines() if "=" in line)
