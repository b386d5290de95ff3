"""Initial solution: Clarke–Wright savings that respects capacity and time windows.

The paper starts HQTS from a Clarke–Wright savings solution (§IV; Clarke & Wright 1964).
Here the parallel savings algorithm merges two routes end-to-start only when the merged
route keeps every time window and the capacity, checked in constant time with the segment
algebra of :mod:`hqts.segments`. :func:`cheapest_insertion` puts customers back into
routes, for the fleet fitting of a start and for the tabu search's route dissolution.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from hqts.instance import Instance
from hqts.routes import Routes
from hqts.segments import (
    NFIELDS,
    TW,
    C,
    Q,
    cat,
    load,
    node_segment,
    problem_of,
    segment_of_route,
    store,
)
from hqts.tolerances import FEASIBILITY_TOL


@njit(cache=True)
def _savings_kernel(problem, order_i, order_j):  # type: ignore[no-untyped-def]
    """Merge routes in savings order; return the route id, first, successor and last arrays."""
    n1 = problem.dist.shape[0]
    rid = np.arange(n1)
    first = np.arange(n1)
    last = np.arange(n1)
    succ = np.zeros(n1, dtype=np.int64)
    seg = np.zeros((1, n1, NFIELDS))
    for c in range(1, n1):
        store(seg, 0, c, node_segment(problem, c))
    dep = node_segment(problem, 0)
    for k in range(order_i.shape[0]):
        for flip in range(2):
            i, j = (order_i[k], order_j[k]) if flip == 0 else (order_j[k], order_i[k])
            ri = rid[i]
            rj = rid[j]
            if ri == rj or last[ri] != i or first[rj] != j:
                continue
            if seg[0, ri, Q] + seg[0, rj, Q] > problem.capacity + 1e-9:
                continue
            s = cat(load(seg, 0, ri), load(seg, 0, rj), problem.dist[i, j])
            full = cat(cat(dep, s, problem.dist[0, first[ri]]), dep, problem.dist[last[rj], 0])
            if full[TW] > FEASIBILITY_TOL:
                continue
            # Merge rj into ri.
            succ[i] = j
            last[ri] = last[rj]
            c = j
            while True:
                rid[c] = ri
                if c == last[rj]:
                    break
                c = succ[c]
            store(seg, 0, ri, s)
            break
    return rid, first, succ, last


def clarke_wright(instance: Instance) -> Routes:
    """Parallel Clarke–Wright savings with capacity and time-window checks.

    Parameters
    ----------
    instance
        Problem data.

    Returns
    -------
    Routes
        Every customer exactly once; each route keeps capacity and time windows when the
        customer's own route ``depot → c → depot`` does (the readers reject instances where
        it does not). The number of routes may exceed the vehicle limit on very tight data.

    References
    ----------
    Paper §IV; G. Clarke and J. W. Wright, "Scheduling of vehicles from a central depot to a
    number of delivery points", Operations Research 12(4), 1964.
    """
    n1 = instance.num_nodes
    d = instance.distance
    iu, ju = np.triu_indices(n1, k=1)
    keep = iu > 0
    iu, ju = iu[keep], ju[keep]
    sav = d[0, iu] + d[ju, 0] - d[iu, ju]
    pos = sav > 0
    iu, ju, sav = iu[pos], ju[pos], sav[pos]
    # Stable sort on (-saving, i, j) keeps the construction deterministic.
    order = np.lexsort((ju, iu, -sav))
    rid, first, succ, last = _savings_kernel(
        problem_of(instance), iu[order].astype(np.int64), ju[order].astype(np.int64)
    )
    routes: list[tuple[int, ...]] = []
    for r in range(1, n1):
        if rid[r] != r or first[r] != r:
            continue
        seq = [r]
        c = r
        while c != last[r]:
            c = int(succ[c])
            seq.append(c)
        routes.append(tuple(int(x) for x in seq))
    routes.sort(key=lambda t: t[0])
    return tuple(routes)


def relaxed_cost(instance: Instance, route: Sequence[int]) -> float:
    """Distance plus time warp plus capacity excess of depot → ``route`` → depot.

    The cost of a route whose windows and capacity are relaxed, with both violations
    weighted like distance; it is what :func:`cheapest_insertion` minimises.
    """
    if not route:
        return 0.0
    seg = segment_of_route(instance, route)
    return seg[C] + seg[TW] + max(0.0, seg[Q] - instance.capacity)


def cheapest_insertion(
    instance: Instance,
    routes: list[list[int]],
    customers: Sequence[int],
    max_routes: int | None = None,
) -> None:
    """Insert ``customers``, in order, each where :func:`relaxed_cost` grows least.

    Parameters
    ----------
    instance
        Problem data.
    routes
        Changed in place. Ties go to the earlier route and position.
    customers
        The customers to insert.
    max_routes
        When given, a customer may also open a route of its own while there are fewer
        routes than this (that option is considered first); ``None``: never.
    """
    for c in customers:
        best: tuple[float, int, int] = (math.inf, -1, -1)
        if max_routes is not None and len(routes) < max_routes:
            best = (relaxed_cost(instance, [c]), -1, 0)
        for k, seq in enumerate(routes):
            base = relaxed_cost(instance, seq)
            for pos in range(len(seq) + 1):
                cost = relaxed_cost(instance, seq[:pos] + [c] + seq[pos:]) - base
                if cost < best[0]:
                    best = (cost, k, pos)
        _, k, pos = best
        if k < 0:
            if max_routes is None:
                raise ValueError("no route to insert into")
            routes.append([c])
        else:
            routes[k].insert(pos, c)
