"""The checker's records: one stop, one route, one solution (:mod:`hqts.check.evaluation`).

They live apart from the checker so that the fleet checker (:mod:`hqts.check.fleet`) can
extend them while :func:`hqts.check.evaluation.check_solution` hands fleet instances to it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.instance import Instance


@dataclass(frozen=True)
class StopReport:
    """Schedule at one stop of a route.

    Attributes
    ----------
    customer
        Customer number ``1..n`` (0 for the return to the depot).
    arrival, wait, start, departure
        Arrival time, waiting time before ``ready``, start of service, end of service.
    lateness
        ``max(0, start - due)``; zero on a feasible route.
    load
        Cumulative load after this stop.
    """

    customer: int
    arrival: float
    wait: float
    start: float
    departure: float
    lateness: float
    load: float


@dataclass(frozen=True)
class RouteReport:
    """Evaluation of one route (depot → customers → depot).

    Attributes
    ----------
    customers
        The stops in order, without the depot.
    distance
        Total travel distance.
    load
        Total demand served.
    overload
        ``max(0, load - capacity)``.
    stops
        One :class:`StopReport` per customer, then one for the return to the depot.
    lateness
        Sum of all lateness, the return to the depot included.
    duration
        Total travel time (waiting and service not included).
    cost
        The objective's total: ``distance``, or ``duration`` when the instance minimises it.
    """

    customers: tuple[int, ...]
    distance: float
    load: float
    overload: float
    stops: tuple[StopReport, ...]
    lateness: float
    duration: float
    cost: float

    @property
    def time_feasible(self) -> bool:
        """No stop (nor the return to the depot) starts after its due date."""
        return self.lateness <= FEASIBILITY_TOL

    @property
    def feasible(self) -> bool:
        """Time windows and capacity both hold."""
        return self.time_feasible and self.overload <= FEASIBILITY_TOL

    @property
    def late_stops(self) -> list[StopReport]:
        """Stops that start after their due date."""
        return [s for s in self.stops if s.lateness > FEASIBILITY_TOL]


@dataclass(frozen=True)
class CheckReport:
    """Verdict on a whole solution.

    Attributes
    ----------
    routes
        One :class:`RouteReport` per non-empty route.
    distance
        Total distance of all routes.
    cost
        The objective's total (equals ``distance`` unless the instance minimises duration).
    duration
        Total travel time of all routes.
    missing, duplicated, unknown
        Customers never visited, visited more than once, and numbers that are not customers.
    too_many_routes
        Routes above the instance's vehicle limit (0 when within it).
    """

    routes: tuple[RouteReport, ...]
    distance: float
    cost: float
    duration: float
    missing: tuple[int, ...] = ()
    duplicated: tuple[int, ...] = ()
    unknown: tuple[int, ...] = ()
    too_many_routes: int = 0
    violations: tuple[str, ...] = field(default=())

    @property
    def feasible(self) -> bool:
        """Every customer once, every route feasible, within the vehicle limit."""
        return not self.violations

    @property
    def num_routes(self) -> int:
        return len(self.routes)


def exact_sum(instance: Instance, values: Sequence[float]) -> float:
    """Sum distances without float drift: ``math.fsum``, snapped to tenths under DIMACS.

    DIMACS distances are whole tenths, so their exact total is a whole number of tenths; a
    running ``+=`` of their binary approximations ends a few ulps off it (1637.6999999998
    instead of 1637.7), which a gap to the best-known value then shows as ``-0.00 %``. The
    correctly rounded ``fsum`` is snapped to the nearest tenth when it lies within ``1e-6``
    of one (explicit matrices that are not tenths are left alone).
    """
    total = math.fsum(values)
    if instance.rounding == "dimacs":
        tenth = round(total, 1)
        if abs(total - tenth) <= 1e-6:
            return tenth
    return total
