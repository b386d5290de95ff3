"""hqts: Hybrid Quantum Tabu Search for CVRPTW and TSPTW."""

from hqts.cache import CachedRoute, RouteCache
from hqts.cqm import build_cvrptw_cqm, build_position_cqm, build_tsptw_cqm, make_sampler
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
from hqts.routing.cqm_router import CQMRouter, QUBORouter
from hqts.routing.registry import FORMULATIONS, ROUTERS, SAMPLERS, make_router
from hqts.search.tabu import TabuParams
from hqts.solution import SolutionFile, read_solution, write_solution
from hqts.solver import Progress, solve
from hqts.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement, StoppingCriterion
from hqts.tsptw_io import read_tsptw

__version__ = "0.1.0"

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
