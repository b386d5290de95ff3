"""Per-stop schedules of a solution: when each vehicle reaches each stop, against its window.

The times are the checker's (:func:`hqts.check.evaluation.evaluate_route`): travel time equals
distance, a vehicle that arrives before ``ready`` waits, the due date bounds the *start* of
service, and the vehicle must be back at the depot by the depot's due date. This module adds
what a page shows beside them: each stop's window, service and demand, slack and totals.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.check.evaluation import evaluate_route
from hqts.model.instance import Instance


@dataclass(frozen=True)
class StopTime:
    """One stop of a route's schedule.

    Attributes
    ----------
    node
        Customer number ``1..n``; 0 for the return to the depot.
    ready, due
        The stop's time window for the start of service.
    arrival
        When the vehicle gets there.
    wait
        Time spent waiting for ``ready``.
    start
        Start of service, ``max(arrival, ready)``.
    service
        Service duration.
    departure
        End of service, ``start + service``.
    demand
        Demand served here.
    load
        Cumulative load delivered after this stop.
    lateness
        ``max(0, start - due)``.
    """

    node: int
    ready: float
    due: float
    arrival: float
    wait: float
    start: float
    service: float
    departure: float
    demand: float
    load: float
    lateness: float

    @property
    def late(self) -> bool:
        """Service starts after the due date."""
        return self.lateness > FEASIBILITY_TOL

    @property
    def slack(self) -> float:
        """``due - start``: how much later service could start; negative when late."""
        return self.due - self.start


@dataclass(frozen=True)
class RouteSchedule:
    """The schedule of one route, depot to depot.

    Attributes
    ----------
    index
        1-based route number in the solution.
    depart
        When the vehicle leaves the depot (the depot's ready time).
    stops
        One :class:`StopTime` per customer, then one for the return to the depot.
    distance
        Travel distance of the route.
    capacity
        The vehicle's capacity.
    """

    index: int
    depart: float
    stops: tuple[StopTime, ...]
    distance: float
    capacity: float

    @property
    def customers(self) -> tuple[StopTime, ...]:
        """The stops without the return to the depot."""
        return self.stops[:-1]

    @property
    def load(self) -> float:
        """Total demand served."""
        return self.stops[-1].load

    @property
    def overloaded(self) -> bool:
        """The load exceeds the capacity."""
        return self.load > self.capacity + FEASIBILITY_TOL

    @property
    def end_time(self) -> float:
        """Arrival back at the depot."""
        return self.stops[-1].arrival

    @property
    def duration(self) -> float:
        """Time from leaving the depot to coming back."""
        return self.end_time - self.depart

    @property
    def slack(self) -> float:
        """The smallest ``due - start`` over the route's stops, the depot return included."""
        return min(s.slack for s in self.stops)

    @property
    def late_stops(self) -> tuple[StopTime, ...]:
        """Stops (the depot return included) whose service starts after the due date."""
        return tuple(s for s in self.stops if s.late)


def route_schedule(instance: Instance, customers: Sequence[int], index: int = 1) -> RouteSchedule:
    """Simulate one route and return its per-stop schedule.

    Parameters
    ----------
    instance
        The problem data.
    customers
        Customer numbers in visiting order, without the depot.
    index
        The route's 1-based number in its solution.

    Returns
    -------
    RouteSchedule
    """
    # The checker's own simulation (hqts.check.evaluation.evaluate_route), with each stop's window,
    # service and demand beside its times.
    rep = evaluate_route(instance, [int(c) for c in customers])
    depart = float(instance.ready[0])
    distance = rep.distance
    stops = [
        StopTime(
            node=st.customer,
            ready=float(instance.ready[st.customer]),
            due=float(instance.due[st.customer]),
            arrival=st.arrival,
            wait=st.wait,
            start=st.start,
            service=0.0 if st.customer == 0 else float(instance.service[st.customer]),
            departure=st.departure,
            demand=float(instance.demand[st.customer]),
            load=st.load,
            lateness=st.lateness,
        )
        for st in rep.stops
    ]
    return RouteSchedule(index, depart, tuple(stops), distance, float(instance.capacity))


def solution_schedule(instance: Instance, routes: Sequence[Sequence[int]]) -> list[RouteSchedule]:
    """The schedule of every non-empty route, numbered from 1 in the given order."""
    non_empty = [r for r in routes if len(r)]
    return [route_schedule(instance, r, k) for k, r in enumerate(non_empty, start=1)]
