"""Google OR-Tools routing solver as a CVRPTW baseline (paper §V-C, Table VII).

The model is the textbook OR-Tools CVRPTW model on the instance's own arrays, as integers
(:func:`hqts.baselines.integer_data`; ×10, exact, under the DIMACS convention):

* arc cost ``i -> j`` = the cost matrix (:attr:`hqts.model.instance.Instance.cost`: distance, or
  duration when that is the objective), possibly asymmetric: only its total is minimised,
  no cost per vehicle, as for the best-known solutions;
* a ``Time`` dimension on its own transit callback, ``service(i) + duration(i, j)``
  (:attr:`~hqts.model.instance.Instance.duration`, which need not equal the distance), with
  waiting allowed (slack up to the horizon), the window ``[ready_i, due_i]`` on the *start*
  of service at each customer, and the return to the depot by ``due_0``;
* a ``Capacity`` dimension with the vehicle capacity;
* at most ``num_vehicles`` vehicles (unused ones cost nothing);
* guided local search until the time limit.

``PATH_CHEAPEST_ARC`` is tried first, on a probe share of the limit (:data:`PROBE_SHARE`);
when it finds a first solution the guided local search goes on from there for the rest of
the limit, and when it finds none the search is retried with ``PARALLEL_CHEAPEST_INSERTION``
on the time that is left. ``info["strategy"]`` records which strategy gave the answer and
``info["attempts"]`` every try.
"""

from __future__ import annotations

import logging
import time
from typing import Any

from hqts.base.errors import SolverUnavailableError
from hqts.baselines import BaselineResult, IntegerData, integer_data, judged
from hqts.model.instance import Instance

logger = logging.getLogger(__name__)

#: First-solution strategies tried in turn.
STRATEGIES = ("PATH_CHEAPEST_ARC", "PARALLEL_CHEAPEST_INSERTION")

#: Share of the time limit a strategy other than the last may spend before the next is tried.
PROBE_SHARE = 0.2

#: Shortest time given to a retry, so that it can at least build a first solution.
MIN_RETRY_S = 1.0


def solve_ortools(
    instance: Instance,
    time_limit_s: float,
    seed: int = 0,
    strategies: tuple[str, ...] = STRATEGIES,
) -> BaselineResult:
    """Solve a CVRPTW instance with the OR-Tools routing solver.

    Parameters
    ----------
    instance
        The problem (node 0 = depot).
    time_limit_s
        Wall-clock limit of the whole search. A strategy other than the last is given
        :data:`PROBE_SHARE` of it; when it finds a first solution the search continues from
        that solution for the rest of the limit, otherwise the next strategy gets what is left
        (at least :data:`MIN_RETRY_S`).
    seed
        Recorded only: the OR-Tools routing search has no random seed, its runs differ only
        through the wall-clock limit.
    strategies
        Names of ``FirstSolutionStrategy`` values, tried in order until one gives a solution.

    Returns
    -------
    BaselineResult
        Distance and feasibility per :func:`hqts.check.evaluation.check_solution`; ``info`` holds
        ``strategy``, ``attempts``, ``objective`` (the solver's own total of the cost matrix,
        unscaled), ``status`` and the integer factors (``scale``, ``scale_exact``).

    Raises
    ------
    SolverUnavailableError
        When ``ortools`` is not installed.
    """
    try:
        from ortools.constraint_solver import pywrapcp, routing_enums_pb2
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SolverUnavailableError(
            "OR-Tools is not installed (pip install 'hqts[baselines]')"
        ) from exc

    t0 = time.perf_counter()
    ints = integer_data(instance)
    manager, routing, num_vehicles = _build_model(instance.num_nodes, ints, pywrapcp)

    def search_params(strategy: str, seconds: float) -> Any:
        params = pywrapcp.DefaultRoutingSearchParameters()
        params.first_solution_strategy = getattr(routing_enums_pb2.FirstSolutionStrategy, strategy)
        params.local_search_metaheuristic = (
            routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
        )
        params.time_limit.FromMilliseconds(max(1, int(round(seconds * 1000))))
        params.log_search = False
        return params

    solution, used, attempts = _search(routing, strategies, search_params, time_limit_s, t0)
    routes: list[list[int]] | None = None
    info: dict[str, Any] = {
        "strategy": used,
        "attempts": attempts,
        "status": attempts[-1]["status"] if attempts else None,
        "seed_used": False,
        "num_vehicles": num_vehicles,
        **ints.info(),
    }
    if solution is not None:
        routes = _read_routes(solution, manager, routing, num_vehicles)
        info["objective"] = solution.ObjectiveValue() / ints.cost_scale
    return judged("ortools", instance, routes, time.perf_counter() - t0, info)


def _build_model(n1: int, d: IntegerData, pywrapcp: Any) -> tuple[Any, Any, int]:
    """The routing model of ``n1`` nodes: cost-matrix arc costs, a Time dimension on the
    durations and a Capacity dimension, all on the integers ``d``."""
    num_vehicles = d.num_vehicles
    ready, due, capacity = d.ready, d.due, d.capacity
    horizon = int(due[0])
    # Transit of the time dimension: service at the origin, then the travel time, a callback
    # of its own, since travel time need not be the arc cost.
    travel_time = d.duration + d.service[:, None]
    for i in range(n1):
        travel_time[i, i] = 0

    manager = pywrapcp.RoutingIndexManager(n1, num_vehicles, 0)
    routing = pywrapcp.RoutingModel(manager)
    # A transit matrix is read as matrix[from][to], so an asymmetric one keeps its direction.
    cost_cb = routing.RegisterTransitMatrix(d.cost.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(cost_cb)

    time_cb = routing.RegisterTransitMatrix(travel_time.tolist())
    routing.AddDimension(time_cb, horizon, horizon, False, "Time")
    time_dim = routing.GetDimensionOrDie("Time")
    for node in range(1, n1):
        time_dim.CumulVar(manager.NodeToIndex(node)).SetRange(int(ready[node]), int(due[node]))
    for v in range(num_vehicles):
        time_dim.CumulVar(routing.Start(v)).SetRange(int(ready[0]), horizon)
        time_dim.CumulVar(routing.End(v)).SetRange(int(ready[0]), horizon)
        routing.AddVariableMinimizedByFinalizer(time_dim.CumulVar(routing.Start(v)))
        routing.AddVariableMinimizedByFinalizer(time_dim.CumulVar(routing.End(v)))

    demand_cb = routing.RegisterUnaryTransitVector(d.demand.tolist())
    routing.AddDimensionWithVehicleCapacity(
        demand_cb, 0, [capacity] * num_vehicles, True, "Capacity"
    )
    return manager, routing, num_vehicles


def _search(
    routing: Any,
    strategies: tuple[str, ...],
    search_params: Any,
    time_limit_s: float,
    t0: float,
) -> tuple[Any, str | None, list[dict[str, Any]]]:
    """Try the first-solution strategies in turn; continue from the first that works."""
    attempts: list[dict[str, Any]] = []
    for k, strategy in enumerate(strategies):
        left = time_limit_s - (time.perf_counter() - t0)
        last = k == len(strategies) - 1
        # A strategy that cannot build a first solution would otherwise burn the whole
        # limit (PATH_CHEAPEST_ARC on R101 does): all but the last get a probe share only.
        budget = left if last else min(left, PROBE_SHARE * time_limit_s)
        if attempts:
            budget = max(MIN_RETRY_S, budget)
        ts = time.perf_counter()
        solution = routing.SolveWithParameters(search_params(strategy, budget))
        attempts.append(_attempt(routing, strategy, solution, ts))
        if solution is None:
            logger.info("OR-Tools: %s found no first solution (%s)", strategy,
                        attempts[-1]["status"])  # fmt: skip
            continue
        left = time_limit_s - (time.perf_counter() - t0)
        if not last and left > 0.05:
            # The probe found a first solution: carry on from it for the rest of the limit.
            ts = time.perf_counter()
            more = routing.SolveFromAssignmentWithParameters(
                solution, search_params(strategy, left)
            )
            attempts.append(_attempt(routing, f"{strategy} (continued)", more, ts))
            if more is not None and more.ObjectiveValue() <= solution.ObjectiveValue():
                solution = more
        return solution, strategy, attempts
    return None, None, attempts


def _attempt(routing: Any, strategy: str, solution: Any, started: float) -> dict[str, Any]:
    return {
        "strategy": strategy,
        "status": _status_name(routing),
        "found": solution is not None,
        "seconds": round(time.perf_counter() - started, 3),
    }


def _read_routes(solution: Any, manager: Any, routing: Any, num_vehicles: int) -> list[list[int]]:
    routes = []
    for v in range(num_vehicles):
        index = solution.Value(routing.NextVar(routing.Start(v)))
        route: list[int] = []
        while not routing.IsEnd(index):
            route.append(int(manager.IndexToNode(index)))
            index = solution.Value(routing.NextVar(index))
        if route:
            routes.append(route)
    return routes


def _status_name(routing: Any) -> str:
    """The routing model's status as text (its enum changed form across OR-Tools versions)."""
    status = routing.status()
    name = getattr(status, "name", None)
    if isinstance(name, str):
        return name
    try:
        from ortools.constraint_solver import routing_enums_pb2

        return str(routing_enums_pb2.RoutingSearchStatus.Value.Name(int(status)))
    except Exception:  # noqa: BLE001 - only a label
        return str(status)
