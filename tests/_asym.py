"""Asymmetric test instances, and a re-simulation that knows nothing of hqts's internals.

Road-like data: a distance matrix with a separate detour factor per directed arc, and travel
times from a separate speed per directed arc, so that ``d(i, j) != d(j, i)``,
``t(i, j) != t(j, i)`` and ``t != d``. Windows come from a random plan that the data keep
feasible, so that solvers can find a feasible answer but nothing about the order is easy.

:func:`simulate` is written from the problem's definition only (it imports nothing from
``hqts`` but the instance's arrays): the tests judge the search, the routers, the repair and
the checker by it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hqts.model.instance import Instance


def asymmetric_instance(
    n: int, seed: int, objective: str = "distance", route_size: int = 8
) -> Instance:
    """``n`` customers, asymmetric distances and durations, a feasible plan behind the windows."""
    rng = np.random.default_rng(seed)
    xy = np.vstack([[50.0, 50.0], rng.uniform(0, 100, size=(n, 2))])
    euclid = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    detour = rng.uniform(1.0, 1.5, size=(n + 1, n + 1))
    speed = rng.uniform(0.6, 1.4, size=(n + 1, n + 1))
    distance = np.round(euclid * detour, 1)
    duration = np.round(distance / speed, 1)
    np.fill_diagonal(distance, 0.0)
    np.fill_diagonal(duration, 0.0)
    service = np.r_[0.0, rng.integers(5, 15, size=n).astype(float)]
    demand = np.r_[0.0, rng.integers(1, 20, size=n).astype(float)]
    ready = np.zeros(n + 1)
    due = np.zeros(n + 1)
    order = rng.permutation(np.arange(1, n + 1))
    plan = [order[k : k + route_size] for k in range(0, n, route_size)]
    back = 0.0
    for route in plan:
        t, prev = 0.0, 0
        for c in route:
            t += duration[prev, c]
            ready[c] = max(0.0, t - rng.uniform(0, 60))
            due[c] = t + rng.uniform(0, 60)
            t += service[c]
            prev = c
        back = max(back, t + duration[prev, 0])
    due[0] = round(back * 1.3 + 50.0)
    capacity = max(float(demand[r].sum()) for r in plan) * 1.1
    return Instance.from_arrays(
        distance=distance, duration=duration, demand=demand, ready=np.round(ready, 1),
        due=np.round(due, 1), service=service, capacity=round(capacity), num_vehicles=len(plan) + 3,
        name=f"ASYM{n}-{seed}", coords=xy, objective=objective,  # type: ignore[arg-type]
    )  # fmt: skip


@dataclass(frozen=True)
class Simulated:
    """The re-simulation's verdict on routes: totals, and whether every rule holds."""

    distance: float
    duration: float
    excess: float
    warp: float
    late: bool
    every_customer_once: bool

    @property
    def feasible(self) -> bool:
        return self.every_customer_once and not self.late and self.excess <= 1e-9


def simulate(inst: Instance, routes: Sequence[Sequence[int]], whole: bool = True) -> Simulated:
    """Drive every route from the depot at its opening time, by the travel-time matrix.

    ``warp`` is the time warp (Vidal et al. 2013): arriving after a due date, the vehicle
    pays the difference and continues as if it had started at the due date. ``late`` says
    whether any service (or the return) starts after its due date when it does not.
    """
    dist, dur = np.asarray(inst.distance), np.asarray(inst.duration)
    ready, due, service, demand = inst.ready, inst.due, inst.service, inst.demand
    total_d = total_t = excess = warp = 0.0
    late = False
    for route in routes:
        if not len(route):
            continue
        t_warp = t_late = float(ready[0])
        prev = 0
        for c in [*route, 0]:
            total_d += float(dist[prev, c])
            total_t += float(dur[prev, c])
            t_warp += float(dur[prev, c])
            t_late += float(dur[prev, c])
            if c:
                t_warp = max(t_warp, float(ready[c]))
                t_late = max(t_late, float(ready[c]))
            if t_warp > due[c]:
                warp += t_warp - float(due[c])
                t_warp = float(due[c])
            late |= t_late > float(due[c]) + 1e-6
            t_warp += float(service[c])
            t_late += float(service[c])
            prev = c
        excess += max(0.0, float(demand[list(route)].sum()) - inst.capacity)
    visits = sorted(int(c) for r in routes for c in r)
    once = visits == list(range(1, inst.num_customers + 1)) if whole else True
    return Simulated(total_d, total_t, excess, warp, late, once)


def objective(inst: Instance, sim: Simulated) -> float:
    """The simulated total of the instance's objective."""
    return sim.duration if inst.objective == "duration" else sim.distance
