"""Solomon-style random CVRPTW instances that are feasible by construction.

Customers lie on integer coordinates of a 100 x 100 grid with the depot in the middle,
spread uniformly (``"random"``, like Solomon's R sets), around a few centres
(``"clustered"``, like C) or half and half (``"mixed"``, like RC). Demands are integers
1..40; service takes 10 time units (90 for clustered instances, as in Solomon's C sets).

Time windows are built *around a plan*: a nearest-neighbour construction fills vehicles up
to capacity, each route gets a random departure time within the horizon, the plan is
simulated, and each customer's integer window is placed around its planned start of service
(narrow for ``"tight"``, wide for ``"loose"``). The plan is therefore a feasible solution,
returned beside the instance, and the depot's due date (the horizon) covers it.

The plan is simulated with *exact* Euclidean distances. DIMACS distances (truncated to one
decimal) are never longer, and an early vehicle only waits until a ``ready`` time that is at
most the planned start, so the plan stays feasible under both roundings.

:func:`generate_road_instance` (``hqts generate --matrix``) makes a road-like instance from
the same layouts: asymmetric distance and travel-time matrices (see its docstring).

The bundled demo instance ``hqts/data/demo.vrp`` was made with::

    hqts generate --customers 40 --kind mixed --windows tight --seed 2024 \\
        --name HQTS-M40-demo -o hqts/data/demo.vrp
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from hqts.model.instance import Instance, Rounding, distance_matrix
from hqts.model.validation import find_problem

logger = logging.getLogger(__name__)

Kind = Literal["random", "clustered", "mixed"]
Windows = Literal["tight", "loose"]
KINDS: tuple[Kind, ...] = ("random", "clustered", "mixed")
WINDOWS: tuple[Windows, ...] = ("tight", "loose")

#: Side of the square the customers lie in.
GRID = 100
#: Where the depot stands.
DEPOT = (50, 50)
#: Largest customer demand.
MAX_DEMAND = 40
#: Service time of customers in random / mixed instances, and in clustered ones.
SERVICE_RANDOM = 10
SERVICE_CLUSTERED = 90
#: Window width as a fraction of the horizon, drawn uniformly from these ranges.
WIDTH_FRACTION: dict[Windows, tuple[float, float]] = {
    "tight": (0.03, 0.08),
    "loose": (0.25, 0.50),
}
#: Narrowest window, so that tight windows on a short horizon are not points.
MIN_WIDTH = 10
#: The horizon is this many times the longest planned route, leaving room to shift routes.
HORIZON_FACTOR = 1.5


@dataclass(frozen=True)
class GeneratedInstance:
    """A generated instance with the plan its time windows were built around.

    Attributes
    ----------
    instance
        The CVRPTW instance.
    plan
        Feasible routes (customer numbers ``1..n``), one per vehicle used by the plan.
    """

    instance: Instance
    plan: tuple[tuple[int, ...], ...]


def demo_instance_path() -> Path:
    """Path of the bundled 40-customer demo instance ``hqts/data/demo.vrp``."""
    return Path(str(files("hqts").joinpath("data", "demo.vrp")))


def _coordinates(n: int, kind: Kind, rng: np.random.Generator) -> NDArray[np.float64]:
    if kind == "random":
        return rng.integers(0, GRID + 1, size=(n, 2)).astype(np.float64)
    if kind == "mixed":
        # Solomon's RC sets: part clustered, part uniform.
        n_clustered = n // 2
        return np.vstack(
            [
                _coordinates(n_clustered, "clustered", rng),
                _coordinates(n - n_clustered, "random", rng),
            ]
        )
    num_centres = int(np.clip(round(math.sqrt(n)), 2, 12)) if n > 1 else 1
    centres = rng.uniform(10, GRID - 10, size=(num_centres, 2))
    which = rng.integers(0, num_centres, size=n)
    pts = centres[which] + rng.normal(0.0, 5.0, size=(n, 2))
    return np.clip(np.rint(pts), 0, GRID)


def _nearest_neighbour_plan(
    dist: NDArray[np.float64], demand: NDArray[np.float64], capacity: float
) -> list[list[int]]:
    """Routes that each go to the nearest unvisited customer that still fits."""
    n = len(demand) - 1
    unvisited = np.ones(n + 1, dtype=bool)
    unvisited[0] = False
    routes: list[list[int]] = []
    while unvisited.any():
        route: list[int] = []
        load, here = 0.0, 0
        while True:
            fits = unvisited & (demand <= capacity - load)
            if not fits.any():
                break
            cand = np.where(fits, dist[here], np.inf)
            nxt = int(np.argmin(cand))
            route.append(nxt)
            unvisited[nxt] = False
            load += float(demand[nxt])
            here = nxt
        routes.append(route)
    return routes


def _route_times(
    route: list[int], dist: NDArray[np.float64], service: NDArray[np.float64], depart: float
) -> tuple[list[float], float]:
    """Start of service at each stop when nobody waits, and the return time."""
    t, prev = depart, 0
    starts: list[float] = []
    for c in route:
        t += float(dist[prev, c])
        starts.append(t)
        t += float(service[c])
        prev = c
    return starts, t + float(dist[prev, 0])


def _check_arguments(num_customers: int, kind: str, windows: str, capacity: float) -> None:
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}; choose from {KINDS}")
    if windows not in WINDOWS:
        raise ValueError(f"unknown windows {windows!r}; choose from {WINDOWS}")
    if num_customers < 1:
        raise ValueError(f"num_customers must be at least 1, got {num_customers}")
    if capacity < 1:
        raise ValueError(f"capacity must be at least 1, got {capacity}")


def _plan_windows(
    plan: list[list[int]],
    durations: list[float],
    exact: NDArray[np.float64],
    service: NDArray[np.float64],
    horizon: float,
    width: tuple[float, float],
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Windows around the plan's service starts: ``(ready, due, latest return)``.

    Each route departs at a random time, so that windows do not all sit near time 0; each
    window has a random width (a share ``width`` of the horizon, at least
    :data:`MIN_WIDTH`) and contains the planned start at a random place.
    """
    n1 = len(service)
    ready = np.zeros(n1)
    due = np.zeros(n1)
    latest_return = 0.0
    lo, hi = width
    for route, duration in zip(plan, durations, strict=True):
        depart = float(rng.integers(0, int(horizon - duration) + 1))
        starts, back = _route_times(route, exact, service, depart)
        latest_return = max(latest_return, back)
        for c, t in zip(route, starts, strict=True):
            w = max(float(MIN_WIDTH), rng.uniform(lo, hi) * horizon)
            offset = rng.uniform(0.0, 1.0) * w
            ready[c] = max(0.0, math.floor(t - offset))
            due[c] = min(horizon, max(math.ceil(t), math.ceil(ready[c] + w)))
    return ready, due, latest_return


def _customers(
    num_customers: int, kind: Kind, windows: Windows, capacity: float, rng: np.random.Generator
) -> tuple[int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Checked arguments, then ``(n, coords, demand, service)``, depot first: what both
    generators draw before their matrices, in the same order from ``rng``."""
    _check_arguments(num_customers, kind, windows, capacity)
    n = int(num_customers)
    coords = np.vstack([np.asarray([DEPOT], dtype=np.float64), _coordinates(n, kind, rng)])
    max_demand = min(MAX_DEMAND, int(capacity))
    demand = np.concatenate([[0.0], rng.integers(1, max_demand + 1, size=n).astype(np.float64)])
    service_time = SERVICE_CLUSTERED if kind == "clustered" else SERVICE_RANDOM
    service = np.full(n + 1, float(service_time))
    service[0] = 0.0
    return n, coords, demand, service


def generate_instance(
    num_customers: int,
    kind: Kind = "mixed",
    windows: Windows = "tight",
    capacity: float = 200,
    *,
    rng: np.random.Generator,
    name: str | None = None,
    rounding: Rounding = "dimacs",
) -> GeneratedInstance:
    """Generate a feasible Solomon-style CVRPTW instance and the plan behind its windows.

    Parameters
    ----------
    num_customers
        Number of customers ``n`` (at least 1).
    kind
        ``"random"``, ``"clustered"`` or ``"mixed"`` customer locations.
    windows
        ``"tight"`` (width 3-8 % of the horizon, at least 10) or ``"loose"`` (25-50 %).
    capacity
        Vehicle capacity; demands never exceed it.
    rng
        The only source of randomness: the same generator state gives the same instance.
    name
        Instance name; default ``HQTS-<R|C|M><n>``.
    rounding
        Distance convention of the returned :class:`~hqts.model.instance.Instance`. The plan is
        feasible under both conventions.

    Returns
    -------
    GeneratedInstance
        The instance (``num_vehicles`` is the plan's route count plus a quarter, at least
        one spare) and the plan.

    Raises
    ------
    ValueError
        For an unknown ``kind`` or ``windows``, ``num_customers < 1`` or ``capacity < 1``.
    """
    n, coords, demand, service = _customers(num_customers, kind, windows, capacity, rng)

    exact = distance_matrix(coords, "exact")
    plan = _nearest_neighbour_plan(exact, demand, float(capacity))
    durations = [_route_times(r, exact, service, 0.0)[1] for r in plan]
    horizon = float(math.ceil(HORIZON_FACTOR * max(durations)))

    ready, due, latest_return = _plan_windows(
        plan, durations, exact, service, horizon, WIDTH_FRACTION[windows], rng
    )
    # Serving a customer alone may end later than on its planned route only when the
    # triangle inequality fails, which it cannot for exact distances; the max is a guard.
    alone = np.maximum(exact[0], ready) + service + exact[:, 0]
    due[0] = float(math.ceil(max(horizon, latest_return, float(alone[1:].max()))))

    letter = {"random": "R", "clustered": "C", "mixed": "M"}[kind]
    num_vehicles = len(plan) + max(1, math.ceil(0.25 * len(plan)))
    instance = Instance(
        name=name or f"HQTS-{letter}{n}", coords=coords, demand=demand, ready=ready, due=due,
        service=service, capacity=float(capacity), num_vehicles=num_vehicles, rounding=rounding,
    )  # fmt: skip
    problem = find_problem(instance)
    if problem is not None:  # pragma: no cover - would be a bug in the construction above
        raise RuntimeError(f"generated an infeasible instance: {problem.message}")
    logger.info("generated %s: %d customers (%s, %s windows), plan of %d routes, horizon %g",
                instance.name, n, kind, windows, len(plan), due[0])  # fmt: skip
    return GeneratedInstance(instance, tuple(tuple(r) for r in plan))


# --- road-like matrices (hqts generate --matrix) ---------------------------------------------

#: Metres per grid unit: the 100 x 100 grid is a 10 km square.
METRES_PER_UNIT = 100.0
#: Range of the per-arc detour factor: road distance over straight-line distance.
DETOUR = (1.15, 1.6)
#: Travel speed in m/s: ``SPEED_SHORT`` on short arcs (town streets), rising towards
#: ``SPEED_SHORT + SPEED_GAIN`` on long ones (main roads), each arc with its own noise.
SPEED_SHORT = 7.0
SPEED_GAIN = 9.0
SPEED_NOISE = 1.5
#: Seconds of service per time unit of the Solomon-style layouts (10 -> 300 s, 90 -> 2700 s).
SERVICE_SECONDS = 30


def road_matrices(
    coords: NDArray[np.float64], rng: np.random.Generator
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Road-like ``(distance, duration)``: whole metres and whole seconds, both asymmetric.

    ``distance[i, j]`` is the straight line (:data:`METRES_PER_UNIT` per grid unit) times a
    detour factor drawn for the arc ``i -> j`` alone, so the way back differs. The speed on
    an arc grows with its length (``SPEED_SHORT + SPEED_GAIN (1 - exp(-km / 3))``, plus
    noise drawn per arc): long arcs use faster roads, so travel time is not proportional to
    distance. Durations are rounded up, distances to the nearest metre; the diagonals are 0.
    Neither matrix need satisfy the triangle inequality.
    """
    straight = distance_matrix(coords, "exact") * METRES_PER_UNIT
    n1 = len(coords)
    detour = rng.uniform(DETOUR[0], DETOUR[1], size=(n1, n1))
    distance = np.rint(straight * detour)
    speed = SPEED_SHORT + SPEED_GAIN * (1.0 - np.exp(-distance / 3000.0))
    speed += rng.uniform(-SPEED_NOISE, SPEED_NOISE, size=(n1, n1))
    duration = np.ceil(distance / speed)
    np.fill_diagonal(distance, 0.0)
    np.fill_diagonal(duration, 0.0)
    return distance, duration


def generate_road_instance(
    num_customers: int,
    kind: Kind = "mixed",
    windows: Windows = "tight",
    capacity: float = 200,
    *,
    rng: np.random.Generator,
    name: str | None = None,
) -> GeneratedInstance:
    """A feasible CVRPTW on road-like matrices (:func:`road_matrices`) and its plan.

    The layout, demands and the plan-first construction of the windows are those of
    :func:`generate_instance`, in seconds (service :data:`SERVICE_SECONDS` per Solomon time
    unit) and metres. The plan is built and timed on the *durations*; windows, service times
    and the horizon are whole seconds. Because the matrices need not satisfy the triangle
    inequality, a customer's due date is widened, if need be, to the direct arrival from
    the depot, so that it can be served alone (widening never hurts the plan). The objective
    is distance; the coordinates are kept for plots.

    Parameters
    ----------
    num_customers, kind, windows, capacity, rng, name
        As for :func:`generate_instance`.

    Returns
    -------
    GeneratedInstance
        The instance (distance and duration differ) and its feasible plan.
    """
    n, coords, demand, service = _customers(num_customers, kind, windows, capacity, rng)
    service *= SERVICE_SECONDS
    distance, duration = road_matrices(coords, rng)
    plan = _nearest_neighbour_plan(duration, demand, float(capacity))
    lengths = [_route_times(r, duration, service, 0.0)[1] for r in plan]
    horizon = float(math.ceil(HORIZON_FACTOR * max(lengths)))
    ready, due, latest = _plan_windows(
        plan, lengths, duration, service, horizon, WIDTH_FRACTION[windows], rng
    )
    due[1:] = np.maximum(due[1:], np.ceil(duration[0, 1:]))
    alone = np.maximum(duration[0], ready) + service + duration[:, 0]
    due[0] = float(math.ceil(max(horizon, latest, float(due[1:].max()), float(alone[1:].max()))))
    letter = {"random": "R", "clustered": "C", "mixed": "M"}[kind]
    instance = Instance.from_arrays(
        distance=distance, duration=duration, demand=demand, ready=ready, due=due,
        service=service, capacity=float(capacity),
        num_vehicles=len(plan) + max(1, math.ceil(0.25 * len(plan))),
        name=name or f"HQTS-{letter}{n}-road", coords=coords,
    )  # fmt: skip
    problem = find_problem(instance)
    if problem is not None:  # pragma: no cover - would be a bug in the construction above
        raise RuntimeError(f"generated an infeasible instance: {problem.message}")
    return GeneratedInstance(instance, tuple(tuple(r) for r in plan))


def travel_time_view(instance: Instance) -> Instance:
    """The instance with its travel-time matrix as *the* matrix (VRPLIB holds only one).

    What ``hqts generate --matrix -o X.vrp`` writes: distance and travel time are both the
    durations, so the windows and the plan are as in the full problem, and the objective
    becomes total travel time.
    """
    return Instance(
        name=instance.name, coords=instance.coords, demand=instance.demand,
        ready=instance.ready, due=instance.due, service=instance.service,
        capacity=instance.capacity, num_vehicles=instance.num_vehicles, rounding="exact",
        distance=instance.duration, source=instance.source,
    )  # fmt: skip


def tiny_instance(name: str = "warmup") -> Instance:
    """Twelve random clients on a 10 x 10 grid: the warm-up's instance (seed 0)."""
    rng = np.random.default_rng(0)
    n = 12
    return Instance(
        name=name,
        coords=rng.integers(0, 10, size=(n + 1, 2)).astype(float),
        demand=np.r_[0.0, np.ones(n)],
        ready=np.zeros(n + 1),
        due=np.r_[1000.0, np.full(n, 500.0)],
        service=np.r_[0.0, np.ones(n)],
        capacity=5,
        num_vehicles=4,
    )
