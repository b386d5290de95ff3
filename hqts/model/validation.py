"""Is an instance solvable at all? Checks of the model, apart from any file layout.

The readers call :func:`find_problem` so that a problem is reported at the line that
defines it; :func:`validate_instance` does the same for an instance built in Python.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from hqts.base.errors import InstanceError
from hqts.base.tolerances import FEASIBILITY_TOL


class InstanceArrays(Protocol):
    """The arrays :func:`find_problem` reads, as :class:`hqts.model.instance.Instance` holds them.

    A structural type, so that validation reads arrays and never imports the Instance (which
    itself calls :func:`check_arrays`).
    """

    @property
    def num_nodes(self) -> int: ...
    @property
    def demand(self) -> NDArray[np.float64]: ...
    @property
    def service(self) -> NDArray[np.float64]: ...
    @property
    def ready(self) -> NDArray[np.float64]: ...
    @property
    def due(self) -> NDArray[np.float64]: ...
    @property
    def capacity(self) -> float: ...
    @property
    def duration(self) -> NDArray[np.float64]: ...
    @property
    def source(self) -> Path | None: ...


@dataclass(frozen=True)
class InstanceProblem:
    """The first reason an instance cannot be solved.

    Attributes
    ----------
    node
        Index of the node concerned (0 = depot).
    category
        ``"demand"``, ``"service"`` or ``"window"``: which data is wrong.
    message
        A sentence for the user; it names the node as ``{label}``.
    """

    node: int
    category: str
    message: str


def find_problem(
    instance: InstanceArrays, labels: Sequence[str] | None = None
) -> InstanceProblem | None:
    """Look for data that make an instance impossible to solve.

    Checks, in this order: the depot has no demand and no service time; demands are not
    negative and fit in one vehicle; service times are not negative; ``ready <= due`` at every
    node; and every customer can be served on a route of its own (depot → customer → depot)
    with the instance's own distances: the earliest start ``max(ready_0 + d_0i, ready_i)``
    is at most ``due_i`` and that start plus ``service_i + d_i0`` is at most ``due_0``.

    Parameters
    ----------
    instance
        The data to check.
    labels
        How to name each node in messages (default ``"customer i"``).

    Returns
    -------
    InstanceProblem or None
        The first problem found, or ``None`` when the instance is sound.
    """
    n1 = instance.num_nodes
    names = (
        list(labels)
        if labels is not None
        else ["the depot"] + [f"customer {i}" for i in range(1, n1)]
    )
    demand, service = instance.demand, instance.service
    ready, due, cap = instance.ready, instance.due, instance.capacity

    def first(mask: np.ndarray) -> int | None:
        idx = np.flatnonzero(mask)
        return int(idx[0]) if idx.size else None

    if demand[0] != 0:
        return InstanceProblem(0, "demand", f"the depot's demand must be 0, got {demand[0]:g}")
    if service[0] != 0:
        return InstanceProblem(
            0, "service", f"the depot's service time must be 0, got {service[0]:g}"
        )
    if (i := first(demand < 0)) is not None:
        return InstanceProblem(i, "demand", f"{names[i]} has a negative demand {demand[i]:g}")
    if (i := first(demand > cap)) is not None:
        return InstanceProblem(
            i, "demand", f"{names[i]} has demand {demand[i]:g} > vehicle capacity {cap:g}"
        )
    if (i := first(service < 0)) is not None:
        return InstanceProblem(
            i, "service", f"{names[i]} has a negative service time {service[i]:g}"
        )
    if (i := first(ready > due)) is not None:
        return InstanceProblem(
            i, "window", f"{names[i]} has ready time {ready[i]:g} after due date {due[i]:g}"
        )
    dist = instance.duration
    start = np.maximum(ready[0] + dist[0, :], ready)
    if (i := first(start[1:] > due[1:] + FEASIBILITY_TOL)) is not None:
        i += 1
        return InstanceProblem(
            i,
            "window",
            f"{names[i]} cannot be served even on a route of its own: the earliest arrival "
            f"{start[i]:g} is after its due date {due[i]:g}",
        )
    back = start + service + dist[:, 0]
    if (i := first(back[1:] > due[0] + FEASIBILITY_TOL)) is not None:
        i += 1
        return InstanceProblem(
            i,
            "window",
            f"{names[i]} cannot be served even on a route of its own: the vehicle gets back "
            f"to the depot at {back[i]:g}, after the depot's due date {due[0]:g}",
        )
    return None


def validate_instance(instance: InstanceArrays) -> None:
    """Raise :class:`~hqts.base.errors.InstanceError` when :func:`find_problem` finds a problem.

    The error carries ``instance.source`` but no line (use :func:`hqts.io.read_instance` for that).
    """
    problem = find_problem(instance)
    if problem is not None:
        raise InstanceError(problem.message, instance.source)


def _matrix(name: str, value: object, n1: int | None) -> NDArray[np.float64]:
    """A checked ``(n1, n1)`` matrix (any size when ``n1`` is ``None``): square, finite, not
    negative, zero diagonal."""
    try:
        m = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InstanceError(f"not a matrix of numbers ({exc})", field=name) from None
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise InstanceError(f"must be a square matrix, got shape {m.shape}", field=name)
    if n1 is not None and m.shape[0] != n1:
        raise InstanceError(
            f"is {m.shape[0]} x {m.shape[1]} but there are {n1} nodes (depot and customers)",
            field=name,
        )
    bad = np.argwhere(~np.isfinite(m) | (m < 0))
    if bad.size:
        i, j = (int(x) for x in bad[0])
        raise InstanceError(f"entry [{i}][{j}] is {m[i, j]:g}; entries must be finite and >= 0",
                            field=name)  # fmt: skip
    diag = np.flatnonzero(np.diag(m) != 0)
    if diag.size:
        i = int(diag[0])
        raise InstanceError(f"entry [{i}][{i}] is {m[i, i]:g}; the diagonal must be 0", field=name)
    return m


def _vector(name: str, value: object, n1: int) -> NDArray[np.float64]:
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InstanceError(f"not a vector of numbers ({exc})", field=name) from None
    if v.shape != (n1,):
        raise InstanceError(f"must have {n1} entries (depot first), got shape {v.shape}",
                            field=name)  # fmt: skip
    if not np.isfinite(v).all():
        raise InstanceError(f"entry {int(np.flatnonzero(~np.isfinite(v))[0])} is not finite",
                            field=name)  # fmt: skip
    return v


def check_arrays(
    *,
    distance: object,
    duration: object | None,
    demand: object,
    ready: object,
    due: object,
    service: object,
    capacity: float,
    num_vehicles: int,
    coords: object | None = None,
) -> dict[str, Any]:
    """Check the arrays of :meth:`hqts.model.instance.Instance.from_arrays`; return them as numpy.

    Raises :class:`~hqts.base.errors.InstanceError` naming the first bad field: a matrix that is
    not square, not of the node count's size, has a negative, NaN or infinite entry or a
    non-zero diagonal; per-node data of the wrong length; windows outside the depot's horizon.
    """
    if distance is None:
        raise InstanceError("is missing", field="distance")
    # The distance matrix sets the node count the other fields are checked against.
    out: dict[str, Any] = {"distance": _matrix("distance", distance, None)}
    n1 = out["distance"].shape[0]
    out["duration"] = None if duration is None else _matrix("duration", duration, n1)
    for name, value in (("demand", demand), ("ready", ready), ("due", due), ("service", service)):
        out[name] = _vector(name, value, n1)
    lo, hi = out["ready"][0], out["due"][0]
    outside = np.flatnonzero((out["ready"] < lo) | (out["due"] > hi))
    if outside.size:
        i = int(outside[0])
        raise InstanceError(
            f"node {i}'s window [{out['ready'][i]:g}, {out['due'][i]:g}] is outside the depot's "
            f"horizon [{lo:g}, {hi:g}]",
            field="ready/due",
        )
    if not (np.isfinite(capacity) and capacity > 0):
        raise InstanceError(f"must be a positive number, got {capacity!r}", field="capacity")
    if int(num_vehicles) != num_vehicles or num_vehicles < 1:
        raise InstanceError(f"must be a positive integer, got {num_vehicles!r}",
                            field="num_vehicles")  # fmt: skip
    out["capacity"] = float(capacity)
    out["num_vehicles"] = int(num_vehicles)
    if coords is not None:
        xy = np.array(coords, dtype=np.float64)
        if xy.shape != (n1, 2):
            raise InstanceError(f"must be {n1} x 2, got shape {xy.shape}", field="coords")
        out["coords"] = xy
    else:
        out["coords"] = None
    return out
