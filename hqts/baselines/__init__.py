"""Classical reference solvers with one interface: OR-Tools and PyVRP.

Every baseline is a function ``solve_x(instance, time_limit_s, seed=0) -> BaselineResult``.
The solvers work on integer data scaled by :data:`SCALE` (exact under the DIMACS convention,
where every distance has one decimal), and every answer is judged again by the project's own
checker (:func:`hqts.evaluation.check_solution`) on the unscaled instance: the distance and
the feasibility reported are the checker's, never the solver's.

The solver packages are optional (extra ``baselines``); they are imported only when a
baseline is called, and a missing one raises :class:`hqts.errors.SolverUnavailableError`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hqts.errors import SolverUnavailableError
from hqts.evaluation import check_solution, round_cost
from hqts.instance import Instance
from hqts.routes import Routes, normalize_routes

if TYPE_CHECKING:
    from hqts.baselines.ortools_solver import solve_ortools
    from hqts.baselines.pyvrp_solver import solve_pyvrp

#: Integer scaling of times, distances, demands: DIMACS distances have one decimal, so
#: ``round(SCALE * d)`` is exact and integer solvers see the very same instance.
SCALE = 10

#: Baseline name -> ``module:function``, imported on first use.
BASELINES: dict[str, str] = {
    "ortools": "hqts.baselines.ortools_solver:solve_ortools",
    "pyvrp": "hqts.baselines.pyvrp_solver:solve_pyvrp",
}

BaselineSolver = Callable[[Instance, float, int], "BaselineResult"]


@dataclass(frozen=True)
class BaselineResult:
    """The answer of a baseline solver, as judged by the project's checker.

    Attributes
    ----------
    solver
        ``"ortools"`` or ``"pyvrp"``.
    routes
        Non-empty routes, customer numbers ``1..n``.
    distance
        Total distance per :func:`hqts.evaluation.check_solution` on the unscaled instance,
        rounded by :func:`hqts.evaluation.round_cost` (``inf`` when there is no solution).
    feasible
        The checker's verdict (``False`` when the solver found nothing).
    runtime_s
        Wall-clock seconds of the solver call (model building included).
    info
        Solver-specific details: the solver's own objective, the first-solution strategy
        that worked, the violations found by the checker, ...
    """

    solver: str
    routes: Routes
    distance: float
    feasible: bool
    runtime_s: float
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def num_routes(self) -> int:
        """Number of vehicles used."""
        return len(self.routes)


def scaled(values: NDArray[np.float64] | float) -> NDArray[np.int64]:
    """``round(SCALE * values)`` as integers (exact for one-decimal data)."""
    return np.rint(np.asarray(values, dtype=np.float64) * SCALE).astype(np.int64)


def judged(
    solver: str,
    instance: Instance,
    routes: Sequence[Sequence[int]] | None,
    runtime_s: float,
    info: dict[str, Any],
) -> BaselineResult:
    """Build a :class:`BaselineResult` from a solver's routes, via the project's checker.

    Parameters
    ----------
    solver
        Name of the baseline.
    instance
        The unscaled instance.
    routes
        The solver's routes (customer numbers ``1..n``), or ``None`` when it found none.
    runtime_s
        Seconds spent.
    info
        Solver details; the checker's violations are added under ``"violations"``.
    """
    if routes is None:
        return BaselineResult(solver, (), float("inf"), False, runtime_s, {**info, "found": False})
    norm = normalize_routes(routes)
    report = check_solution(instance, norm)
    out = {**info, "found": True}
    if report.violations:
        out["violations"] = list(report.violations)
    return BaselineResult(
        solver=solver,
        routes=norm,
        distance=round_cost(instance, report.distance),
        feasible=report.feasible,
        runtime_s=runtime_s,
        info=out,
    )


def get_baseline(name: str) -> BaselineSolver:
    """The baseline solver function called ``name``.

    Raises
    ------
    SolverUnavailableError
        When ``name`` is unknown or its package is not installed.
    """
    try:
        target = BASELINES[name]
    except KeyError:
        raise SolverUnavailableError(
            f"unknown baseline {name!r}; choose from {sorted(BASELINES)}"
        ) from None
    module_name, func = target.split(":")
    module = importlib.import_module(module_name)
    solver: BaselineSolver = getattr(module, func)
    return solver


def __getattr__(name: str) -> Any:
    # Lazy re-exports: importing hqts.baselines must not import ortools or pyvrp.
    if name in ("solve_ortools", "solve_pyvrp"):
        return get_baseline(name.removeprefix("solve_"))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BASELINES",
    "SCALE",
    "BaselineResult",
    "BaselineSolver",
    "get_baseline",
    "judged",
    "scaled",
    "solve_ortools",
    "solve_pyvrp",
]
