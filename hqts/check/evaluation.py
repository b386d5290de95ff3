"""The independent solution checker: a plain re-simulation of every route.

This module deliberately shares no code with the search kernels (:mod:`hqts.search`), so
that it can judge their answers. Times follow Solomon's convention: a vehicle that arrives
before ``ready`` waits; service must *start* by ``due``; the vehicle must be back at the depot
by the depot's due date. Time advances by the travel-time matrix (``Instance.duration``); the
distance, the travel time and the objective's cost of a route are summed separately, every
arc read in its direction of travel.
"""

from __future__ import annotations

from collections.abc import Sequence

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.check.records import CheckReport as CheckReport
from hqts.check.records import RouteReport as RouteReport
from hqts.check.records import StopReport as StopReport
from hqts.check.records import exact_sum as exact_sum
from hqts.model.instance import Instance


def evaluate_route(instance: Instance, customers: Sequence[int]) -> RouteReport:
    """Simulate one route and report its schedule, load and violations.

    Parameters
    ----------
    instance
        The problem data.
    customers
        Customer numbers in visiting order (depot not included).

    Returns
    -------
    RouteReport
    """
    dist, dur = instance.distance, instance.duration
    time = float(instance.ready[0])
    prev = 0
    load = 0.0
    legs: list[float] = []
    travels: list[float] = []
    lateness = 0.0
    stops: list[StopReport] = []
    for c in (*customers, 0):
        c = int(c)
        legs.append(float(dist[prev, c]))
        travel = float(dur[prev, c])
        travels.append(travel)
        arrival = time + travel
        start = max(arrival, float(instance.ready[c])) if c != 0 else arrival
        wait = start - arrival
        late = max(0.0, start - float(instance.due[c]))
        lateness += late
        load += float(instance.demand[c])
        departure = start + float(instance.service[c])
        stops.append(StopReport(c, arrival, wait, start, departure, late, load))
        time = departure
        prev = c
    overload = max(0.0, load - instance.capacity)
    distance = exact_sum(instance, legs)
    duration = exact_sum(instance, travels)
    return RouteReport(
        tuple(int(c) for c in customers),
        distance,
        load,
        overload,
        tuple(stops),
        lateness,
        duration,
        duration if instance.objective == "duration" else distance,
    )


def route_distance(instance: Instance, customers: Sequence[int]) -> float:
    """The objective's cost of depot → ``customers`` → depot (its distance by default)."""
    dist = instance.cost
    prev = 0
    legs: list[float] = []
    for c in (*customers, 0):
        legs.append(float(dist[prev, c]))
        prev = int(c)
    return exact_sum(instance, legs)


def check_solution(instance: Instance, routes: Sequence[Sequence[int]]) -> CheckReport:
    """Check a whole solution independently of how it was found.

    Parameters
    ----------
    instance
        The problem data.
    routes
        Routes as lists of customer numbers ``1..n``; empty routes are ignored.

    Returns
    -------
    CheckReport
        With a human-readable line per violation in ``violations``. For an instance with a
        fleet, a :class:`hqts.check.fleet.FleetCheckReport`: ``routes[k]`` is then
        vehicle ``k``'s route (:func:`hqts.check.fleet.check_fleet_solution`).
    """
    if instance.fleet is not None:
        from hqts.check.fleet import check_fleet_solution

        return check_fleet_solution(instance, routes)
    n = instance.num_customers
    seen: dict[int, int] = {}
    unknown: list[int] = []
    reports: list[RouteReport] = []
    violations: list[str] = []
    for route in routes:
        if len(route) == 0:
            continue
        bad = [int(c) for c in route if not 1 <= int(c) <= n]
        if bad:
            unknown.extend(bad)
            continue
        for c in route:
            seen[int(c)] = seen.get(int(c), 0) + 1
        reports.append(evaluate_route(instance, route))
    missing = tuple(c for c in range(1, n + 1) if c not in seen)
    duplicated = tuple(sorted(c for c, k in seen.items() if k > 1))
    for k, rep in enumerate(reports, start=1):
        if rep.overload > FEASIBILITY_TOL:
            violations.append(
                f"route {k}: load {rep.load:g} exceeds capacity {instance.capacity:g} "
                f"by {rep.overload:g}"
            )
        for s in rep.late_stops:
            who = "depot (return)" if s.customer == 0 else f"customer {s.customer}"
            violations.append(
                f"route {k}: {who} starts service at {s.start:.1f}, "
                f"after its due date {instance.due[s.customer]:g} (late by {s.lateness:.1f})"
            )
    if unknown:
        violations.append(f"not customers of this instance (1..{n}): {sorted(set(unknown))}")
    if missing:
        violations.append(f"{len(missing)} customers not visited: {list(missing)}")
    if duplicated:
        violations.append(f"customers visited more than once: {list(duplicated)}")
    too_many = max(0, len(reports) - instance.num_vehicles)
    if too_many:
        violations.append(
            f"{len(reports)} routes, but the instance allows at most {instance.num_vehicles}"
        )
    total = exact_sum(instance, [r.distance for r in reports])
    duration = exact_sum(instance, [r.duration for r in reports])
    return CheckReport(
        routes=tuple(reports),
        distance=total,
        cost=duration if instance.objective == "duration" else total,
        duration=duration,
        missing=missing,
        duplicated=duplicated,
        unknown=tuple(sorted(set(unknown))),
        too_many_routes=too_many,
        violations=tuple(violations),
    )


def round_cost(instance: Instance, value: float) -> float:
    """Round a total the way it is reported: one decimal under DIMACS, else 4 decimals."""
    return round(value, 1) if instance.rounding == "dimacs" else round(value, 4)


def schedules(instance: Instance, routes: Sequence[Sequence[int]]) -> list[list[dict[str, float]]]:
    """Per route, per stop: when the vehicle arrives, waits, serves and leaves, and its load.

    One record per customer and a last one for the return to the depot (``customer`` 0),
    from the same simulation as :func:`check_solution`: ``arrival``, ``wait`` (before the
    window opens), ``start`` (of service), ``departure``, ``lateness`` (start after the due
    date; 0 on a feasible route), ``delivered`` (the route's demand served so far, this stop
    included) and ``on_board`` (what the vehicle still carries when it leaves).
    """
    out = []
    for route in routes:
        if not len(route):
            continue
        rep = evaluate_route(instance, route)
        out.append(
            [
                {
                    "customer": s.customer,
                    "arrival": s.arrival,
                    "wait": s.wait,
                    "start": s.start,
                    "departure": s.departure,
                    "lateness": s.lateness,
                    "delivered": s.load,
                    "on_board": rep.load - s.load,
                }
                for s in rep.stops
            ]
        )
    return out
