"""Time-window segment algebra, compiled with numba.

A route segment is summarised by six numbers so that the cost of any concatenation of
segments is known in constant time (Vidal et al. 2013, "A hybrid genetic algorithm with
adaptive diversity management", and Kindervater & Savelsbergh's concatenation rules):

====  =====================================================================
 D    duration: travel + service + waiting inside the segment
 TW   time warp: how much the vehicle would have to travel back in time to
      keep every due date (0 on a time-feasible segment)
 E    earliest start of service at the first node that gives duration D
 L    latest start of service at the first node without adding time warp
 C    travel distance inside the segment
 Q    load of the segment
====  =====================================================================

Due dates bound the *start* of service, which is exactly the single-node segment
``(service, 0, ready, due, 0, demand)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Field indices of a segment record.
D, TW, E, L, C, Q = 0, 1, 2, 3, 4, 5
NFIELDS = 6


@njit(cache=True)
def merge(
    d1: float, tw1: float, e1: float, l1: float, c1: float, q1: float,
    d2: float, tw2: float, e2: float, l2: float, c2: float, q2: float,
    travel: float,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """Concatenate segment 1 and segment 2 joined by an arc of length ``travel``."""
    delta = d1 - tw1 + travel
    wait = max(e2 - delta - l1, 0.0)
    warp = max(e1 + delta - l2, 0.0)
    return (
        d1 + d2 + travel + wait,
        tw1 + tw2 + warp,
        max(e2 - delta, e1) - wait,
        min(l2 - delta, l1) + warp,
        c1 + c2 + travel,
        q1 + q2,
    )


@njit(cache=True)
def node_segment(
    i: int, ready: np.ndarray, due: np.ndarray, service: np.ndarray, demand: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """The segment made of node ``i`` alone."""
    return (service[i], 0.0, ready[i], due[i], 0.0, demand[i])


@njit(cache=True)
def sequence_segment(
    nodes: np.ndarray,
    n: int,
    dist: np.ndarray,
    ready: np.ndarray,
    due: np.ndarray,
    service: np.ndarray,
    demand: np.ndarray,
) -> tuple[float, float, float, float, float, float]:
    """Segment data of ``nodes[0:n]`` visited in that order (``n >= 1``)."""
    a = nodes[0]
    s = (service[a], 0.0, ready[a], due[a], 0.0, demand[a])
    prev = a
    for k in range(1, n):
        b = nodes[k]
        s = merge(
            s[0], s[1], s[2], s[3], s[4], s[5],
            service[b], 0.0, ready[b], due[b], 0.0, demand[b],
            dist[prev, b],
        )  # fmt: skip
        prev = b
    return s


def segment_of_route(instance, route) -> tuple[float, ...]:  # type: ignore[no-untyped-def]
    """Segment data of depot → ``route`` → depot (for tests and diagnostics)."""
    nodes = np.array([0, *route, 0], dtype=np.int64)
    return tuple(
        sequence_segment(
            nodes,
            len(nodes),
            instance.distance,
            instance.ready,
            instance.due,
            instance.service,
            instance.demand,
        )
    )
