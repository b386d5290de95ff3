"""hqts: Hybrid Quantum Tabu Search for CVRPTW and TSPTW."""

import time as _time

#: When the package was first imported: the CLI counts its time limit from here, so that
#: imports, reading and everything after are covered.
IMPORTED_AT = _time.perf_counter()

from hqts.cache import CachedRoute, RouteCache
from hqts.errors import (
    HQTSError,
    InputError,
    InstanceError,
    SolutionFileError,
    SolverUnavailableError,
)
from hqts.evaluation import CheckReport, RouteReport, StopReport, check_solution, evaluate_route
from hqts.generator import GeneratedInstance, demo_instance_path, generate_instance
from hqts.instance import Instance, distance_matrix
from hqts.instance_io import find_problem, read_instance, validate_instance, write_instance
from hqts.repair import RepairOutcome, fix_route
from hqts.result import Result, RunStats
from hqts.routing import Router, RouteResult
from hqts.routing.classical import ClassicalRouter
from hqts.routing.registry import FORMULATIONS, ROUTERS, SAMPLERS, make_router
from hqts.search.tabu import TabuParams
from hqts.solution import SolutionFile, read_solution, write_solution
from hqts.solver import Progress, solve
from hqts.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement, StoppingCriterion
from hqts.tsptw_io import read_tsptw

__version__ = "0.1.0"

# The CQM side pulls in dimod and friends (about half a second of imports): load it on first
# use, so that `hqts solve` with the classical router starts fast.
_LAZY = {
    "build_cvrptw_cqm": "hqts.cqm",
    "build_position_cqm": "hqts.cqm",
    "build_tsptw_cqm": "hqts.cqm",
    "make_sampler": "hqts.cqm",
    "CQMRouter": "hqts.routing.cqm_router",
    "QUBORouter": "hqts.routing.cqm_router",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'hqts' has no attribute {name!r}")


__all__ = [
    "CQMRouter",
    "FORMULATIONS",
    "QUBORouter",
    "ROUTERS",
    "SAMPLERS",
    "build_cvrptw_cqm",
    "build_position_cqm",
    "build_tsptw_cqm",
    "make_router",
    "make_sampler",
    "read_tsptw",
    "ClassicalRouter",
    "GeneratedInstance",
    "MaxIterations",
    "MaxRuntime",
    "MultipleCriteria",
    "NoImprovement",
    "Progress",
    "Result",
    "RunStats",
    "StoppingCriterion",
    "TabuParams",
    "demo_instance_path",
    "find_problem",
    "generate_instance",
    "solve",
    "validate_instance",
    "write_instance",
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
