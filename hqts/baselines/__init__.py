"""Classical reference solvers with one interface: OR-Tools, PyVRP and VROOM.

Every baseline is a function ``solve_x(instance, time_limit_s, seed=0) -> BaselineResult``.
The solvers work on integer data (:func:`integer_data`): the cost matrix
(:attr:`hqts.model.instance.Instance.cost`), the travel times
(:attr:`~hqts.model.instance.Instance.duration`),
the windows and the service times, each multiplied by a power of ten. Under the DIMACS
convention every value has one decimal and the factor is :data:`SCALE`, so the integer
solvers see the very same instance. Every answer is judged again by the project's own
checker (:func:`hqts.check.evaluation.check_solution`) on the unscaled instance: the distance and
the feasibility reported are the checker's, never the solver's.

The solver packages are optional (extra ``baselines``); they are imported only when a
baseline is called, and a missing one raises :class:`hqts.base.errors.SolverUnavailableError`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from hqts.base.errors import SolverUnavailableError
from hqts.check.evaluation import check_solution, round_cost
from hqts.model.instance import Instance
from hqts.model.routes import Routes, normalize_routes

if TYPE_CHECKING:
    from hqts.baselines.ortools_solver import solve_ortools
    from hqts.baselines.pyvrp_solver import solve_pyvrp
    from hqts.baselines.vroom_solver import solve_vroom

#: Integer scaling of times, distances, demands: DIMACS distances have one decimal, so
#: ``round(SCALE * d)`` is exact and integer solvers see the very same instance.
SCALE = 10

#: Factors tried, smallest first, for data that are not whole at :data:`SCALE` (explicit
#: matrices of a road network, say): the first at which every value is whole is taken.
SCALES = (SCALE, 100, 1000, 10**4, 10**5, 10**6)

#: Largest integer handed to a solver: VROOM keeps matrices and windows in ``uint32``, and
#: staying within ``int32`` leaves OR-Tools and PyVRP room for sums along a route.
MAX_SCALED = 2**31 - 1

#: A value counts as whole when it lies this close to an integer after scaling (the binary
#: approximation of 14.1 times 10 is 141.00000000000003).
WHOLE_TOL = 1e-6

#: Baseline name -> ``module:function``, imported on first use.
BASELINES: dict[str, str] = {
    "ortools": "hqts.baselines.ortools_solver:solve_ortools",
    "pyvrp": "hqts.baselines.pyvrp_solver:solve_pyvrp",
    "vroom": "hqts.baselines.vroom_solver:solve_vroom",
}

BaselineSolver = Callable[[Instance, float, int], "BaselineResult"]


@dataclass(frozen=True)
class BaselineResult:
    """The answer of a baseline solver, as judged by the project's checker.

    Attributes
    ----------
    solver
        ``"ortools"``, ``"pyvrp"`` or ``"vroom"``.
    routes
        Non-empty routes, customer numbers ``1..n``.
    distance
        The objective's total (the distance, or the travel time when the instance minimises
        duration) per :func:`hqts.check.evaluation.check_solution` on the unscaled instance, rounded
        by :func:`hqts.check.evaluation.round_cost` (``inf`` when there is no solution).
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


def scaled(
    values: NDArray[np.float64] | float,
    scale: int = SCALE,
    rounding: Literal["nearest", "up", "down"] = "nearest",
) -> NDArray[np.int64]:
    """``values * scale`` as integers (exact for one-decimal data at the default scale).

    Parameters
    ----------
    values
        The data.
    scale
        The factor.
    rounding
        How a value that is not whole after scaling becomes one. Values within
        :data:`WHOLE_TOL` of an integer are that integer whatever the choice, so ``"up"`` and
        ``"down"`` differ from ``"nearest"`` only on data that cannot be represented.
    """
    x = np.asarray(values, dtype=np.float64) * scale
    near = np.rint(x)
    if rounding == "nearest":
        return near.astype(np.int64)
    move = np.ceil(x) if rounding == "up" else np.floor(x)
    return np.where(np.abs(x - near) <= WHOLE_TOL, near, move).astype(np.int64)


def choose_scale(*arrays: NDArray[np.float64] | float) -> tuple[int, bool]:
    """The factor of :data:`SCALES` that makes every value of ``arrays`` whole.

    Returns
    -------
    tuple of (int, bool)
        The smallest factor at which every value is within :data:`WHOLE_TOL` of an integer,
        and ``True``; when there is none, the largest factor whose scaled values stay within
        :data:`MAX_SCALED`, and ``False`` (rounding then loses at most ``0.5 / factor`` per
        value, 5e-7 at 10**6). The factor is :data:`SCALE` or more, except for values so
        large that ten times them would not fit: those get 1 (they are whole or rounded).
    """
    flat = [np.ravel(np.asarray(a, dtype=np.float64)) for a in arrays]
    values = np.concatenate(flat) if flat else np.zeros(1)
    biggest = float(np.max(np.abs(values))) if values.size else 0.0
    # Data in large whole units (metres over a continent, seconds over a year) stay exact at
    # factor 1, where ×10 would overflow VROOM's uint32.
    fits = [s for s in SCALES if biggest * s <= MAX_SCALED] or [1]
    for s in fits:
        x = values * s
        if np.all(np.abs(x - np.rint(x)) <= WHOLE_TOL):
            return s, True
    return fits[-1], False


@dataclass(frozen=True)
class IntegerData:
    """An instance as integers, the form every baseline solver takes.

    Times (travel, service, windows), costs and loads each have their own factor, chosen by
    :func:`choose_scale`. When a group of values is not whole at any factor, it is rounded
    the safe way: travel and service times, ready times and demands up, due dates and the
    capacity down, so that a route the solver finds feasible is feasible on the real data.
    Costs are rounded to the nearest integer. The checker judges every answer on the real
    data anyway.

    Attributes
    ----------
    time_scale, cost_scale, demand_scale
        The factors.
    exact
        Every value is whole at its factor (always so under DIMACS, at factor 10).
    cost
        ``(n+1, n+1)`` the minimised matrix, :attr:`hqts.model.instance.Instance.cost`.
    duration
        ``(n+1, n+1)`` travel times, :attr:`hqts.model.instance.Instance.duration`.
    ready, due, service, demand
        ``(n+1,)`` per node.
    capacity
        The vehicles' capacity.
    num_vehicles
        Vehicles offered to the solver: the instance's limit, at most one per customer.
    """

    time_scale: int
    cost_scale: int
    demand_scale: int
    exact: bool
    cost: NDArray[np.int64]
    duration: NDArray[np.int64]
    ready: NDArray[np.int64]
    due: NDArray[np.int64]
    service: NDArray[np.int64]
    demand: NDArray[np.int64]
    capacity: int
    num_vehicles: int

    def info(self) -> dict[str, Any]:
        """The factors, for a result's ``info``."""
        return {
            "scale": {"time": self.time_scale, "cost": self.cost_scale, "load": self.demand_scale},
            "scale_exact": self.exact,
        }


def integer_data(instance: Instance) -> IntegerData:
    """The integer form of ``instance`` (see :class:`IntegerData`)."""
    t_scale, t_exact = choose_scale(
        instance.duration, instance.ready, instance.due, instance.service
    )
    c_scale, c_exact = choose_scale(instance.cost)
    d_scale, d_exact = choose_scale(instance.demand, instance.capacity)
    return IntegerData(
        time_scale=t_scale,
        cost_scale=c_scale,
        demand_scale=d_scale,
        exact=t_exact and c_exact and d_exact,
        cost=scaled(instance.cost, c_scale),
        duration=scaled(instance.duration, t_scale, "up"),
        ready=scaled(instance.ready, t_scale, "up"),
        due=scaled(instance.due, t_scale, "down"),
        service=scaled(instance.service, t_scale, "up"),
        demand=scaled(instance.demand, d_scale, "up"),
        capacity=int(scaled(instance.capacity, d_scale, "down")),
        num_vehicles=max(1, min(instance.num_vehicles, instance.num_customers)),
    )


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
        distance=round_cost(instance, report.cost),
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
    # Lazy re-exports: importing hqts.baselines must not import ortools, pyvrp or vroom.
    if name in ("solve_ortools", "solve_pyvrp", "solve_vroom"):
        return get_baseline(name.removeprefix("solve_"))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BASELINES",
    "MAX_SCALED",
    "SCALE",
    "SCALES",
    "BaselineResult",
    "BaselineSolver",
    "IntegerData",
    "choose_scale",
    "get_baseline",
    "integer_data",
    "judged",
    "scaled",
    "solve_ortools",
    "solve_pyvrp",
    "solve_vroom",
]
