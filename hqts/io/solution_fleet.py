"""The vehicle-aligned ``.sol`` of a fleet instance (PyVRP's mdvrptw, hfvrp, sdvrptw sets).

Layout::

    Route #1: 220 122 160
    Route #2:
    Route #3: 119 140 75
    Cost: 6655548

``Route #k`` is driven by vehicle ``k``, the vehicles counted through the vehicle types in
order (:mod:`hqts.model.fleet`); an empty route is an unused vehicle; the numbers are node indices
counted from 0 with the depots first (``0 .. num_depots - 1``), so the clients are
``num_depots .. num_nodes - 1``. With one depot these are today's customer numbers ``1..n``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from hqts.base.atomic import atomic_path
from hqts.base.errors import SolutionFileError
from hqts.model.instance import Instance

if TYPE_CHECKING:
    # A type only: hqts.io.solution hands vehicle-aligned files to this module.
    from hqts.io.solution import SolutionFile


def needs_vehicle_alignment(instance: Instance) -> bool:
    """Whether a ``.sol`` of this instance must say which vehicle drives each route: more
    than one vehicle type or depot. With one type any vehicle may drive any route."""
    fleet = instance.fleet
    return fleet is not None and (len(fleet.vehicle_types) > 1 or fleet.num_depots > 1)


def vehicle_routes(sol: SolutionFile, instance: Instance) -> tuple[tuple[int, ...], ...]:
    """The route of each vehicle (``num_vehicles`` entries, empty when unused).

    ``Route #k`` is vehicle ``k``; a file without labels is read by position.

    Raises
    ------
    SolutionFileError
        A route of a vehicle the instance does not have, or labels on some routes only.
    """
    fleet = instance.fleet
    assert fleet is not None
    count = fleet.num_vehicles
    labels = list(sol.labels) if len(sol.labels) == len(sol.routes) else [None] * len(sol.routes)
    lines = list(sol.lines) if len(sol.lines) == len(sol.routes) else [None] * len(sol.routes)
    labelled = [lab is not None for lab in labels]
    if any(labelled) and not all(labelled):
        k = labelled.index(False)
        raise SolutionFileError(
            "a vehicle-aligned .sol labels every route 'Route #k' (k = the vehicle)",
            sol.path,
            lines[k],
            "Route",
        )
    out: list[tuple[int, ...]] = [()] * count
    for pos, (label, route, line) in enumerate(zip(labels, sol.routes, lines, strict=True)):
        k = label if label is not None else pos + 1
        if not 1 <= k <= count:
            if len(route):
                raise SolutionFileError(
                    f"Route #{k}: the instance has {count} vehicles (Route #1..#{count})",
                    sol.path,
                    line,
                    "Route",
                )
            continue
        out[k - 1] = tuple(int(c) for c in route)
    return tuple(out)


def _plain(value: float) -> str:
    v = float(value)
    return str(int(v)) if v.is_integer() else repr(v)


def write_vehicle_solution(
    path: str | Path,
    instance: Instance,
    routes: Sequence[Sequence[int]],
    cost: float,
    unserved: Sequence[int] | None = None,
) -> None:
    """Write a vehicle-aligned ``.sol``: one ``Route #k`` line per vehicle, unused ones empty.

    Parameters
    ----------
    path
        Replaced whole, atomically (a failed write keeps any previous file).
    instance
        With a fleet.
    routes
        ``routes[k]``: the client node indices of vehicle ``k`` (at most ``num_vehicles``).
    cost
        The ``Cost`` line, in the instance's units.
    unserved
        The clients left out (an instance with optional visits): an ``Unserved:`` line.
    """
    fleet = instance.fleet
    assert fleet is not None
    if len(routes) > fleet.num_vehicles:
        raise ValueError(f"{len(routes)} routes, but the fleet has {fleet.num_vehicles} vehicles")
    text = []
    for k in range(fleet.num_vehicles):
        route = routes[k] if k < len(routes) else ()
        stops = " ".join(str(int(c)) for c in route)
        text.append(f"Route #{k + 1}: {stops}".rstrip())
    if unserved is not None:
        text.append(f"Unserved: {' '.join(str(int(c)) for c in unserved)}".rstrip())
    text.append(f"Cost: {_plain(cost)}")
    with atomic_path(path) as tmp:
        Path(tmp).write_text("\n".join(text) + "\n", encoding="utf-8")
