"""Immutable CVRPTW problem data and the distance conventions.

Node 0 is always the depot and nodes ``1..n`` are the customers, numbered as in the
VRPLIB ``.sol`` files. An instance has a distance and a travel-time (duration) matrix, either
possibly asymmetric; for coordinate instances both are the same rounded Euclidean matrix
(Solomon's convention). The objective is total distance, or total duration on request. The due
date of a node bounds the *start* of service there; the vehicle must be back at the depot by the
depot's due date. Time windows are checked against durations only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from hqts.model.fleet import Depot, Fleet, VehicleType
    from hqts.model.visits import Visits

Rounding = Literal["dimacs", "exact", "round"]
ROUNDINGS: tuple[Rounding, ...] = ("dimacs", "exact", "round")

Objective = Literal["distance", "duration"]
OBJECTIVES: tuple[Objective, ...] = ("distance", "duration")


def distance_matrix(
    coords: NDArray[np.float64], rounding: Rounding = "dimacs"
) -> NDArray[np.float64]:
    """Pairwise travel distances (= travel times) between all nodes.

    Parameters
    ----------
    coords
        ``(N, 2)`` array of node coordinates.
    rounding
        ``"dimacs"``: Euclidean distance truncated to one decimal, the convention of the
        best-known Solomon solutions (DIMACS implementation challenge); ``"exact"``: double
        precision Euclidean distance; ``"round"``: rounded to the nearest integer
        (``floor(d + 0.5)``, TSPLIB's ``nint``), the convention of the CVRPLIB X set.

    Returns
    -------
    numpy.ndarray
        ``(N, N)`` float64 matrix with a zero diagonal.
    """
    if rounding not in ROUNDINGS:
        raise ValueError(f"unknown rounding {rounding!r}; choose from {ROUNDINGS}")
    # Imported here: the CLI's parser imports this module, and numba takes a while to load.
    from hqts.model.distances import fill_distances

    coords = np.asarray(coords, dtype=np.float64)
    n = len(coords)
    dist = np.empty((n, n))
    fill_distances(
        np.ascontiguousarray(coords[:, 0]), np.ascontiguousarray(coords[:, 1]),
        ROUNDINGS.index(rounding), dist,
    )  # fmt: skip
    return dist


def _frozen(matrix: NDArray[np.float64]) -> NDArray[np.float64]:
    """``matrix`` itself when it is a read-only float64 array, else a float64 copy.

    The instance must not change under the caller's feet nor the caller's array under the
    instance's, so a writeable array is copied; a read-only one (the readers freeze the
    matrix they build) is taken as it is, which saves copying 200 MB at 5,000 customers.
    """
    if (
        isinstance(matrix, np.ndarray)
        and matrix.dtype == np.float64
        and not matrix.flags.writeable
        and matrix.base is None  # a read-only view may have a writeable base
    ):
        return matrix
    return np.array(matrix, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Instance:
    """A CVRPTW instance; node 0 is the depot.

    Attributes
    ----------
    name
        Instance name (``NAME`` field or file stem).
    coords
        ``(n+1, 2)`` coordinates, or ``None`` when the instance has only matrices; they are
        used for plots and, without explicit matrices, for the distances.
    demand
        ``(n+1,)`` demands, ``demand[0] == 0``.
    ready, due
        ``(n+1,)`` time windows: service at node ``i`` may start in ``[ready[i], due[i]]``.
        ``due[0]`` is the latest return to the depot.
    service
        ``(n+1,)`` service durations, ``service[0] == 0``.
    capacity
        Vehicle capacity ``Q`` (paper eq. 7).
    num_vehicles
        Maximum number of routes.
    rounding
        Distance convention, see :func:`distance_matrix`; only used when the distances are
        computed from ``coords``. Explicit matrices are taken as given.
    distance
        ``(n+1, n+1)`` travel distance, ``distance[i, j]`` from ``i`` to ``j`` (possibly
        asymmetric). Computed from ``coords`` when not given.
    source
        The file the instance was read from, if any.
    duration
        ``(n+1, n+1)`` travel time from ``i`` to ``j``; windows and the horizon are checked
        against it. Defaults to ``distance`` (the same array).
    objective
        ``"distance"`` (default) or ``"duration"``: which matrix's total is minimised.
    fleet
        ``None`` (default) for today's CVRPTW: node 0 the depot, ``num_vehicles`` identical
        vehicles of ``capacity``. Otherwise a :class:`hqts.model.fleet.Fleet`: nodes
        ``0 .. num_depots - 1`` are its depots, and ``demand``, ``capacity`` and
        ``num_vehicles`` are its first load dimension, its largest capacity in it and its
        vehicle count (summaries only: the fleet's own fields are what is judged).
    visits
        ``None`` (default): every client must be served. Otherwise a
        :class:`hqts.model.visits.Visits`: optional clients with prizes and mutually
        exclusive groups (issue 29); the objective adds the prizes of the clients left out.
    """

    name: str
    coords: NDArray[np.float64] | None
    demand: NDArray[np.float64]
    ready: NDArray[np.float64]
    due: NDArray[np.float64]
    service: NDArray[np.float64]
    capacity: float
    num_vehicles: int
    rounding: Rounding = "dimacs"
    distance: NDArray[np.float64] = field(default=None, repr=False)  # type: ignore[arg-type]
    source: Path | None = None
    duration: NDArray[np.float64] = field(default=None, repr=False)  # type: ignore[arg-type]
    objective: Objective = "distance"
    fleet: Fleet | None = None
    visits: Visits | None = None

    def __post_init__(self) -> None:
        for name in ("demand", "ready", "due", "service"):
            arr = np.array(getattr(self, name), dtype=np.float64)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.coords is not None:
            xy = np.array(self.coords, dtype=np.float64).reshape(-1, 2)
            xy.setflags(write=False)
            object.__setattr__(self, "coords", xy)
        if self.objective not in OBJECTIVES:
            raise ValueError(f"unknown objective {self.objective!r}; choose from {OBJECTIVES}")
        if self.distance is None:
            if self.coords is None:
                raise ValueError(f"{self.name}: an instance needs coordinates or a distance matrix")
            dist = distance_matrix(self.coords, self.rounding)
        else:
            dist = _frozen(self.distance)
        dist.setflags(write=False)
        object.__setattr__(self, "distance", dist)
        if self.duration is None:
            dur = dist  # the same array: code may test ``duration is distance``
        else:
            dur = _frozen(self.duration)
            dur.setflags(write=False)
        object.__setattr__(self, "duration", dur)
        object.__setattr__(self, "capacity", float(self.capacity))
        object.__setattr__(self, "num_vehicles", int(self.num_vehicles))

    @classmethod
    def from_arrays(
        cls,
        *,
        distance: NDArray[np.float64],
        duration: NDArray[np.float64] | None,
        demand: NDArray[np.float64],
        ready: NDArray[np.float64],
        due: NDArray[np.float64],
        service: NDArray[np.float64],
        capacity: float,
        num_vehicles: int,
        name: str = "instance",
        coords: NDArray[np.float64] | None = None,
        objective: Objective = "distance",
        vehicle_types: list[VehicleType] | tuple[VehicleType, ...] | None = None,
        num_depots: int = 1,
        depots: list[Depot] | tuple[Depot, ...] | None = None,
    ) -> Instance:
        """An instance from matrices, e.g. a road network's distances and travel times.

        Node 0 is the depot. Both matrices may be asymmetric; no rounding is applied. Every
        argument is checked (:func:`hqts.model.validation.check_arrays`); a bad one raises
        :class:`hqts.base.errors.InstanceError` naming the field.

        Parameters
        ----------
        distance, duration
            ``(n+1, n+1)`` travel distance and travel time from row to column. ``duration``
            ``None`` means travel time equals distance.
        demand, ready, due, service
            ``(n+1,)`` per node; ``ready[0], due[0]`` is the depot's horizon.
        capacity, num_vehicles
            One capacity for all vehicles, and how many there are.
        name, coords, objective
            See the class attributes.
        vehicle_types, num_depots, depots
            A real fleet (:mod:`hqts.model.fleet`): nodes ``0 .. num_depots - 1`` are depots, whose
            windows are ``ready``/``due`` unless ``depots`` gives them; ``demand`` may then be
            ``(n+1, D)``, one column per load dimension, and ``capacity``/``num_vehicles``
            are ignored (pass 0). See :func:`hqts.model.fleet.fleet_fields`.
        """
        if vehicle_types is not None or num_depots != 1 or depots is not None:
            from hqts.model.fleet import fleet_fields

            return cls(**fleet_fields(  # type: ignore[arg-type]
                distance=distance, duration=duration, demand=demand, ready=ready, due=due,
                service=service, vehicle_types=vehicle_types, num_depots=num_depots,
                depots=depots, name=name, coords=coords, objective=objective,
            ))  # fmt: skip
        from hqts.model.validation import check_arrays

        arrays = check_arrays(
            distance=distance, duration=duration, demand=demand, ready=ready, due=due,
            service=service, capacity=capacity, num_vehicles=num_vehicles, coords=coords,
        )  # fmt: skip
        return cls(
            name=name,
            rounding="exact",
            objective=objective,
            **arrays,  # type: ignore[arg-type]
        )

    @property
    def cost(self) -> NDArray[np.float64]:
        """The matrix whose total the search minimises (``distance`` or ``duration``)."""
        return self.duration if self.objective == "duration" else self.distance

    @property
    def has_coordinates(self) -> bool:
        """Whether the nodes have coordinates that can be drawn (not all at one point)."""
        return self.coords is not None and bool(np.ptp(self.coords, axis=0).max() > 0)

    @property
    def timed_by_distance(self) -> bool:
        """Whether travel time is the distance matrix itself (coordinate instances)."""
        return self.duration is self.distance

    @property
    def num_depots(self) -> int:
        """Number of depots: 1, or the fleet's (the first ``num_depots`` nodes)."""
        return 1 if self.fleet is None else self.fleet.num_depots

    @property
    def num_customers(self) -> int:
        """Number of customers ``n``: the nodes after the depots (``1`` to ``n`` with one depot)."""
        return len(self.demand) - self.num_depots

    @property
    def num_nodes(self) -> int:
        """Number of nodes including the depot, ``n + 1``."""
        return len(self.demand)

    def with_rounding(self, rounding: Rounding) -> Instance:
        """The same instance under another distance convention.

        Raises
        ------
        ValueError
            When the distances were given explicitly (e.g. a TSPTW travel-time matrix) rather
            than computed from the coordinates: there is nothing to round differently.
        """
        if rounding == self.rounding:
            return self
        if self.fleet is not None:
            raise ValueError(f"{self.name}: a fleet instance is read with its rounding")
        if self.visits is not None:
            raise ValueError(f"{self.name}: optional visits are read with their rounding")
        if (
            self.coords is None
            or not self.timed_by_distance
            or not np.array_equal(self.distance, distance_matrix(self.coords, self.rounding))
        ):
            raise ValueError(f"{self.name}: distances are explicit, not derived from coordinates")
        return Instance(
            name=self.name,
            coords=self.coords,
            demand=self.demand,
            ready=self.ready,
            due=self.due,
            service=self.service,
            capacity=self.capacity,
            num_vehicles=self.num_vehicles,
            rounding=rounding,
            source=self.source,
        )

    def subset(self, customers: list[int] | tuple[int, ...], name: str | None = None) -> Instance:
        """A smaller instance with the depot and the given customers (renumbered 1..k)."""
        if self.fleet is not None:
            raise ValueError(f"{self.name}: subsets of a fleet instance are not supported yet")
        if self.visits is not None:
            raise ValueError(f"{self.name}: subsets with optional visits are not supported yet")
        idx = [0, *customers]
        return Instance(
            name=name or f"{self.name}-sub{len(customers)}",
            coords=None if self.coords is None else self.coords[idx],
            demand=self.demand[idx],
            ready=self.ready[idx],
            due=self.due[idx],
            service=self.service[idx],
            capacity=self.capacity,
            num_vehicles=self.num_vehicles,
            rounding=self.rounding,
            distance=self.distance[np.ix_(idx, idx)],
            duration=None if self.timed_by_distance else self.duration[np.ix_(idx, idx)],  # type: ignore[arg-type]
            objective=self.objective,
            source=self.source,
        )
