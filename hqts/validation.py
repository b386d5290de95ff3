"""Is an instance solvable at all? Checks of the model, apart from any file layout.

The readers call :func:`find_problem` so that a problem is reported at the line that
defines it; :func:`validate_instance` does the same for an instance built in Python.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hqts.errors import InstanceError
from hqts.instance import Instance
from hqts.tolerances import FEASIBILITY_TOL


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


def find_problem(instance: Instance, labels: Sequence[str] | None = None) -> InstanceProblem | None:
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
    dist = instance.distance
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


def validate_instance(instance: Instance) -> None:
    """Raise :class:`~hqts.errors.InstanceError` when :func:`find_problem` finds a problem.

    The error carries ``instance.source`` but no line (use :func:`hqts.io.read_instance` for that).
    """
    problem = find_problem(instance)
    if problem is not None:
        raise InstanceError(problem.message, instance.source)
