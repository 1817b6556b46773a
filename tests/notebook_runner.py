"""Runs a notebook of notebooks/ at CI's coarse preset (nbclient): shared by
test_notebooks.py (the case notebooks and the comparison) and
test_notebook_walkthrough.py (the sweep and calibration walkthrough). Two files so that
pytest-xdist (`--dist=loadfile`) can run the walkthrough, the longest test, on one worker
while the case notebooks run on the other."""

import importlib.util
import json
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
NB_DIR = ROOT / "notebooks"
CI_PARAMS = {"resolution": "coarse", "t_end": 0.3, "frames": 0.05, "n_drops": 2, "calib_t_end": 0.2,
             "calib_iterations": 3, "cases": ("II",)}


def _build():
    spec = importlib.util.spec_from_file_location("nb_build", NB_DIR / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


BUILD = _build()


def run_at_the_coarse_preset(name: str, folder: Path) -> nbformat.NotebookNode:
    """Execute notebooks/NAME.ipynb with CI_PARAMS (those its parameters cell declares),
    its results and figures under `folder`; fail with the first error outputs; the
    executed notebook."""
    nb = nbformat.read(NB_DIR / f"{name}.ipynb", as_version=4)
    params = dict(CI_PARAMS, results_dir=str(folder / "results"), figures_dir=str(folder / "figures"))
    nb = BUILD.inject(nb, **{k: v for k, v in params.items() if _declares(nb, k)})
    BUILD.execute(nb, timeout=900)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors, json.dumps(errors)[:2000]
    return nb


def _declares(nb, name: str) -> bool:
    cell = next(c for c in nb.cells if "parameters" in c.metadata.get("tags", []))
    return any(line.split("=")[0].strip() == name for line in cell.source.splitlines() if "=" in line)
