"""SWAP* descent: exchange two customers between routes, each to its best place in the other.

Vidal (2022) introduced SWAP* for the CVRP: customers ``u`` of route ``A`` and ``v`` of
route ``B`` change routes, but ``u`` goes to its cheapest position in ``B`` without ``v``,
and ``v`` to its cheapest in ``A`` without ``u``, not to each other's place. The tabu
search's swap (move code 2 of :mod:`hqts.search.kernels`) only puts each in the other's
place; a SWAP* exchange would take it a swap and two relocations, the middle states
usually worse, on long routes.

The evaluation is Vidal's: for each ``u`` in ``A``, the three cheapest positions in ``B``
as it is; then, for each pair ``(u, v)``, the cheapest position of ``u`` in ``B`` without
``v`` is the best of those three not next to ``v`` or ``v``'s own place, which costs
``O(1)``. The distance delta is then exact, because no arc of an insertion position that
is not next to ``v`` touches ``v``. With time windows (as in PyVRP's SWAP* for the VRPTW):
the three positions are among those where inserting ``u`` keeps ``B`` time-feasible (which
with the triangle inequality stays so without ``v``), and the candidates with the best
deltas are checked exactly, in order, on the two new routes (:func:`_exact`); the first
feasible one is applied.

The descent is feasible-only and distance-only: a move is applied when both new routes
keep every time window and the capacity and the total distance falls. The tabu search runs
it on the solution it restarts from (:meth:`hqts.search.tabu.TabuEngine.restart`).

References
----------
Vidal, T. (2022). Hybrid genetic search for the CVRP: open-source implementation and SWAP*
neighborhood. *Computers & Operations Research*, 140, 105643.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.nearest import push_top
from hqts.model.segments import TW, C, Problem, Q, arc, cat, load, node_segment, sequence_segment
from hqts.search.kernels import Solution, update_route

_INF = 1e300
#: Insertion positions kept per customer and route (Vidal 2022 keeps three).
TOP = 3
#: Candidates per route pair checked exactly, best delta first.
CANDIDATES = 8


@njit(cache=True)
def _top_insertions(problem, sol, u, b, tc, tp):  # type: ignore[no-untyped-def]
    """The ``TOP`` cheapest time-feasible positions of ``u`` in route ``b`` as it is.

    Position ``p`` is between ``routes[b, p]`` and ``routes[b, p + 1]``; ``tc``/``tp``
    get the distance deltas and positions, sorted, padded with ``_INF``/``-1``.
    """
    routes, cost = sol.routes, problem.cost
    for k in range(TOP):
        tc[k] = _INF
        tp[k] = -1
    nu = node_segment(problem, u)
    m = 0
    for p in range(sol.rlen[b] + 1):
        x = routes[b, p]
        y = routes[b, p + 1]
        d = cost[x, u] + cost[u, y] - cost[x, y]
        if d >= tc[TOP - 1]:
            continue
        s = cat(cat(load(sol.fw, b, p), nu, arc(problem, x, u)), load(sol.bw, b, p + 1),
                arc(problem, u, y))  # fmt: skip
        if s[TW] > FEASIBILITY_TOL:
            continue
        m = push_top(tc, tp, m, TOP, d, p)


@njit(cache=True, inline="always")
def _into_without(routes, cost, tc, tp, b, j, u):  # type: ignore[no-untyped-def]
    """Cheapest ``(delta, position)`` of ``u`` in route ``b`` without its stop at ``j``.

    Position ``j - 1`` stands for ``v``'s own place (between its two neighbours).
    """
    pb = routes[b, j - 1]
    qb = routes[b, j + 1]
    best = cost[pb, u] + cost[u, qb] - cost[pb, qb]
    pos = j - 1
    for k in range(TOP):
        p = tp[k]
        if p < 0:
            break
        if p == j - 1 or p == j:
            continue  # an arc of this position touches v
        if tc[k] < best:
            best = tc[k]
            pos = p
        break  # the list is sorted: the first position not next to v is the best of them
    return best, pos


@njit(cache=True)
def _build(routes, r, lr, skip, at, c, out):  # type: ignore[no-untyped-def]
    """Route ``r`` without its stop at ``skip``, with ``c`` after its stop at ``at``."""
    n = 0
    for p in range(lr + 2):
        if p != skip:
            out[n] = routes[r, p]
            n += 1
        if p == at:
            out[n] = c
            n += 1
    return n


@njit(cache=True)
def _exchanged(sol, a, i, pv, b, j, pu, seq_a, seq_b):  # type: ignore[no-untyped-def]
    """Write both routes after the exchange into ``seq_a``/``seq_b``; return their lengths."""
    routes = sol.routes
    u = routes[a, i]
    v = routes[b, j]
    na = _build(routes, a, sol.rlen[a], i, pv, v, seq_a)
    nb = _build(routes, b, sol.rlen[b], j, pu, u, seq_b)
    return na, nb


@njit(cache=True)
def _exact(problem, sol, a, i, pv, b, j, pu, seq_a, seq_b):  # type: ignore[no-untyped-def]
    """Distance delta of the exchange when both new routes are feasible, else ``_INF``."""
    na, nb = _exchanged(sol, a, i, pv, b, j, pu, seq_a, seq_b)
    sa = sequence_segment(problem, seq_a, na)
    sb = sequence_segment(problem, seq_b, nb)
    cap = problem.capacity + FEASIBILITY_TOL
    if sa[TW] > FEASIBILITY_TOL or sb[TW] > FEASIBILITY_TOL or sa[Q] > cap or sb[Q] > cap:
        return _INF
    old = load(sol.fw, a, sol.rlen[a] + 1)[C] + load(sol.fw, b, sol.rlen[b] + 1)[C]
    return sa[C] + sb[C] - old


@njit(cache=True)
def _keep(cd, ci, delta, row, n):  # type: ignore[no-untyped-def]
    """Insert candidate ``row`` with ``delta`` into the sorted list ``cd``/``ci`` of ``n``."""
    if n == CANDIDATES:
        if delta >= cd[n - 1]:
            return n
        n -= 1
    k = n
    while k > 0 and cd[k - 1] > delta:
        cd[k] = cd[k - 1]
        ci[k, :] = ci[k - 1, :]
        k -= 1
    cd[k] = delta
    ci[k, :] = row
    return n + 1


@njit(cache=True)
def best_exchange(problem, sol, a, b, work):  # type: ignore[no-untyped-def]
    """The best feasible SWAP* exchange between routes ``a`` and ``b``.

    Returns ``(delta, i, pv, j, pu)``: ``u`` at ``i`` of ``a`` goes after position ``pu``
    of ``b`` and ``v`` at ``j`` of ``b`` after ``pv`` of ``a`` (positions of the routes as
    they are); ``delta >= 0`` when no exchange shortens the two routes.
    """
    tca, tpa, tcb, tpb, cd, ci, seq_a, seq_b = work
    routes, cost, demand = sol.routes, problem.cost, problem.demand
    la, lb = sol.rlen[a], sol.rlen[b]
    for i in range(1, la + 1):
        _top_insertions(problem, sol, routes[a, i], b, tca[i], tpa[i])
    for j in range(1, lb + 1):
        _top_insertions(problem, sol, routes[b, j], a, tcb[j], tpb[j])
    qa = load(sol.fw, a, la + 1)[Q]
    qb = load(sol.fw, b, lb + 1)[Q]
    cap = problem.capacity + FEASIBILITY_TOL
    row = np.empty(4, dtype=np.int64)
    n = 0
    for i in range(1, la + 1):
        u = routes[a, i]
        pa, sa = routes[a, i - 1], routes[a, i + 1]
        rem_u = cost[pa, sa] - cost[pa, u] - cost[u, sa]
        for j in range(1, lb + 1):
            v = routes[b, j]
            if qa - demand[u] + demand[v] > cap or qb - demand[v] + demand[u] > cap:
                continue
            pb, sb = routes[b, j - 1], routes[b, j + 1]
            rem_v = cost[pb, sb] - cost[pb, v] - cost[v, sb]
            ins_u, pu = _into_without(routes, cost, tca[i], tpa[i], b, j, u)
            ins_v, pv = _into_without(routes, cost, tcb[j], tpb[j], a, i, v)
            delta = rem_u + rem_v + ins_u + ins_v
            if delta < -FEASIBILITY_TOL:
                row[0], row[1], row[2], row[3] = i, pv, j, pu
                n = _keep(cd, ci, delta, row, n)
    for k in range(n):
        i, pv, j, pu = ci[k, 0], ci[k, 1], ci[k, 2], ci[k, 3]
        d = _exact(problem, sol, a, i, pv, b, j, pu, seq_a, seq_b)
        if d < -FEASIBILITY_TOL:
            return d, i, pv, j, pu
    return 0.0, -1, -1, -1, -1


@njit(cache=True)
def _apply(problem, sol, a, i, pv, b, j, pu, seq_a, seq_b):  # type: ignore[no-untyped-def]
    routes = sol.routes
    na, nb = _exchanged(sol, a, i, pv, b, j, pu, seq_a, seq_b)
    for p in range(na):
        routes[a, p] = seq_a[p]
    for p in range(nb):
        routes[b, p] = seq_b[p]
    update_route(problem, sol, a)
    update_route(problem, sol, b)


@njit(cache=True)
def _related_routes(sol, nbrs, index, rel):  # type: ignore[no-untyped-def]
    """``rel[x, y]``: a customer of the ``x``-th used route has a granular neighbour in the
    ``y``-th (or back); ``index[r]`` is the rank of slot ``r`` among the used slots.

    Over the used routes only, not the slots: a 5,000-customer instance has 5,000 slots.
    """
    rel[:, :] = False
    route_of = sol.route_of
    for u in range(1, nbrs.shape[0]):
        a = route_of[u]
        if a < 0:
            continue
        for k in range(nbrs.shape[1]):
            b = route_of[nbrs[u, k]]
            if b >= 0 and b != a:
                rel[index[a], index[b]] = True
                rel[index[b], index[a]] = True


@njit(cache=True)
def swap_star_descent(problem: Problem, nbrs, sol: Solution, max_passes: int):  # type: ignore[no-untyped-def]
    """Apply the best SWAP* exchange of each pair of related routes until none shortens.

    Parameters
    ----------
    problem
        :class:`hqts.model.segments.Problem`.
    nbrs
        ``(N, K)`` granular neighbour lists: only pairs of routes with a customer of one
        among the neighbours of a customer of the other are tried (all pairs with ``K``
        covering every customer).
    sol
        The solution, changed in place (its segment data must be up to date).
    max_passes
        Bound on the passes over the route pairs.

    Returns
    -------
    moves : int
        Exchanges applied.
    gain : float
        Distance saved.
    """
    width = sol.routes.shape[1]
    work = (
        np.empty((width, TOP)), np.empty((width, TOP), dtype=np.int64),
        np.empty((width, TOP)), np.empty((width, TOP), dtype=np.int64),
        np.empty(CANDIDATES), np.empty((CANDIDATES, 4), dtype=np.int64),
        np.empty(width + 1, dtype=np.int64), np.empty(width + 1, dtype=np.int64),
    )  # fmt: skip
    # An exchange empties no route: the used slots stay the same throughout.
    used = np.flatnonzero(sol.rlen > 0)
    m = used.shape[0]
    index = np.full(sol.rlen.shape[0], -1, dtype=np.int64)
    for x in range(m):
        index[used[x]] = x
    rel = np.zeros((m, m), dtype=np.bool_)
    # A pair is tried again only when one of its routes changed since it was last tried.
    changed = np.ones(m, dtype=np.bool_)
    moves = 0
    gain = 0.0
    for _ in range(max_passes):
        _related_routes(sol, nbrs, index, rel)
        now = np.zeros(m, dtype=np.bool_)
        for x in range(m):
            for y in range(x + 1, m):
                if not rel[x, y] or not (changed[x] or changed[y] or now[x] or now[y]):
                    continue
                a, b = used[x], used[y]
                d, i, pv, j, pu = best_exchange(problem, sol, a, b, work)
                if i >= 0:
                    _apply(problem, sol, a, i, pv, b, j, pu, work[6], work[7])
                    now[x] = True
                    now[y] = True
                    moves += 1
                    gain -= d
        if not now.any():
            break
        changed = now
    return moves, gain
