"""Time-window segment algebra, compiled with numba.

A route segment is summarised by six numbers so that the cost of any concatenation of
segments is known in constant time (Vidal et al. 2013, "A hybrid genetic algorithm with
adaptive diversity management", and Kindervater & Savelsbergh's concatenation rules):

====  =====================================================================
 D    duration: travel time + service + waiting inside the segment
 TW   time warp: how much the vehicle would have to travel back in time to
      keep every due date (0 on a time-feasible segment)
 E    earliest start of service at the first node that gives duration D
 L    latest start of service at the first node without adding time warp
 C    cost inside the segment: the objective's arcs (distance, or duration on request)
 Q    load of the segment
====  =====================================================================

Due dates bound the *start* of service, which is exactly the single-node segment
``(service, 0, ready, due, 0, demand)``. An arc carries a travel time (which the time fields
use) and a cost (which ``C`` sums), read from two matrices that may differ and need not be
symmetric: every concatenation is directed, ``i -> j``.

Construction, the tabu search and its perturbation all build on this module; compiled
functions take the instance as one :class:`Problem` record.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

if TYPE_CHECKING:
    from hqts.model.instance import Instance

# Field indices of a segment record.
D, TW, E, L, C, Q = 0, 1, 2, 3, 4, 5
NFIELDS = 6

#: A segment record: ``(D, TW, E, L, C, Q)``.
Segment = tuple[float, float, float, float, float, float]


class Problem(NamedTuple):
    """The instance's arrays, as compiled code sees them.

    Attributes
    ----------
    cost
        ``(n+1, n+1)`` arc cost, the objective's matrix (``Instance.cost``); node 0 is the
        depot. Possibly asymmetric.
    time
        ``(n+1, n+1)`` travel time (``Instance.duration``); the very same array as ``cost``
        on coordinate instances.
    ready, due, service, demand
        ``(n+1,)`` per-node data; the due date bounds the start of service.
    capacity
        Vehicle capacity.
    max_routes
        Number of vehicles: a feasible solution uses at most this many routes.
    """

    cost: NDArray[np.float64]
    time: NDArray[np.float64]
    ready: NDArray[np.float64]
    due: NDArray[np.float64]
    service: NDArray[np.float64]
    demand: NDArray[np.float64]
    capacity: float
    max_routes: int


def problem_of(instance: Instance) -> Problem:
    """The :class:`Problem` record of ``instance`` (views of its arrays, no copies)."""
    return Problem(
        instance.cost,
        instance.duration,
        instance.ready,
        instance.due,
        instance.service,
        instance.demand,
        float(instance.capacity),
        int(instance.num_vehicles),
    )


@njit(cache=True)
def merge(
    d1: float, tw1: float, e1: float, l1: float, c1: float, q1: float,
    d2: float, tw2: float, e2: float, l2: float, c2: float, q2: float,
    travel: float, cost: float,
) -> Segment:  # fmt: skip
    """Concatenate segment 1 and segment 2 joined by an arc of ``travel`` time and ``cost``."""
    delta = d1 - tw1 + travel
    wait = max(e2 - delta - l1, 0.0)
    warp = max(e1 + delta - l2, 0.0)
    return (
        d1 + d2 + travel + wait,
        tw1 + tw2 + warp,
        max(e2 - delta, e1) - wait,
        min(l2 - delta, l1) + warp,
        c1 + c2 + cost,
        q1 + q2,
    )


#: An arc ``i -> j``: ``(travel time, cost)``.
Arc = tuple[float, float]


@njit(cache=True, inline="always")
def arc(problem: Problem, i: int, j: int) -> Arc:
    """The arc ``i -> j``: its travel time and its cost (directed)."""
    return (problem.time[i, j], problem.cost[i, j])


@njit(cache=True, inline="always")
def cat(s1: Segment, s2: Segment, a: Arc) -> Segment:
    """:func:`merge` of two segment records joined by the arc ``a`` (see :func:`arc`)."""
    return merge(
        s1[D], s1[TW], s1[E], s1[L], s1[C], s1[Q],
        s2[D], s2[TW], s2[E], s2[L], s2[C], s2[Q],
        a[0], a[1],
    )  # fmt: skip


@njit(cache=True, inline="always")
def node_segment(problem: Problem, i: int) -> Segment:
    """The segment made of node ``i`` alone."""
    return (problem.service[i], 0.0, problem.ready[i], problem.due[i], 0.0, problem.demand[i])


@njit(cache=True, inline="always")
def load(table: NDArray[np.float64], r: int, p: int) -> Segment:
    """Read the segment record ``table[r, p]`` (a prefix or suffix table of the search)."""
    return (
        table[r, p, D], table[r, p, TW], table[r, p, E],
        table[r, p, L], table[r, p, C], table[r, p, Q],
    )  # fmt: skip


@njit(cache=True, inline="always")
def store(table: NDArray[np.float64], r: int, p: int, s: Segment) -> None:
    """Write the segment record ``s`` to ``table[r, p]``."""
    table[r, p, D] = s[D]
    table[r, p, TW] = s[TW]
    table[r, p, E] = s[E]
    table[r, p, L] = s[L]
    table[r, p, C] = s[C]
    table[r, p, Q] = s[Q]


@njit(cache=True)
def sequence_segment(problem: Problem, nodes: NDArray[np.int64], n: int) -> Segment:
    """Segment data of ``nodes[0:n]`` visited in that order (``n >= 1``)."""
    prev = nodes[0]
    s = node_segment(problem, prev)
    for k in range(1, n):
        b = nodes[k]
        s = cat(s, node_segment(problem, b), arc(problem, prev, b))
        prev = b
    return s


def segment_of_route(instance: Instance, route: object) -> Segment:
    """Segment data of depot → ``route`` → depot (for tests, diagnostics and insertion costs)."""
    nodes = np.array([0, *route], dtype=np.int64)  # type: ignore[misc]
    nodes = np.append(nodes, 0)
    return tuple(sequence_segment(problem_of(instance), nodes, len(nodes)))  # type: ignore[return-value]
