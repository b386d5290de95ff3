"""The independent checker for real fleets (:mod:`hqts.model.fleet`): every route re-simulated.

Like :mod:`hqts.check.evaluation` it shares no code with any search. Route ``k`` is driven by
vehicle ``k`` (counted through the vehicle types in order, the vehicle-aligned ``.sol``), or
by the vehicle type given for it. Each route is judged against its vehicle type and depots:

* load in every dimension against the type's capacity;
* the client windows, the start depot's window and the shift: the vehicle leaves the start
  depot no earlier than both open, and is back at the end depot (at its last client for an
  open route) by the earlier of the depot's and the shift's close;
* the route's duration (end minus start, waiting and service included) against
  ``max_duration``, the start sliding within the shift so that no avoidable wait counts;
* its distance against ``max_distance``; the clients the type may serve;
* per type, no more vehicles used than ``num_available``.

The duration with a sliding start is the time-window segment concatenation of Vidal et al.
(2013, "A hybrid genetic algorithm with adaptive diversity management...", section 4) as
PyVRP's ``DurationSegment`` computes it; the earliest-start schedule, simulated stop by stop,
says where a window is missed and by how much. Cost per route: ``fixed_cost +
unit_distance_cost * distance + unit_duration_cost * duration`` (issue 28; PyVRP's
``CostEvaluator`` without penalties), in the instance's units (``Fleet.scale``); the duration
part adds ``unit_travel_cost * travel time`` (VROOM's ``per_hour``, :mod:`hqts.io.vroom_fleet`).
A ``max_travel_time`` bounds the travel time alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.check.records import CheckReport, RouteReport, StopReport
from hqts.model.fleet import INF, Fleet, VehicleType
from hqts.model.instance import Instance


@dataclass(frozen=True)
class FleetRouteReport(RouteReport):
    """One route of a fleet instance (:class:`~hqts.check.evaluation.RouteReport` plus the fleet).

    Attributes
    ----------
    vehicle
        The vehicle (0-based; ``Route #vehicle + 1`` of a vehicle-aligned ``.sol``).
    vehicle_type, start_depot, end_depot
        Its type index and depots (``end_depot`` ``None``: an open route).
    loads, capacity
        Load per dimension, and the type's capacity.
    start_time, end_time, route_duration
        Departure from the start depot (as late as waiting allows), end of the route, and
        their difference (PyVRP's route duration).
    fixed_cost, distance_cost, duration_cost
        The parts of ``cost``.
    violations
        One sentence per broken constraint, saying by how much.
    """

    vehicle: int = 0
    vehicle_type: int = 0
    start_depot: int = 0
    end_depot: int | None = 0
    loads: tuple[float, ...] = ()
    capacity: tuple[float, ...] = ()
    start_time: float = 0.0
    end_time: float = 0.0
    route_duration: float = 0.0
    fixed_cost: float = 0.0
    distance_cost: float = 0.0
    duration_cost: float = 0.0
    violations: tuple[str, ...] = ()

    @property
    def feasible(self) -> bool:
        """Every constraint of the route holds."""
        return not self.violations


@dataclass(frozen=True)
class FleetCheckReport(CheckReport):
    """A whole fleet solution: :class:`~hqts.check.evaluation.CheckReport` plus the cost parts.

    ``routes`` holds :class:`FleetRouteReport` objects, one per vehicle used; ``cost`` is the
    objective (fixed + distance + duration costs).
    """

    fixed_cost: float = 0.0
    distance_cost: float = 0.0
    duration_cost: float = 0.0
    vehicles_used: tuple[int, ...] = ()

    @property
    def fleet_routes(self) -> tuple[FleetRouteReport, ...]:
        """``routes``, typed as what they are."""
        return cast(tuple[FleetRouteReport, ...], self.routes)


@dataclass(frozen=True)
class _Segment:
    """A time-window segment: minimal duration, time warp, window of its start."""

    duration: float
    time_warp: float
    early: float
    late: float

    def then(self, other: _Segment, edge: float) -> _Segment:
        at_other = self.duration - self.time_warp + edge
        wait = max(other.early - at_other - self.late, 0.0)
        warp = max(self.early + at_other - other.late, 0.0)
        return _Segment(
            self.duration + other.duration + edge + wait,
            self.time_warp + other.time_warp + warp,
            max(other.early - at_other, self.early) - wait,
            min(other.late - at_other, self.late) + warp,
        )


def _fsum(instance: Instance, values: Sequence[float]) -> float:
    from hqts.check.records import exact_sum

    return exact_sum(instance, values)


def _windows(fleet: Fleet, vt: VehicleType) -> tuple[float, float, float, float]:
    """``(leave_early, leave_late, back_early, back_late)`` of the type's depots and shift."""
    s = fleet.depots[vt.start_depot]
    leave = (max(s.tw_early, vt.tw_early), min(s.tw_late, vt.tw_late))
    if vt.end_depot is None:
        return (*leave, -INF, vt.tw_late)
    e = fleet.depots[vt.end_depot]
    return (*leave, e.tw_early, min(e.tw_late, vt.tw_late))


def _min_duration(instance: Instance, vt: VehicleType, route: Sequence[int]) -> _Segment:
    """The route's segment: minimal duration over the start times the shift allows."""
    fleet = instance.fleet
    assert fleet is not None
    lo, hi, back_lo, back_hi = _windows(fleet, vt)
    seg = _Segment(0.0, 0.0, lo, hi)
    prev = vt.start_depot
    for c in route:
        node = _Segment(
            float(instance.service[c]), 0.0, float(instance.ready[c]), float(instance.due[c])
        )
        seg = seg.then(node, float(instance.duration[prev, c]))
        prev = c
    if vt.end_depot is not None:
        seg = seg.then(
            _Segment(0.0, 0.0, back_lo, back_hi), float(instance.duration[prev, vt.end_depot])
        )
    return seg


@dataclass
class _Walk:
    """The stop-by-stop schedule of a route from a given start, and what it broke."""

    stops: list[StopReport]
    legs: list[float]
    travels: list[float]
    loads: list[float]
    end_time: float
    violations: list[str]


def _walk(instance: Instance, vt: VehicleType, route: Sequence[int], start_time: float,
          where: str) -> _Walk:  # fmt: skip
    """Drive ``route`` leaving at ``start_time``: arrivals, waits, lateness, loads."""
    fleet = instance.fleet
    assert fleet is not None
    dist, dur = instance.distance, instance.duration
    _, _, back_lo, back_hi = _windows(fleet, vt)
    w = _Walk([], [], [], [0.0] * fleet.num_dimensions, start_time, [])
    time, prev = start_time, vt.start_depot
    for c in (int(c) for c in route):
        w.legs.append(float(dist[prev, c]))
        w.travels.append(float(dur[prev, c]))
        arrival = time + w.travels[-1]
        start = max(arrival, float(instance.ready[c]))
        late = max(0.0, start - float(instance.due[c]))
        for k in range(len(w.loads)):
            w.loads[k] += float(fleet.demand[c, k])
        time, prev = start + float(instance.service[c]), c
        w.stops.append(StopReport(c, arrival, start - arrival, start, time, late, w.loads[0]))
        if late > FEASIBILITY_TOL:
            w.violations.append(
                f"{where}: client {c} starts service at {_n(start)}, after its "
                f"due date {_n(instance.due[c])} (late by {_n(late)})"
            )
        if not vt.may_serve(c):
            w.violations.append(
                f"{where}: client {c} may not be served by its vehicle type (site dependence)"
            )
    if vt.end_depot is None:
        late = max(0.0, time - back_hi)
        if late > FEASIBILITY_TOL:
            w.violations.append(
                f"{where}: the open route ends at {_n(time)}, after the "
                f"shift's end {_n(back_hi)} (late by {_n(late)})"
            )
        w.end_time = time
        return w
    e = vt.end_depot
    w.legs.append(float(dist[prev, e]))
    w.travels.append(float(dur[prev, e]))
    arrival = time + w.travels[-1]
    late = max(0.0, arrival - back_hi)
    w.end_time = max(arrival, back_lo)
    w.stops.append(
        StopReport(e, arrival, w.end_time - arrival, w.end_time, w.end_time, late, w.loads[0])
    )
    if late > FEASIBILITY_TOL:
        w.violations.append(
            f"{where}: back at depot {e} at {_n(arrival)}, after the depot's "
            f"and shift's close {_n(back_hi)} (late by {_n(late)})"
        )
    return w


def _limits(vt: VehicleType, w: _Walk, distance: float, duration: float, where: str) -> list[str]:
    """Capacity per dimension, maximum duration, travel time and distance."""
    out = []
    for k, (load, cap) in enumerate(zip(w.loads, vt.capacity, strict=True)):
        if load > cap + FEASIBILITY_TOL:
            dim = "" if len(w.loads) == 1 else f" in dimension {k + 1}"
            out.append(
                f"{where}: load {_n(load)}{dim} exceeds capacity {_n(cap)} by {_n(load - cap)}"
            )
    if duration > vt.max_duration + FEASIBILITY_TOL:
        out.append(
            f"{where}: duration {_n(duration)} exceeds the maximum "
            f"{_n(vt.max_duration)} by {_n(duration - vt.max_duration)}"
        )
    travel = math.fsum(w.travels)
    if travel > vt.max_travel_time + FEASIBILITY_TOL:
        out.append(
            f"{where}: travel time {_n(travel)} exceeds the maximum travel time "
            f"{_n(vt.max_travel_time)} by {_n(travel - vt.max_travel_time)}"
        )
    if distance > vt.max_distance + FEASIBILITY_TOL:
        out.append(
            f"{where}: distance {_n(distance)} exceeds the maximum "
            f"{_n(vt.max_distance)} by {_n(distance - vt.max_distance)}"
        )
    return out


def evaluate_fleet_route(
    instance: Instance, vehicle: int, vehicle_type: int, route: Sequence[int]
) -> FleetRouteReport:
    """Simulate one route of a fleet instance and judge it against its vehicle type.

    The schedule leaves the start depot as late as it can without arriving later at the end
    (PyVRP's start time), so that its end minus its start is the route's duration; a route
    that misses a window is shown from its earliest start, where each late stop says by how
    much.

    Parameters
    ----------
    instance
        With a fleet; nodes ``0 .. num_depots - 1`` are depots.
    vehicle, vehicle_type
        Who drives it (0-based vehicle, and its type index).
    route
        Client node indices in visiting order, no depot.
    """
    fleet = instance.fleet
    assert fleet is not None
    vt = fleet.vehicle_types[vehicle_type]
    where = f"Route #{vehicle + 1} (vehicle {vehicle + 1}, type {vehicle_type + 1})"
    seg = _min_duration(instance, vt, route)
    start_time = _windows(fleet, vt)[0]
    w = _walk(instance, vt, route, start_time, where)
    if seg.time_warp <= FEASIBILITY_TOL and not w.violations:
        # Leave as late as arriving no later allows (PyVRP's start time): the same end, and
        # end minus start is the route's duration.
        start_time = w.end_time - seg.duration
        w = _walk(instance, vt, route, start_time, where)
    distance = _fsum(instance, w.legs)
    duration = seg.duration
    violations = w.violations + _limits(vt, w, distance, duration, where)
    fixed = vt.fixed_cost
    dist_cost = vt.unit_distance_cost * distance
    # VROOM's per_hour charges travel time only (VehicleType.unit_travel_cost).
    dur_cost = vt.unit_duration_cost * duration + vt.unit_travel_cost * math.fsum(w.travels)
    return FleetRouteReport(
        customers=tuple(int(c) for c in route),
        distance=distance,
        load=w.loads[0],
        overload=max(0.0, w.loads[0] - vt.capacity[0]),
        stops=tuple(w.stops),
        lateness=sum(s.lateness for s in w.stops),
        duration=_fsum(instance, w.travels),
        cost=fixed + dist_cost + dur_cost,
        vehicle=vehicle,
        vehicle_type=vehicle_type,
        start_depot=vt.start_depot,
        end_depot=vt.end_depot,
        loads=tuple(w.loads),
        capacity=vt.capacity,
        start_time=start_time,
        end_time=w.end_time,
        route_duration=duration,
        fixed_cost=fixed,
        distance_cost=dist_cost,
        duration_cost=dur_cost,
        violations=tuple(violations),
    )


def _n(value: float) -> str:
    """A number as the messages show it: an integer without decimals, else 4 significant."""
    v = float(value)
    if math.isinf(v):
        return "inf"
    return f"{v:.0f}" if abs(v - round(v)) < 1e-9 else f"{v:.4g}" if abs(v) < 1e4 else f"{v:.1f}"


def check_fleet_solution(
    instance: Instance,
    routes: Sequence[Sequence[int]],
    vehicle_types: Sequence[int] | None = None,
) -> FleetCheckReport:
    """Check a whole fleet solution independently of how it was found.

    Parameters
    ----------
    instance
        With a fleet.
    routes
        Client node indices per route. Without ``vehicle_types``, ``routes[k]`` is driven by
        vehicle ``k`` (an empty route: the vehicle is unused), the vehicle-aligned ``.sol``.
    vehicle_types
        The type of each route instead (as PyVRP's ``Route(data, visits, vehicle_type)``);
        the routes of a type then take its vehicles in order.

    Returns
    -------
    FleetCheckReport
        ``violations`` has one sentence per broken constraint.
    """
    fleet = instance.fleet
    assert fleet is not None, "check_fleet_solution needs an instance with a fleet"
    per_vehicle = fleet.vehicle_types_per_vehicle()
    violations: list[str] = []
    assigned = _assign(fleet, routes, vehicle_types, per_vehicle, violations)
    d, n1 = fleet.num_depots, instance.num_nodes
    seen: dict[int, int] = {}
    unknown: list[int] = []
    reports: list[FleetRouteReport] = []
    for vehicle, t, route in assigned:
        bad = [int(c) for c in route if not d <= int(c) < n1]
        if bad:
            unknown.extend(bad)
            continue
        for c in route:
            seen[int(c)] = seen.get(int(c), 0) + 1
        rep = evaluate_fleet_route(instance, vehicle, t, route)
        reports.append(rep)
        violations.extend(rep.violations)
    missing = tuple(c for c in range(d, n1) if c not in seen)
    duplicated = tuple(sorted(c for c, k in seen.items() if k > 1))
    if unknown:
        violations.append(f"not clients of this instance ({d}..{n1 - 1}): {sorted(set(unknown))}")
    if missing:
        violations.append(f"{len(missing)} clients not visited: {list(missing)}")
    if duplicated:
        violations.append(f"clients visited more than once: {list(duplicated)}")
    parts = [
        _fsum(instance, [getattr(r, p) for r in reports])
        for p in ("fixed_cost", "distance_cost", "duration_cost")
    ]
    return FleetCheckReport(
        routes=tuple(reports),
        distance=_fsum(instance, [r.distance for r in reports]),
        cost=math.fsum(parts),
        duration=_fsum(instance, [r.route_duration for r in reports]),
        missing=missing,
        duplicated=duplicated,
        unknown=tuple(sorted(set(unknown))),
        too_many_routes=max(0, sum(1 for r in routes if len(r)) - fleet.num_vehicles),
        violations=tuple(violations),
        fixed_cost=parts[0],
        distance_cost=parts[1],
        duration_cost=parts[2],
        vehicles_used=tuple(
            sum(1 for r in reports if r.vehicle_type == t) for t in range(len(fleet.vehicle_types))
        ),
    )


def _assign(
    fleet: Fleet,
    routes: Sequence[Sequence[int]],
    vehicle_types: Sequence[int] | None,
    per_vehicle: list[int],
    violations: list[str],
) -> list[tuple[int, int, Sequence[int]]]:
    """``(vehicle, type, route)`` of each non-empty route; too many routes are violations."""
    out: list[tuple[int, int, Sequence[int]]] = []
    if vehicle_types is None:
        for k, route in enumerate(routes):
            if not len(route):
                continue
            if k >= len(per_vehicle):
                violations.append(
                    f"Route #{k + 1}: the instance has only {len(per_vehicle)} vehicles"
                )
                continue
            out.append((k, per_vehicle[k], route))
        return out
    if len(vehicle_types) != len(routes):
        raise ValueError(f"{len(routes)} routes but {len(vehicle_types)} vehicle types")
    first = [per_vehicle.index(t) for t in range(len(fleet.vehicle_types))]
    used = [0] * len(fleet.vehicle_types)
    for route, t in zip(routes, vehicle_types, strict=True):
        if not len(route):
            continue
        if not 0 <= t < len(fleet.vehicle_types):
            raise ValueError(f"vehicle type {t} is not in 0..{len(fleet.vehicle_types) - 1}")
        used[t] += 1
        if used[t] > fleet.vehicle_types[t].num_available:
            violations.append(
                f"vehicle type {t + 1}: {used[t]} routes, but only "
                f"{fleet.vehicle_types[t].num_available} available"
            )
            continue
        out.append((first[t] + used[t] - 1, t, route))
    return out


#: Source papers whose best-known costs some ``.sol`` files give in the paper's own units:
#: PyVRP's HFVRP files (Pessoa et al. 2018) multiply fixed and unit distance costs by 100
#: (``hfvrp/SOURCE-README.md``), and a ``Cost`` line with decimals is the paper's
#: ``(fixed + unit * exact distance) / 100`` to two decimals. The others are in PyVRP's units.
SOURCE_COST_DIVISOR = {"HFVRP": 100.0}


def source_cost(instance: Instance, report: FleetCheckReport) -> float | None:
    """The solution's cost in its source paper's units (:data:`SOURCE_COST_DIVISOR`).

    Unrounded Euclidean distances from the coordinates and the file's fixed costs (the
    instance's divided by ``Fleet.scale``); ``None`` when the instance has no such units.
    """
    fleet = instance.fleet
    if fleet is None or fleet.kind not in SOURCE_COST_DIVISOR or instance.coords is None:
        return None
    xy = instance.coords
    total: list[float] = []
    for r in report.fleet_routes:
        vt = fleet.vehicle_types[r.vehicle_type]
        nodes = [r.start_depot, *r.customers] + ([] if r.end_depot is None else [r.end_depot])
        legs = [math.dist(xy[a], xy[b]) for a, b in zip(nodes[:-1], nodes[1:], strict=True)]
        total.append(vt.fixed_cost / fleet.scale + vt.unit_distance_cost * math.fsum(legs))
    return math.fsum(total) / SOURCE_COST_DIVISOR[fleet.kind]


def cost_line_agrees(instance: Instance, report: FleetCheckReport, value: float) -> str | None:
    """How a ``.sol`` file's ``Cost`` value agrees with the recomputed cost, or ``None``.

    ``"pyvrp"`` when it is the cost in the instance's units (PyVRP's, ``Fleet.scale``),
    ``"source"`` when it is the cost in the source paper's units to two decimals.
    """
    if abs(value - report.cost) <= FEASIBILITY_TOL * max(1.0, abs(value)) * 1e-6 + FEASIBILITY_TOL:
        return "pyvrp"
    src = source_cost(instance, report)
    if src is not None and abs(round(src, 2) - value) < 0.005:
        return "source"
    return None
