"""plungerjax: waves of a box falling into a 2D flume (Yim et al. 2008), in JAX."""

__version__ = "0.1.0"

from .errors import PlungerError, RecordError, SceneError, SimulationDiverged, SolverNotAvailable
from .io import Result, read_records, read_result, write_result
from .params import Params
from .plan import Plan, plan
from .scene import CASES, TABLE1, Box, Flume, Gauges, RunSettings, Scene, Water, from_name, load
from .simulate import simulate

__all__ = [
    "Box", "CASES", "Flume", "Gauges", "Params", "Plan", "PlungerError", "RecordError", "Result",
    "RunSettings", "Scene", "SceneError", "SimulationDiverged", "SolverNotAvailable", "TABLE1", "Water",
    "from_name", "load", "plan", "read_records", "read_result", "simulate", "write_result",
]
