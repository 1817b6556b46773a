"""plungerjax: waves of a box falling into a 2D flume (Yim et al. 2008), in JAX."""

__version__ = "0.1.0"

import os as _os

# The grid solver's multigrid coarse level calls LAPACK (jaxlib takes it from SciPy's
# OpenBLAS) on small matrices every V-cycle; OpenBLAS's own threads then fight XLA's for
# the cores. Measured on 2 cores, coarse Case III grid, 0.1 s: 17-18 s -> 15.7 s in a
# plain process, and 84 s -> 21 s inside a Jupyter kernel. Set before jax loads SciPy; a
# user's own setting wins.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .errors import PlungerError, RecordError, SceneError, SimulationDiverged, SolverNotAvailable
from .io import Result, read_result, write_result
from .params import Params
from .plan import Plan, plan
from .records import read_records
from .scene import CASES, TABLE1, Box, Flume, Gauges, RunSettings, Scene, Water, from_name
from .scenefile import load
from .simulate import simulate

__all__ = [
    "Box", "CASES", "Flume", "Gauges", "Params", "Plan", "PlungerError", "RecordError", "Result",
    "RunSettings", "Scene", "SceneError", "SimulationDiverged", "SolverNotAvailable", "TABLE1", "Water",
    "from_name", "load", "plan", "read_records", "read_result", "simulate", "write_result",
]
