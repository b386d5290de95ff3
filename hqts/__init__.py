"""hqts: Hybrid Quantum Tabu Search for CVRPTW and TSPTW."""

from hqts.cache import CachedRoute, RouteCache
from hqts.errors import (
    HQTSError,
    InputError,
    InstanceError,
    SolutionFileError,
    SolverUnavailableError,
)
from hqts.evaluation import CheckReport, RouteReport, StopReport, check_solution, evaluate_route
from hqts.instance import Instance, distance_matrix
from hqts.instance_io import read_instance
from hqts.repair import RepairOutcome, fix_route
from hqts.routing import Router, RouteResult
from hqts.solution import SolutionFile, read_solution, write_solution

__version__ = "0.1.0"

__all__ = [
    "CachedRoute",
    "CheckReport",
    "HQTSError",
    "InputError",
    "Instance",
    "InstanceError",
    "RepairOutcome",
    "RouteCache",
    "RouteReport",
    "RouteResult",
    "Router",
    "SolutionFile",
    "SolutionFileError",
    "SolverUnavailableError",
    "StopReport",
    "__version__",
    "check_solution",
    "distance_matrix",
    "evaluate_route",
    "fix_route",
    "read_instance",
    "read_solution",
    "write_solution",
]
