"""PyVRP (hybrid genetic search / iterated local search) as a CVRPTW baseline.

The instance's arrays are handed to :class:`pyvrp.ProblemData` as integers scaled by
:data:`hqts.baselines.SCALE` (exact under the DIMACS convention): one location per node, the
depot with window ``[ready_0, due_0]`` (the latest return), clients with their demand, service
duration and window on the start of service, and one vehicle type with ``num_vehicles``
vehicles of the instance's capacity. The duration matrix is the distance matrix (travel time
equals distance); PyVRP adds the service durations itself and lets vehicles wait. Only
distance is minimised (no fixed cost per vehicle).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hqts.baselines import SCALE, BaselineResult, judged, scaled
from hqts.errors import SolverUnavailableError
from hqts.instance import Instance


def build_problem_data(instance: Instance) -> Any:
    """The :class:`pyvrp.ProblemData` of an instance (integer data ×10).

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

    dist: Any = scaled(instance.distance)  # PyVRP's stubs want ndarray[int]
    ready = scaled(instance.ready)
    due = scaled(instance.due)
    service = scaled(instance.service)
    demand = scaled(instance.demand)
    dur: Any = dist if instance.timed_by_distance else scaled(instance.duration)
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
            num_available=max(1, min(instance.num_vehicles, instance.num_customers)),
            capacity=[int(scaled(instance.capacity))],
            tw_early=int(ready[0]),
            tw_late=int(due[0]),
        )
    ]
    return ProblemData(locations, clients, depots, vehicles, [dist], [dur])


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
        Distance and feasibility per :func:`hqts.evaluation.check_solution`; ``info`` holds
        PyVRP's own ``objective`` (unscaled), ``pyvrp_feasible`` and ``iterations``.

    Raises
    ------
    SolverUnavailableError
        When ``pyvrp`` is not installed.
    """
    t0 = time.perf_counter()
    data = build_problem_data(instance)
    import pyvrp
    from pyvrp.stop import MaxRuntime

    remaining = max(0.001, time_limit_s - (time.perf_counter() - t0))
    res = pyvrp.solve(data, MaxRuntime(remaining), seed=int(seed), display=False)
    best = res.best
    info: dict[str, Any] = {
        "objective": best.distance() / SCALE,
        "pyvrp_feasible": bool(best.is_feasible()),
        "iterations": int(res.num_iterations),
        "seed_used": True,
    }
    routes: list[list[int]] | None = None
    if best.is_complete():
        # Client activity k visits client k, i.e. customer k + 1 (the depot is location 0).
        routes = [
            [int(a.idx) + 1 for a in route if a.type == pyvrp.ActivityType.CLIENT]
            for route in best.routes()
        ]
    return judged("pyvrp", instance, routes, time.perf_counter() - t0, info)
