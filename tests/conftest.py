"""Tests check accuracy in float64 (docs/design.md, "Precision and tests"); the solvers also run in float32.

XLA's persistent compilation cache is on for the session, in a fresh temporary folder
(removed at exit; nothing carries over between sessions): the run driver builds a new
jitted chunk per `simulate` call, and tests and notebook kernels (which inherit the
variable) compile the same chunks many times. Measured: a repeated coarse grid run
17.7 s -> 2.9 s in one process, 20.7 s -> 8.3 s in a new one. Under pytest-xdist (the
default, pyproject.toml) the controller makes the folder and each worker keeps its own
subfolder of it: JAX's cache writes its entries in place without a lock (it locks only
with eviction on), so a worker could read another's half-written entry.
"""

import atexit
import os
import shutil
import tempfile

if "JAX_COMPILATION_CACHE_DIR" not in os.environ:
    _CACHE = tempfile.mkdtemp(prefix="plungerjax-xla-cache-")
    os.environ["JAX_COMPILATION_CACHE_DIR"] = _CACHE
    atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)
if os.environ.get("PYTEST_XDIST_WORKER"):  # one folder per worker: JAX writes entries in place, unlocked
    os.environ["JAX_COMPILATION_CACHE_DIR"] = os.path.join(os.environ["JAX_COMPILATION_CACHE_DIR"],
                                                           os.environ["PYTEST_XDIST_WORKER"])

import jax  # noqa: E402
import pytest

from plungerjax.validation import REFERENCE_DATA, read_reference_csv

jax.config.update("jax_enable_x64", True)



# The order in which pytest-xdist hands out the files (`--dist=loadfile --no-loadscope-reorder`,
# pyproject.toml): the longest first, so that the last file to start is a short one and the
# workers finish together (longest-processing-time-first). xdist's own order (most tests
# first) started the notebooks, 4 tests and ~6 min on one worker, last: the other worker
# sat idle for ~2 min at the end. Seconds per file on one of two workers, measured
# 2026-12-17 (`pytest --durations=0`); a file not listed follows these, in collection order.
# test_rans_box.py raised 2026-12-24: it holds CI's longest test (the grid's reverse-mode FD
# check in mu, 64 s of a 344 s pytest run), and the notebook walkthrough left CI.
FILE_SECONDS = {
    "test_sph.py": 345, "test_sweep.py": 206, "test_rans.py": 150,
    "test_calibrate.py": 125, "test_notebooks.py": 108, "test_cli.py": 90, "test_pressure.py": 87,
    "test_rans_box.py": 360, "test_turbulence.py": 60, "test_simulate.py": 46, "test_stability.py": 42,
    "test_body.py": 24, "test_waves.py": 20, "test_readme.py": 85, "test_floating.py": 155,
}


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: -FILE_SECONDS.get(item.path.name, 0))  # stable: a file's own order kept


@pytest.fixture
def reference_data():
    """The package's reference data folder (plungerjax/data, shipped with the package)."""
    return REFERENCE_DATA


def read_reference_table(path):
    """A reference CSV (validation.py's reader) as a table whose masks select rows."""
    return _Table(read_reference_csv(path))


class _Table(dict):
    """Columns by name; boolean masks select rows of every column."""

    def __getitem__(self, key):
        if isinstance(key, str):
            return dict.__getitem__(self, key)
        return _Table({k: v[key] for k, v in self.items()})

    @property
    def size(self):
        return len(next(iter(self.values())))

    def rows(self):
        return [{k: v[i] for k, v in self.items()} for i in range(self.size)]
