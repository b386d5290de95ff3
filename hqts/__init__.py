"""hqts: Hybrid Quantum Tabu Search for CVRPTW and TSPTW.

The public API is re-exported here and loaded on first use, so that ``import hqts`` (and
the ``hqts`` command, whose clock starts in :mod:`hqts.cli`) pays only for what it uses:
the CQM side alone pulls in dimod and friends, about half a second of imports.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hqts import _deprecated

if TYPE_CHECKING:
    from hqts.base.errors import (
        HQTSError,
        InputError,
        InstanceError,
        SolutionFileError,
        SolverUnavailableError,
    )
    from hqts.check.evaluation import (
        CheckReport,
        RouteReport,
        StopReport,
        check_solution,
        evaluate_route,
    )
    from hqts.check.fleet import FleetCheckReport, check_fleet_solution
    from hqts.cqm import build_cvrptw_cqm, build_position_cqm, build_tsptw_cqm, make_sampler
    from hqts.io import (
        SolutionFile,
        read_instance,
        read_solution,
        read_tsptw,
        write_instance,
        write_solution,
    )
    from hqts.model.fleet import Depot, Fleet, VehicleType
    from hqts.model.generator import GeneratedInstance, demo_instance_path, generate_instance
    from hqts.model.instance import Instance, distance_matrix
    from hqts.model.validation import find_problem, validate_instance
    from hqts.pipeline.cache import CachedRoute, RouteCache
    from hqts.pipeline.result import Result, RunStats
    from hqts.pipeline.solver import Progress
    from hqts.pipeline.stop import (
        MaxIterations,
        MaxRuntime,
        MultipleCriteria,
        NoImprovement,
        StoppingCriterion,
    )
    from hqts.pipeline.workers import solve
    from hqts.routing import Router, RouteResult
    from hqts.routing.classical import ClassicalRouter
    from hqts.routing.cqm_router import CQMRouter, QUBORouter
    from hqts.routing.registry import FORMULATIONS, ROUTERS, SAMPLERS, make_router
    from hqts.routing.repair import RepairOutcome, fix_route
    from hqts.search.tabu import TabuParams

__version__ = "0.1.0"

# The modules' old flat paths (hqts.solver, hqts.instance, ...) keep working for one release.
_deprecated.install()

_LAZY = {
    "CQMRouter": "hqts.routing.cqm_router",
    "CachedRoute": "hqts.pipeline.cache",
    "CheckReport": "hqts.check.evaluation",
    "Depot": "hqts.model.fleet",
    "Fleet": "hqts.model.fleet",
    "FleetCheckReport": "hqts.check.fleet",
    "VehicleType": "hqts.model.fleet",
    "check_fleet_solution": "hqts.check.fleet",
    "ClassicalRouter": "hqts.routing.classical",
    "FORMULATIONS": "hqts.routing.registry",
    "GeneratedInstance": "hqts.model.generator",
    "HQTSError": "hqts.base.errors",
    "InputError": "hqts.base.errors",
    "Instance": "hqts.model.instance",
    "InstanceError": "hqts.base.errors",
    "MaxIterations": "hqts.pipeline.stop",
    "MaxRuntime": "hqts.pipeline.stop",
    "MultipleCriteria": "hqts.pipeline.stop",
    "NoImprovement": "hqts.pipeline.stop",
    "Progress": "hqts.pipeline.solver",
    "QUBORouter": "hqts.routing.cqm_router",
    "ROUTERS": "hqts.routing.registry",
    "RepairOutcome": "hqts.routing.repair",
    "Result": "hqts.pipeline.result",
    "RouteCache": "hqts.pipeline.cache",
    "RouteReport": "hqts.check.evaluation",
    "RouteResult": "hqts.routing",
    "Router": "hqts.routing",
    "RunStats": "hqts.pipeline.result",
    "SAMPLERS": "hqts.routing.registry",
    "SolutionFile": "hqts.io",
    "SolutionFileError": "hqts.base.errors",
    "SolverUnavailableError": "hqts.base.errors",
    "StopReport": "hqts.check.evaluation",
    "StoppingCriterion": "hqts.pipeline.stop",
    "TabuParams": "hqts.search.tabu",
    "build_cvrptw_cqm": "hqts.cqm",
    "build_position_cqm": "hqts.cqm",
    "build_tsptw_cqm": "hqts.cqm",
    "check_solution": "hqts.check.evaluation",
    "demo_instance_path": "hqts.model.generator",
    "distance_matrix": "hqts.model.instance",
    "evaluate_route": "hqts.check.evaluation",
    "find_problem": "hqts.model.validation",
    "fix_route": "hqts.routing.repair",
    "generate_instance": "hqts.model.generator",
    "make_router": "hqts.routing.registry",
    "make_sampler": "hqts.cqm",
    "read_instance": "hqts.io",
    "read_solution": "hqts.io",
    "read_tsptw": "hqts.io",
    "solve": "hqts.pipeline.workers",  # solver.solve, or the parallel search (workers > 1)
    "validate_instance": "hqts.model.validation",
    "write_instance": "hqts.io",
    "write_solution": "hqts.io",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hqts' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])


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
    "Depot",
    "Fleet",
    "FleetCheckReport",
    "VehicleType",
    "check_fleet_solution",
]
