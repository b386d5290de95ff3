"""Immutable CVRPTW problem data and the distance conventions.

Node 0 is always the depot and nodes ``1..n`` are the customers, numbered as in the
VRPLIB ``.sol`` files. Travel time equals distance (Solomon's convention). The due date of a
node bounds the *start* of service there; the vehicle must be back at the depot by the depot's
due date.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Rounding = Literal["dimacs", "exact"]
ROUNDINGS: tuple[Rounding, ...] = ("dimacs", "exact")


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
        precision Euclidean distance.

    Returns
    -------
    numpy.ndarray
        ``(N, N)`` float64 matrix with a zero diagonal.
    """
    if rounding not in ROUNDINGS:
        raise ValueError(f"unknown rounding {rounding!r}; choose from {ROUNDINGS}")
    coords = np.asarray(coords, dtype=np.float64)
    x, y = coords[:, 0], coords[:, 1]
    n = len(coords)
    dist = np.empty((n, n))
    # In blocks of rows: the result is the only N x N array (no N x N x 2 difference).
    step = max(1, (1 << 20) // max(1, n))
    for lo in range(0, n, step):
        hi = min(n, lo + step)
        dx = x[lo:hi, None] - x[None, :]
        dy = y[lo:hi, None] - y[None, :]
        block = np.sqrt(dx * dx + dy * dy)
        if rounding == "dimacs":
            # The tiny epsilon keeps values such as 12.3 (stored as 12.29999...) from
            # truncating one tenth too low; with integer coordinates an exact tenth only
            # occurs for integers.
            block = np.floor(block * 10.0 + 1e-7) / 10.0
        dist[lo:hi] = block
    return dist


@dataclass(frozen=True, eq=False)
class Instance:
    """A CVRPTW instance; node 0 is the depot.

    Attributes
    ----------
    name
        Instance name (``NAME`` field or file stem).
    coords
        ``(n+1, 2)`` coordinates.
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
        Distance convention, see :func:`distance_matrix`.
    distance
        ``(n+1, n+1)`` travel distance = travel time.
    source
        The file the instance was read from, if any.
    """

    name: str
    coords: NDArray[np.float64]
    demand: NDArray[np.float64]
    ready: NDArray[np.float64]
    due: NDArray[np.float64]
    service: NDArray[np.float64]
    capacity: float
    num_vehicles: int
    rounding: Rounding = "dimacs"
    distance: NDArray[np.float64] = field(default=None, repr=False)  # type: ignore[arg-type]
    source: Path | None = None

    def __post_init__(self) -> None:
        for name in ("coords", "demand", "ready", "due", "service"):
            arr = np.array(getattr(self, name), dtype=np.float64)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.distance is None:
            dist = distance_matrix(self.coords, self.rounding)
        else:
            dist = np.array(self.distance, dtype=np.float64)
        dist.setflags(write=False)
        object.__setattr__(self, "distance", dist)
        object.__setattr__(self, "capacity", float(self.capacity))
        object.__setattr__(self, "num_vehicles", int(self.num_vehicles))

    @property
    def num_customers(self) -> int:
        """Number of customers ``n`` (nodes ``1..n``)."""
        return len(self.demand) - 1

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
        if not np.array_equal(self.distance, distance_matrix(self.coords, self.rounding)):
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
        idx = [0, *customers]
        return Instance(
            name=name or f"{self.name}-sub{len(customers)}",
            coords=self.coords[idx],
            demand=self.demand[idx],
            ready=self.ready[idx],
            due=self.due[idx],
            service=self.service[idx],
            capacity=self.capacity,
            num_vehicles=self.num_vehicles,
            rounding=self.rounding,
            distance=self.distance[np.ix_(idx, idx)],
            source=self.source,
        )
