"""Initial solution: Clarke–Wright savings that respects capacity and time windows.

The paper starts HQTS from a Clarke–Wright savings solution (§IV; Clarke & Wright 1964).
Here the parallel savings algorithm merges two routes end-to-start only when the merged
route keeps every time window and the capacity, checked in constant time with the segment
algebra of :mod:`hqts.model.segments`. :func:`cheapest_insertion` puts customers back into
routes, for the fleet fitting of a start and for the tabu search's route dissolution.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.instance import Instance
from hqts.model.nearest import savings_candidates
from hqts.model.routes import Routes
from hqts.model.segments import (
    NFIELDS,
    TW,
    C,
    Q,
    arc,
    cat,
    load,
    node_segment,
    problem_of,
    segment_of_route,
    store,
)


@njit(cache=True)
def _savings_kernel(problem, order_i, order_j, state=None):  # type: ignore[no-untyped-def]
    """Merge routes in savings order; return the route id, first, successor and last arrays.

    Entry ``k`` tries to append the route that starts at ``order_j[k]`` to the route that
    ends at ``order_i[k]``. ``state``: the ``(rid, first, succ, last, seg)`` of an earlier
    call to continue from (changed in place); ``None``: every customer on its own route.
    """
    if state is None:
        state = _singletons(problem)
    rid, first, succ, last, seg = state
    dep = node_segment(problem, 0)
    for k in range(order_i.shape[0]):
        i = order_i[k]
        j = order_j[k]
        ri = rid[i]
        rj = rid[j]
        if ri == rj or last[ri] != i or first[rj] != j:
            continue
        if seg[0, ri, Q] + seg[0, rj, Q] > problem.capacity + 1e-9:
            continue
        s = cat(load(seg, 0, ri), load(seg, 0, rj), arc(problem, i, j))
        full = cat(cat(dep, s, arc(problem, 0, first[ri])), dep, arc(problem, last[rj], 0))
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
    return rid, first, succ, last, seg


@njit(cache=True)
def _singletons(problem):  # type: ignore[no-untyped-def]
    """The savings kernel's state with every customer on a route of its own."""
    n1 = problem.cost.shape[0]
    seg = np.zeros((1, n1, NFIELDS))
    for c in range(1, n1):
        store(seg, 0, c, node_segment(problem, c))
    return np.arange(n1), np.arange(n1), np.zeros(n1, dtype=np.int64), np.arange(n1), seg


def savings_pairs(
    instance: Instance, neighbours: int | None = None
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """The directed savings ``i -> j`` in the order Clarke–Wright tries them.

    ``s(i -> j) = d(i, 0) + d(0, j) - d(i, j)``, the distance saved by serving ``j`` right
    after ``i`` instead of on two routes (directed, so also right for asymmetric
    distances). Only positive savings are kept, sorted by decreasing saving, then by the
    unordered pair ``(min, max)``, then ``i < j`` first.

    Parameters
    ----------
    neighbours
        ``None``: every pair of customers (``O(n^2)`` memory and sort). Otherwise only the
        pairs where one is among the other's ``neighbours`` nearest customers or among the
        ``neighbours`` of largest saving from it (:func:`hqts.model.nearest.savings_candidates`:
        one compiled scan, no ``n x n`` temporary), at most
        ``2 n k`` pairs. With ``neighbours >= n - 1`` the two are the same.

    Returns
    -------
    (i, j, saving)
        Three arrays of the same length.
    """
    d = instance.cost
    n = instance.num_customers
    if neighbours is None or neighbours >= n - 1:
        a, b = np.triu_indices(n, k=1)
        a, b = a.astype(np.int64) + 1, b.astype(np.int64) + 1
    else:
        k = max(0, neighbours)
        near = savings_candidates(d, k)
        i = np.repeat(np.arange(1, n + 1, dtype=np.int64), near.shape[1])
        j = near.ravel()
        key = np.sort(np.minimum(i, j) * (n + 1) + np.maximum(i, j))
        key = key[np.r_[True, key[1:] != key[:-1]]]  # distinct (np.unique took 0.8 s here)
        a, b = key // (n + 1), key % (n + 1)
    src = np.concatenate([a, b])
    dst = np.concatenate([b, a])
    sav = d[src, 0] + d[0, dst] - d[src, dst]
    pos = sav > 0
    src, dst, sav = src[pos], dst[pos], sav[pos]
    lo, hi = np.minimum(src, dst), np.maximum(src, dst)
    # Sort on (-saving, pair, direction), the pair and direction packed into one integer
    # (a two-key lexsort is several times faster than four keys on millions of savings).
    tie = (lo * (n + 1) + hi) * 2 + (src > dst)
    order = np.lexsort((tie, -sav))
    return src[order], dst[order], sav[order]


#: Routes up to which sparse Clarke–Wright pairs every route end with every route start in
#: a second pass (``R^2`` savings; 564 routes at 5,000 generated customers).
MAX_SECOND_PASS_ROUTES = 2000

#: Customers above which :func:`clarke_wright` considers only near pairs by default.
DENSE_SAVINGS_UP_TO = 1000
#: Sparse Clarke–Wright considers, for each customer, this many nearest customers and this
#: many of largest saving. On a generated 5,000-customer instance (``hqts generate
#: --customers 5000 --seed 3``; all pairs: 556 routes, 43385.6, 15 s) k = 80, 100, 120, 150
#: and 300 gave 572, 569, 564, 560 and 558 routes and 1.56, 1.20, 0.52, 0.22 and 0.11 %
#: more distance; 120 takes 0.6-0.7 s there. The 40 nearest alone gave 670 routes, too
#: many for the 637 vehicles.
SAVINGS_NEIGHBOURS = 120


def clarke_wright(instance: Instance, neighbours: int | None = -1) -> Routes:
    """Parallel Clarke–Wright savings with capacity and time-window checks.

    Parameters
    ----------
    instance
        Problem data.
    neighbours
        Which savings to consider (:func:`savings_pairs`): ``None`` all pairs; an integer
        ``k`` the pairs among each customer's ``k`` nearest; the default ``-1`` means all
        pairs up to :data:`DENSE_SAVINGS_UP_TO` customers and ``k =``
        :data:`SAVINGS_NEIGHBOURS` above, so that the savings list is ``O(n k)``, not
        ``O(n^2)``, on large instances. After the near pairs, a second pass tries every
        (route end, route start) pair of the routes left (up to
        :data:`MAX_SECOND_PASS_ROUTES` routes), in savings order.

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
    if neighbours is not None and neighbours < 0:
        dense = instance.num_customers <= DENSE_SAVINGS_UP_TO
        neighbours = None if dense else SAVINGS_NEIGHBOURS
    src, dst, _ = savings_pairs(instance, neighbours)
    problem = problem_of(instance)
    rid, first, succ, last, seg = _savings_kernel(problem, src, dst)
    if neighbours is not None and neighbours < instance.num_customers - 1:
        # Near pairs leave routes whose ends were never paired: a second pass over every
        # (end, start) pair of the routes left, in savings order, as all pairs would have.
        heads = np.flatnonzero((rid == np.arange(n1)) & (np.arange(n1) > 0))
        if 0 < len(heads) <= MAX_SECOND_PASS_ROUTES:
            d = instance.cost
            ends, starts = last[heads], first[heads]
            e = np.repeat(ends, len(starts))
            s = np.tile(starts, len(ends))
            sav = d[e, 0] + d[0, s] - d[e, s]
            keep = (sav > 0) & (rid[e] != rid[s])
            e, s, sav = e[keep], s[keep], sav[keep]
            lo, hi = np.minimum(e, s), np.maximum(e, s)
            order = np.lexsort(((lo * n1 + hi) * 2 + (e > s), -sav))
            rid, first, succ, last, seg = _savings_kernel(
                problem, e[order], s[order], (rid, first, succ, last, seg)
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


@njit(cache=True)
def _relaxed(problem, seq, n, c, pos):  # type: ignore[no-untyped-def]
    """:func:`relaxed_cost` of depot → ``seq[0:n]`` with ``c`` put at ``pos`` (``c < 0``:
    nothing put) → depot, accumulated left to right as :func:`relaxed_cost` does."""
    s = node_segment(problem, 0)
    prev = 0
    m = n if c < 0 else n + 1
    for p in range(m + 1):
        if p == m:
            b = 0
        elif c >= 0 and p == pos:
            b = c
        else:
            b = seq[p if c < 0 or p < pos else p - 1]
        s = cat(s, node_segment(problem, b), arc(problem, prev, b))
        prev = b
    return s[C] + s[TW] + max(0.0, s[Q] - problem.capacity)


@njit(cache=True)
def _insert_cheapest(problem, routes, lens, nroutes, customers, max_routes, max_len):  # type: ignore[no-untyped-def]
    """Compiled :func:`cheapest_insertion` on padded ``routes`` rows; returns the route count.

    ``max_routes < 0``: never open a route. Returns -1 when a customer finds no place.
    """
    for t in range(customers.shape[0]):
        c = customers[t]
        best = np.inf
        bk = -1
        bp = 0
        if max_routes >= 0 and nroutes < max_routes:
            best = _relaxed(problem, routes[0], 0, c, 0)
        for k in range(nroutes):
            n = lens[k]
            if n >= max_len:
                continue
            base = 0.0 if n == 0 else _relaxed(problem, routes[k], n, -1, 0)
            for pos in range(n + 1):
                cost = _relaxed(problem, routes[k], n, c, pos) - base
                if cost < best:
                    best = cost
                    bk = k
                    bp = pos
        if bk < 0:
            if max_routes < 0 or nroutes >= max_routes:
                return -1
            routes[nroutes, 0] = c
            lens[nroutes] = 1
            nroutes += 1
        else:
            n = lens[bk]
            for p in range(n, bp, -1):
                routes[bk, p] = routes[bk, p - 1]
            routes[bk, bp] = c
            lens[bk] = n + 1
    return nroutes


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

    Notes
    -----
    Compiled; the costs are the same numbers :func:`relaxed_cost` computes, so the choices
    are those of trying every position with it. Routes that already hold
    :func:`max_route_length` customers take no more.
    """
    customers = [int(c) for c in customers]
    if not customers:
        return
    opened = len(customers) if max_routes is not None else 0
    nrows = len(routes) + opened
    width = max([len(r) for r in routes] + [0]) + len(customers) + 1
    arr = np.zeros((max(nrows, 1), width), dtype=np.int64)
    lens = np.zeros(max(nrows, 1), dtype=np.int64)
    for k, seq in enumerate(routes):
        arr[k, : len(seq)] = seq
        lens[k] = len(seq)
    n_after = _insert_cheapest(
        problem_of(instance),
        arr,
        lens,
        len(routes),
        np.array(customers, dtype=np.int64),
        -1 if max_routes is None else int(max_routes),
        max_route_length(instance),
    )
    if n_after < 0:
        raise ValueError("no route to insert into")
    for k in range(n_after):
        seq = [int(x) for x in arr[k, : lens[k]]]
        if k < len(routes):
            routes[k][:] = seq
        else:
            routes.append(seq)


#: Customers up to which a route slot of the search may hold every customer.
FULL_ROUTE_SLOTS_UP_TO = 1000


def max_route_length(instance: Instance) -> int:
    """The most customers one route may hold during the search (the route slots' width).

    Up to :data:`FULL_ROUTE_SLOTS_UP_TO` customers: all of them (no limit). Above, twice the
    most customers a feasible route can hold by capacity (the smallest demands) and by the
    depot's horizon (the shortest service times), at least 64: a route slot of the search
    then costs ``O(that)`` memory instead of ``O(n)``, about 300 MB less per solution copy
    at 5,000 customers. Moves that would make a route longer are not considered.
    """
    n = instance.num_customers
    if n <= FULL_ROUTE_SLOTS_UP_TO:
        return n
    demand = np.sort(instance.demand[1:])
    by_load = int(np.searchsorted(np.cumsum(demand), instance.capacity, side="right"))
    service = np.sort(instance.service[1:])
    horizon = float(instance.due[0] - instance.ready[0])
    by_time = int(np.searchsorted(np.cumsum(service), horizon, side="right"))
    return int(min(n, max(64, 2 * min(by_load, by_time))))
