"""PyVRP (hybrid genetic search / iterated local search) as a CVRPTW baseline.

The instance's arrays are handed to :class:`pyvrp.ProblemData` as integers
(:func:`hqts.baselines.integer_data`; ×10, exact, under the DIMACS convention): one location
per node, the depot with window ``[ready_0, due_0]`` (the latest return), clients with their
demand, service duration and window on the start of service, and one vehicle type with
``num_vehicles`` vehicles of the instance's capacity. PyVRP's distance matrix is the
instance's cost matrix (:attr:`hqts.model.instance.Instance.cost`: distance, or duration when that
is the objective) and its duration matrix the travel times
(:attr:`~hqts.model.instance.Instance.duration`); both may be asymmetric, row = from. PyVRP adds
the service durations itself and lets vehicles wait. Only the cost matrix's total is
minimised (unit distance cost 1, unit duration cost 0, no fixed cost per vehicle).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hqts.base.errors import SolverUnavailableError
from hqts.baselines import BaselineResult, IntegerData, integer_data, judged
from hqts.model.instance import Instance


def build_problem_data(instance: Instance, data: IntegerData | None = None) -> Any:
    """The :class:`pyvrp.ProblemData` of an instance.

    Parameters
    ----------
    instance
        The problem.
    data
        Its integer form; default :func:`hqts.baselines.integer_data` of ``instance``.

    Raises
    ------
    SolverUnavailableError
        When ``pyvrp`` is not installed.
    """
    try:
        from pyvrp import Client, Depot, Location, ProblemData, VehicleType
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SolverUnavailableError(
            "PyVRP is not installed (pip install 'hqts[baselines]')"
        ) from exc

    d = integer_data(instance) if data is None else data
    cost: Any = d.cost  # PyVRP's stubs want ndarray[int]
    dur: Any = d.duration
    ready, due, service, demand = d.ready, d.due, d.service, d.demand
    xy = instance.coords if instance.coords is not None else np.zeros((instance.num_nodes, 2))
    locations = [Location(float(x), float(y)) for x, y in xy]
    depots = [Depot(location=0, tw_early=int(ready[0]), tw_late=int(due[0]))]
    clients = [
        Client(
            location=i,
            delivery=[int(demand[i])],
            service_duration=int(service[i]),
            tw_early=int(ready[i]),
            tw_late=int(due[i]),
        )
        for i in range(1, instance.num_nodes)
    ]
    vehicles = [
        VehicleType(
            num_available=d.num_vehicles,
            capacity=[d.capacity],
            tw_early=int(ready[0]),
            tw_late=int(due[0]),
        )
    ]
    return ProblemData(locations, clients, depots, vehicles, [cost], [dur])


def solve_pyvrp(instance: Instance, time_limit_s: float, seed: int = 0) -> BaselineResult:
    """Solve a CVRPTW instance with PyVRP for ``time_limit_s`` seconds.

    Parameters
    ----------
    instance
        The problem (node 0 = depot).
    time_limit_s
        Wall-clock limit (``pyvrp.stop.MaxRuntime``).
    seed
        PyVRP's random seed.

    Returns
    -------
    BaselineResult
        Distance and feasibility per :func:`hqts.check.evaluation.check_solution`; ``info`` holds
        PyVRP's own ``objective`` (the total of the cost matrix, unscaled),
        ``pyvrp_feasible``, ``iterations``, the integer factors (``scale``,
        ``scale_exact``) and ``anytime_trace`` (:func:`feasible_trace`: when the best feasible
        cost improved, in seconds from the start of this call).

    Raises
    ------
    SolverUnavailableError
        When ``pyvrp`` is not installed.
    """
    t0 = time.perf_counter()
    ints = integer_data(instance)
    data = build_problem_data(instance, ints)
    import pyvrp
    from pyvrp.stop import MaxRuntime

    t_call = time.perf_counter()
    remaining = max(0.001, time_limit_s - (t_call - t0))
    res = pyvrp.solve(
        data, MaxRuntime(remaining), seed=int(seed), collect_stats=True, display=False
    )
    # PyVRP's statistics clock starts once its first local search is done: what the call
    # took beyond the search's own runtime came before it.
    setup = (t_call - t0) + max(0.0, time.perf_counter() - t_call - float(res.runtime))
    best = res.best
    info: dict[str, Any] = {
        "objective": best.distance() / ints.cost_scale,
        "pyvrp_feasible": bool(best.is_feasible()),
        "iterations": int(res.num_iterations),
        "seed_used": True,
        **ints.info(),
        "anytime_trace": feasible_trace(res.stats, ints.cost_scale, setup),
    }
    routes: list[list[int]] | None = None
    if best.is_complete():
        # Client activity k visits client k, i.e. customer k + 1 (the depot is location 0).
        routes = [
            [int(a.idx) + 1 for a in route if a.type == pyvrp.ActivityType.CLIENT]
            for route in best.routes()
        ]
    return judged("pyvrp", instance, routes, time.perf_counter() - t0, info)


def feasible_trace(stats: Any, cost_scale: float, offset_s: float = 0.0) -> list[list[float]]:
    """``[elapsed_s, cost]`` each time PyVRP's best feasible cost improved.

    Parameters
    ----------
    stats
        PyVRP's ``Result.stats`` (:class:`pyvrp.Statistics`, collected with
        ``collect_stats=True``): per iteration its duration (``runtimes``) and the best
        solution's penalised cost and feasibility (``data``). With unit distance cost and no
        other cost, a feasible solution's penalised cost is its cost matrix total.
    cost_scale
        The integer factor of the cost matrix (:attr:`hqts.baselines.IntegerData.cost_scale`).
    offset_s
        Seconds before PyVRP's statistics clock started (model building, first local search).

    Returns
    -------
    list of [float, float]
        Strictly decreasing costs (unscaled), at non-decreasing times; empty when the search
        never held a feasible solution (or collected no statistics).
    """
    out: list[list[float]] = []
    elapsed = float(offset_s)
    best = float("inf")
    for dt, datum in zip(stats.runtimes, stats.data, strict=False):
        elapsed += float(dt)
        if datum.best_feas and datum.best_cost / cost_scale < best:
            best = datum.best_cost / cost_scale
            out.append([round(elapsed, 4), best])
    return out
