""":func:`hqts.pipeline.solver.solve` on an instance with optional visits (issue 29).

Prize-collecting clients and mutually exclusive groups (:mod:`hqts.model.visits`; several
windows per client are groups of copies, :mod:`hqts.model.windows`) are searched by
:class:`hqts.search.visits_engine.VisitsEngine`, the fleet search with moves that decide who
is served. A homogeneous instance is given its one-type fleet first (:func:`search_instance`);
the routing phase and Fix-Route then see each route of served clients for its vehicle, as on a
fleet. The answer is judged on the instance as given by
:func:`hqts.check.visits.check_visits_solution`: ``Result.distance`` is the routes' cost plus
the uncollected prizes (PyVRP's objective), ``feasible`` its verdict (group rules included).
"""

from __future__ import annotations

import dataclasses

from hqts.check.visits import check_visits_solution
from hqts.model.fleet import default_fleet
from hqts.model.instance import Instance
from hqts.pipeline.result import Result


def search_instance(instance: Instance) -> Instance:
    """``instance`` as the fleet search takes it: with its one-type fleet when it has none
    (``num_vehicles`` vehicles of ``capacity`` at node 0, in the depot's window)."""
    if instance.fleet is not None:
        return instance
    fleet = default_fleet(
        float(instance.capacity),
        int(instance.num_vehicles),
        instance.demand,
        (float(instance.ready[0]), float(instance.due[0])),
    )
    return dataclasses.replace(instance, fleet=fleet)


def aligned_routes(instance: Instance, result: Result) -> list[tuple[int, ...]]:
    """A fleet result's routes, vehicle-aligned (one per vehicle, empty when unused)."""
    assert instance.fleet is not None
    out: list[tuple[int, ...]] = [() for _ in range(instance.fleet.num_vehicles)]
    for vehicle, route in zip(result.vehicles, result.routes, strict=True):
        out[vehicle] = tuple(route)
    return out


def visits_result(instance: Instance, inner: Result) -> Result:
    """The search's result (on :func:`search_instance`) judged on ``instance``.

    On a fleet instance the routes stay vehicle-named (``Result.vehicles``); on a
    homogeneous one they are plain routes, as :func:`hqts.pipeline.solver.solve` returns.
    """
    if instance.fleet is not None:
        report = check_visits_solution(instance, aligned_routes(instance, inner))
        return dataclasses.replace(inner, distance=report.cost, feasible=report.feasible)
    routes = tuple(tuple(int(c) for c in r) for r in inner.routes if len(r))
    report = check_visits_solution(instance, routes)
    return dataclasses.replace(
        inner, routes=routes, distance=report.cost, feasible=report.feasible, vehicles=()
    )


def tiny_visits_instance() -> Instance:
    """Twelve clients: four optional with prizes, a required group of three, an optional
    group of two (what :func:`warmup_visits` runs, and the tests' smallest case)."""
    import numpy as np

    from hqts.model.generator import tiny_instance
    from hqts.model.visits import ClientGroup, make_visits

    n = 12
    inst = tiny_instance("warmup-visits")
    prize = np.r_[0.0, np.zeros(5), [3.0, 30.0, 1.0, 25.0], np.zeros(3)]
    groups = (ClientGroup((6, 7, 8), required=False), ClientGroup((10, 11, 12)))
    prize[[10, 11, 12]] = 0.0
    required = [True] * 6 + [False] * 7
    visits = make_visits(n + 1, prize=prize, required=required, groups=groups)
    return dataclasses.replace(inst, visits=visits)
