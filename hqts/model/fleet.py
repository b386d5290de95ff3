"""Real fleets: vehicle types, several depots, shifts, route limits and costs per vehicle.

The model follows PyVRP's ``ProblemData`` (its ``depots`` and ``vehicle_types`` lists, see
``/work/shared/STYLE.md`` items 14-16): an :class:`~hqts.model.instance.Instance` may carry a
:class:`Fleet`. Without one it is today's CVRPTW, one depot (node 0) and ``num_vehicles``
identical vehicles of capacity ``capacity`` (:func:`default_fleet` spells that case out).

With a fleet, nodes ``0 .. num_depots - 1`` are the depots and the clients follow, the
numbering of PyVRP's VRPLIB dialect and of its vehicle-aligned ``.sol`` files. The objective is
the sum over the vehicles used of ``fixed_cost + unit_distance_cost * distance +
unit_duration_cost * duration`` (issue 28), where a route's duration is its end time minus its
start time, the start sliding within the shift so that no avoidable wait is counted.

Vehicles are counted through the types in order: vehicle ``k`` (0-based) is of the first type
``t`` with ``k < sum(num_available of types 0..t)``. Route ``#k + 1`` of a vehicle-aligned
``.sol`` is driven by vehicle ``k``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hqts.base.errors import InstanceError

if TYPE_CHECKING:
    from pathlib import Path


INF = math.inf


@dataclass(frozen=True)
class Depot:
    """A depot: where vehicles start and end, open in ``[tw_early, tw_late]``.

    Attributes
    ----------
    tw_early, tw_late
        A vehicle leaves this depot no earlier than ``tw_early`` and is back no later than
        ``tw_late``.
    name
        How messages call it (default ``"depot i"``, ``i`` its node index).
    """

    tw_early: float = 0.0
    tw_late: float = INF
    name: str = ""


@dataclass(frozen=True)
class VehicleType:
    """``num_available`` identical vehicles (PyVRP's ``VehicleType``).

    Attributes
    ----------
    num_available
        How many vehicles of this type exist.
    capacity
        One capacity per load dimension (the instance's ``Fleet.demand`` columns).
    start_depot
        Node index of the depot where the vehicles start.
    end_depot
        Node index of the depot where they end, or ``None`` for an open route (the route ends
        at its last client).
    tw_early, tw_late
        The shift: earliest departure from the start depot, latest arrival at the end (at the
        last client of an open route).
    max_duration
        Longest route: end time minus start time, waiting and service included.
    max_distance
        Longest route in distance.
    fixed_cost, unit_distance_cost, unit_duration_cost
        Cost of using one vehicle, per unit of distance and per unit of duration.
    allowed_clients
        The client nodes it may serve (site dependence), or ``None`` for all.
    name
        A label for messages and reports.
    max_travel_time
        Longest total travel time of a route, service and waiting excluded (VROOM's
        ``max_travel_time``; :attr:`max_duration` counts them).
    unit_travel_cost
        Cost per unit of travel time, service and waiting excluded (VROOM's ``per_hour``);
        counted in the route's duration cost.
    """

    num_available: int = 1
    capacity: tuple[float, ...] = (INF,)
    start_depot: int = 0
    end_depot: int | None = 0
    tw_early: float = 0.0
    tw_late: float = INF
    max_duration: float = INF
    max_distance: float = INF
    fixed_cost: float = 0.0
    unit_distance_cost: float = 1.0
    unit_duration_cost: float = 0.0
    allowed_clients: frozenset[int] | None = None
    name: str = ""
    max_travel_time: float = INF
    unit_travel_cost: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "capacity", tuple(float(c) for c in self.capacity))
        if self.allowed_clients is not None:
            object.__setattr__(
                self, "allowed_clients", frozenset(int(c) for c in self.allowed_clients)
            )

    def may_serve(self, client: int) -> bool:
        """Whether this type may visit ``client`` (site dependence)."""
        return self.allowed_clients is None or client in self.allowed_clients


@dataclass(frozen=True, eq=False)
class Fleet:
    """Depots, vehicle types and multi-dimensional demand of an instance.

    Attributes
    ----------
    depots
        One :class:`Depot` per depot node ``0 .. len(depots) - 1``.
    vehicle_types
        In vehicle order (see the module docstring).
    demand
        ``(num_nodes, num_dimensions)`` demand per load dimension; the depots' rows are 0.
    scale
        Every time, distance and fixed cost of the source file was multiplied by ``scale`` and
        rounded to an integer when read (PyVRP's ``round_func="exact"`` is 1000), so totals
        are exact integers; 1 when the values are as in the file.
    kind
        The file's ``TYPE`` (``"MDVRPTW"``, ``"HFVRP"``, ...), written back by the writer.
    """

    depots: tuple[Depot, ...]
    vehicle_types: tuple[VehicleType, ...]
    demand: NDArray[np.float64] = field(repr=False)
    scale: int = 1
    kind: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "depots", tuple(self.depots))
        object.__setattr__(self, "vehicle_types", tuple(self.vehicle_types))
        dem = np.array(self.demand, dtype=np.float64)
        if dem.ndim == 1:
            dem = dem[:, None]
        dem.setflags(write=False)
        object.__setattr__(self, "demand", dem)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Fleet):
            return NotImplemented
        return (
            self.depots == other.depots
            and self.vehicle_types == other.vehicle_types
            and self.demand.shape == other.demand.shape
            and bool(np.array_equal(self.demand, other.demand))
            and self.scale == other.scale
            and self.kind == other.kind
        )

    __hash__ = None  # type: ignore[assignment]

    @property
    def num_depots(self) -> int:
        return len(self.depots)

    @property
    def num_dimensions(self) -> int:
        """Number of load dimensions."""
        return int(self.demand.shape[1])

    @property
    def num_vehicles(self) -> int:
        """All vehicles of all types."""
        return sum(vt.num_available for vt in self.vehicle_types)

    def vehicle_type_of(self, vehicle: int) -> int:
        """The type index of vehicle ``vehicle`` (0-based, counted through the types)."""
        if vehicle < 0:
            raise IndexError(vehicle)
        seen = 0
        for t, vt in enumerate(self.vehicle_types):
            seen += vt.num_available
            if vehicle < seen:
                return t
        raise IndexError(vehicle)

    def vehicle_types_per_vehicle(self) -> list[int]:
        """``out[k]`` is the type of vehicle ``k``."""
        return [t for t, vt in enumerate(self.vehicle_types) for _ in range(vt.num_available)]

    @property
    def is_homogeneous(self) -> bool:
        """Today's problem: one depot, one type with a closed route and no other limit."""
        if self.num_depots != 1 or len(self.vehicle_types) != 1 or self.num_dimensions != 1:
            return False
        vt = self.vehicle_types[0]
        plain = VehicleType(num_available=vt.num_available, capacity=vt.capacity)
        return vt == plain and self.depots[0].name == "" and self.scale == 1


def default_fleet(
    capacity: float, num_vehicles: int, demand: NDArray[np.float64], horizon: tuple[float, float]
) -> Fleet:
    """Today's CVRPTW as a fleet: one depot (node 0) and one type of ``num_vehicles``."""
    return Fleet(
        depots=(Depot(horizon[0], horizon[1]),),
        vehicle_types=(VehicleType(num_available=num_vehicles, capacity=(capacity,)),),
        demand=np.asarray(demand, dtype=np.float64),
    )


# --- validation ----------------------------------------------------------------------------


def _number(value: float, where: str, *, positive: bool = False, allow_inf: bool = False) -> None:
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise InstanceError(f"must be a finite number, got {value!r}", field=where)
    if v < 0 or (positive and v == 0):
        raise InstanceError(
            f"must be {'positive' if positive else '>= 0'}, got {value!r}", field=where
        )


def check_vehicle_type(vt: VehicleType, t: int, num_depots: int, num_nodes: int, dims: int) -> None:
    """Raise :class:`~hqts.base.errors.InstanceError` naming ``vehicle_types[t].<field>``."""
    w = f"vehicle_types[{t}]"
    if int(vt.num_available) != vt.num_available or vt.num_available < 1:
        raise InstanceError(
            f"must be a positive integer, got {vt.num_available!r}", field=f"{w}.num_available"
        )
    if len(vt.capacity) != dims:
        raise InstanceError(
            f"has {len(vt.capacity)} load dimension(s), but the demand has {dims}",
            field=f"{w}.capacity",
        )
    for k, c in enumerate(vt.capacity):
        _number(c, f"{w}.capacity[{k}]", allow_inf=True)
    for name, depot in (("start_depot", vt.start_depot), ("end_depot", vt.end_depot)):
        if depot is not None and not (int(depot) == depot and 0 <= depot < num_depots):
            raise InstanceError(
                f"is {depot!r}, not a depot (depots are nodes 0..{num_depots - 1})",
                field=f"{w}.{name}",
            )
    for name in ("tw_early", "tw_late", "max_duration", "max_distance", "max_travel_time"):
        _number(getattr(vt, name), f"{w}.{name}", allow_inf=name != "tw_early")
    if vt.tw_early > vt.tw_late:
        raise InstanceError(
            f"shift [{vt.tw_early:g}, {vt.tw_late:g}] ends before it starts", field=f"{w}.tw_early"
        )
    for name in ("fixed_cost", "unit_distance_cost", "unit_duration_cost", "unit_travel_cost"):
        _number(getattr(vt, name), f"{w}.{name}")
    if vt.allowed_clients is not None:
        for c in sorted(vt.allowed_clients):
            if c < num_depots:
                raise InstanceError(
                    f"lists node {c}, which is a depot, not a client", field=f"{w}.allowed_clients"
                )
            if c >= num_nodes:
                raise InstanceError(
                    f"lists node {c}; the nodes are 0..{num_nodes - 1}",
                    field=f"{w}.allowed_clients",
                )


def find_fleet_problem(
    fleet: Fleet, num_nodes: int, label: Callable[[int], str] = lambda i: f"node {i}"
) -> tuple[str, str, int | None] | None:
    """The first cross-field problem: ``(field, message, node or type index)`` or ``None``.

    Checks that the demand has one row per node and none negative, that the depots have no
    demand, that every dimension with a positive demand has a vehicle type with capacity in
    it, and that every client may be served by some type whose capacity holds its demand.
    ``label(i)`` names node ``i`` in the message (a file's 1-based id, say).
    """
    d = fleet.num_depots
    dem = fleet.demand
    if dem.shape[0] != num_nodes:
        return ("demand", f"has {dem.shape[0]} rows; there are {num_nodes} nodes", None)
    if not np.isfinite(dem).all() or (dem < 0).any():
        i = int(np.argwhere(~np.isfinite(dem) | (dem < 0))[0][0])
        return ("demand", f"{label(i)}'s demand must be finite and >= 0", i)
    if (dem[:d] != 0).any():
        i = int(np.argwhere(dem[:d] != 0)[0][0])
        return ("demand", f"depot {label(i)} has a demand; depots must have 0", i)
    caps = np.array([vt.capacity for vt in fleet.vehicle_types], dtype=np.float64)
    for k in range(fleet.num_dimensions):
        needed = np.flatnonzero(dem[:, k] > 0)
        if needed.size and not (caps[:, k] > 0).any():
            return (
                "demand",
                f"dimension {k + 1} has demand ({label(int(needed[0]))}) but no "
                "vehicle type has capacity in it",
                int(needed[0]),
            )
    for c in range(d, num_nodes):
        types = [vt for vt in fleet.vehicle_types if vt.may_serve(c)]
        if not types:
            return ("allowed_clients", f"no vehicle may serve client {label(c)}", c)
        if not any(bool(np.all(dem[c] <= np.array(vt.capacity))) for vt in types):
            return (
                "demand",
                f"client {label(c)}'s demand {_fmt_load(dem[c])} fits no vehicle "
                "type that may serve it",
                c,
            )
    for i, dep in enumerate(fleet.depots):
        if not dep.tw_early <= dep.tw_late:
            return (
                "depots",
                f"depot {label(i)}'s window [{dep.tw_early:g}, {dep.tw_late:g}] ends "
                "before it opens",
                i,
            )
    return None


def _fmt_load(values: Sequence[float] | NDArray[np.float64]) -> str:
    vals = [f"{float(v):g}" for v in values]
    return vals[0] if len(vals) == 1 else "(" + ", ".join(vals) + ")"


def validate_fleet(fleet: Fleet, num_nodes: int) -> None:
    """Raise :class:`~hqts.base.errors.InstanceError` naming the first bad field of a fleet."""
    if fleet.num_depots < 1:
        raise InstanceError("needs at least one depot", field="depots")
    if num_nodes <= fleet.num_depots:
        raise InstanceError("no clients: every node is a depot", field="depots")
    if not fleet.vehicle_types:
        raise InstanceError("needs at least one vehicle type", field="vehicle_types")
    for t, vt in enumerate(fleet.vehicle_types):
        check_vehicle_type(vt, t, fleet.num_depots, num_nodes, fleet.num_dimensions)
    problem = find_fleet_problem(fleet, num_nodes)
    if problem is not None:
        raise InstanceError(problem[1], field=problem[0])


def fleet_fields(
    *,
    distance: object,
    duration: object | None,
    demand: object,
    ready: object,
    due: object,
    service: object,
    vehicle_types: Sequence[VehicleType] | None,
    num_depots: int = 1,
    depots: Sequence[Depot] | None = None,
    name: str = "instance",
    coords: object | None = None,
    objective: str = "distance",
    scale: int = 1,
    kind: str = "",
    source: Path | None = None,
    rounding: str = "exact",
) -> dict[str, object]:
    """The fields of an :class:`~hqts.model.instance.Instance` with a :class:`Fleet`, checked.

    ``Instance(**fleet_fields(...))`` is the instance; :meth:`Instance.from_arrays` with
    ``vehicle_types`` calls it (returning fields, not an ``Instance``, keeps this module below
    the instance module).

    Nodes ``0 .. num_depots - 1`` are the depots. The matrices are taken as given (no
    rounding). A bad field raises :class:`~hqts.base.errors.InstanceError` naming it
    (``vehicle_types[1].capacity``, ``demand``, ``distance``, ...).

    Parameters
    ----------
    distance, duration
        ``(N, N)`` travel distance and time, row to column; ``duration`` ``None`` = distance.
    demand
        ``(N,)`` or ``(N, D)``: demand per node and load dimension.
    ready, due, service
        ``(N,)`` per node; a depot's ``ready``/``due`` is its opening window unless ``depots``
        is given.
    vehicle_types
        The types, in vehicle order; ``None`` is not allowed here.
    num_depots, depots, name, coords, objective, scale, kind, source, rounding
        See :class:`Fleet` and :class:`~hqts.model.instance.Instance` (``rounding`` only labels
        how the matrix was made; it is taken as given).
    """
    from hqts.model.validation import _matrix

    if not vehicle_types:
        raise InstanceError("a fleet needs at least one vehicle type", field="vehicle_types")
    if distance is None:
        raise InstanceError("is missing", field="distance")
    dist = _matrix("distance", distance, None)
    n1 = dist.shape[0]
    dur = None if duration is None else _matrix("duration", duration, n1)
    vec, due_v, dem = _node_arrays(n1, ready, due, service, demand)
    d = int(num_depots) if int(num_depots) == num_depots else -1
    depots = _depots_of(d, n1, depots, vec["ready"], due_v)
    if (vec["service"] < 0).any() or (vec["service"][:d] != 0).any():
        raise InstanceError("must be >= 0, and 0 at the depots", field="service")
    bad = np.flatnonzero(vec["ready"] > due_v)
    if bad.size:
        raise InstanceError(f"node {int(bad[0])} opens after it closes", field="ready/due")
    fleet = Fleet(tuple(depots), tuple(vehicle_types), dem, scale=scale, kind=kind)
    validate_fleet(fleet, n1)
    ready_v = vec["ready"].copy()
    for i, dep in enumerate(fleet.depots):
        ready_v[i], due_v[i] = dep.tw_early, dep.tw_late
    xy = _coords(coords, n1)
    caps = [vt.capacity[0] for vt in fleet.vehicle_types]
    if objective not in ("distance", "duration"):
        raise InstanceError(f"unknown objective {objective!r}", field="objective")
    return dict(
        name=name,
        coords=xy,
        demand=dem[:, 0],
        ready=ready_v,
        due=due_v,
        service=vec["service"],
        capacity=max(caps),
        num_vehicles=fleet.num_vehicles,
        rounding=rounding,
        distance=dist,
        source=source,
        duration=dur,  # None: travel time is the distance
        objective=objective,
        fleet=fleet,
    )


def _node_arrays(
    n1: int, ready: object, due: object, service: object, demand: object
) -> tuple[dict[str, NDArray[np.float64]], NDArray[np.float64], NDArray[np.float64]]:
    """The per-node arrays of :func:`fleet_fields`, checked: ``({ready, service}, due,
    demand)``; ``due`` may be infinite (no window), ``demand`` is ``(n1, D)``."""
    from hqts.model.validation import _vector

    vec = {k: _vector(k, v, n1) for k, v in (("ready", ready), ("service", service))}
    due_v = np.array(due, dtype=np.float64)
    if due_v.shape != (n1,) or np.isnan(due_v).any():
        raise InstanceError(f"must have {n1} numbers (inf allowed)", field="due")
    try:
        dem = np.array(demand, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InstanceError(f"not numbers ({exc})", field="demand") from None
    if dem.ndim == 1:
        dem = dem[:, None]
    if dem.ndim != 2 or dem.shape[0] != n1 or dem.shape[1] < 1:
        raise InstanceError(f"must be ({n1},) or ({n1}, D), got shape {dem.shape}", field="demand")
    return vec, due_v, dem


def _coords(coords: object | None, n1: int) -> NDArray[np.float64] | None:
    if coords is None:
        return None
    xy = np.array(coords, dtype=np.float64)
    if xy.shape != (n1, 2):
        raise InstanceError(f"must be {n1} x 2, got shape {xy.shape}", field="coords")
    return xy


def _depots_of(
    d: int,
    n1: int,
    depots: Sequence[Depot] | None,
    ready: NDArray[np.float64],
    due: NDArray[np.float64],
) -> Sequence[Depot]:
    """The depots: as given, or each depot node's ``[ready, due]`` as its opening window."""
    if not 1 <= d < n1:
        raise InstanceError(f"must be an integer in 1..{n1 - 1}", field="num_depots")
    if depots is None:
        return [Depot(float(ready[i]), float(due[i])) for i in range(d)]
    if len(depots) != d:
        raise InstanceError(f"has {len(depots)} entries; num_depots is {d}", field="depots")
    return depots
