"""Compiled moves of optional visits: prize-collecting clients and mutually exclusive groups.

The fleet search (:mod:`hqts.search.fleet_engine`) moves served clients between routes; these
moves change *which* clients are served (issue 29), after PyVRP's ``pyvrp/cpp/search/``
operators:

- :func:`best_feasible_insertion`: the cheapest position for a client that adds no load excess
  and no time warp, over every vehicle, each position in O(1) from the segment data
  (``InsertOptionalClient`` puts an optional client in when that cost is below its prize);
- :func:`removal_terms`: what taking a client out changes, in O(1) (``RemoveOptionalClient``
  takes it out when the saving exceeds its prize);
- :func:`replace_in_place`: an unserved optional client takes a served one's place, in O(1)
  (``ReplaceOptionalClient``);
- :func:`optional_pass`: one sweep of all of these, plus the group move: the served member of
  a group is taken out and the best member (it, another, or none for an optional group) put
  back where it costs least (``ReplaceGroup`` and ``RelocateAlternative``); a required group
  with no member served gets its cheapest member, at a penalized position if no feasible
  one exists;
- :func:`drop_routes`: a whole route whose cost exceeds the prizes of its optional clients is
  emptied (no single removal finds it: each client alone saves less than its prize).

Visits are given per search node as ``prize`` (in the engine's cost units), ``required`` (a
client that must be served on its own), ``gid`` (its group, ``-1``: none) and the groups as
``gptr``/``gmem`` (members of group ``g``: ``gmem[gptr[g]:gptr[g + 1]]``) and ``greq``.
Costs are ``cost + w_ex * excess + w_tw * warp`` of the routes a move changes (the penalized
objective of the kernels) plus the prizes it gives up or collects.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hqts.model.segments import arc, cat, load, node_segment
from hqts.search.fleet_moves import _best_insertion, _openable, _weighted
from hqts.search.kernels import _update, insert_customer
from hqts.search.vehicles import route_terms

#: A move must gain at least this much (engine units) to be taken: no cycling on ties.
GAIN = 1e-7


@njit(cache=True)
def best_feasible_insertion(problem, sol, fleet, c, group, rank):  # type: ignore[no-untyped-def]
    """(cost delta, slot, position) of the cheapest insertion of ``c`` that adds neither load
    excess nor time warp to its route (``slot = -1``: none exists). ``group``/``rank``: which
    free vehicles may be opened (:func:`hqts.search.fleet_moves._openable`)."""
    routes, fw, bw = sol.routes, sol.fw, sol.bw
    best, br, bp = np.inf, -1, -1
    seen = ~_openable(sol, fleet, c, group, rank)
    nc = node_segment(problem, c)
    room = routes.shape[1] - 2
    for r in range(sol.rlen.shape[0]):
        t = fleet.klass[r]
        n = sol.rlen[r]
        if not fleet.allowed[t, c] or n + 1 > room:
            continue
        if n == 0:
            if seen[t]:
                continue
            seen[t] = True
        c0, x0, w0 = route_terms(fleet, r, load(fw, r, n + 1), n)
        for p in range(n + 1):
            a, b = routes[r, p], routes[r, p + 1]
            s = cat(cat(load(fw, r, p), nc, arc(problem, a, c)), load(bw, r, p + 1),
                    arc(problem, c, b))  # fmt: skip
            c1, x1, w1 = route_terms(fleet, r, s, n + 1)
            if x1 > x0 + 1e-9 or w1 > w0 + 1e-9:
                continue
            if c1 - c0 < best:
                best, br, bp = c1 - c0, r, p
    return best, br, bp


@njit(cache=True)
def removal_terms(problem, sol, fleet, c):  # type: ignore[no-untyped-def]
    """(cost, excess, warp) deltas of taking the served client ``c`` out of its route."""
    r, p = sol.route_of[c], sol.pos_of[c]
    n = sol.rlen[r]
    old = route_terms(fleet, r, load(sol.fw, r, n + 1), n)
    a, b = sol.routes[r, p - 1], sol.routes[r, p + 1]
    s = cat(load(sol.fw, r, p - 1), load(sol.bw, r, p + 1), arc(problem, a, b))
    new = route_terms(fleet, r, s, n - 1)
    return new[0] - old[0], new[1] - old[1], new[2] - old[2]


@njit(cache=True)
def remove_one(problem, sol, fleet, c):  # type: ignore[no-untyped-def]
    """Take the served client ``c`` out of its route."""
    r, p = sol.route_of[c], sol.pos_of[c]
    n = sol.rlen[r]
    for q in range(p, n + 1):
        sol.routes[r, q] = sol.routes[r, q + 1]
    sol.rlen[r] = n - 1
    sol.route_of[c] = -1
    _update(problem, sol, r, fleet)


@njit(cache=True)
def replace_in_place(problem, sol, fleet, u, v):  # type: ignore[no-untyped-def]
    """(cost, excess, warp) deltas of the unserved ``u`` taking served ``v``'s place."""
    r, p = sol.route_of[v], sol.pos_of[v]
    n = sol.rlen[r]
    if not fleet.allowed[fleet.klass[r], u]:
        return np.inf, np.inf, np.inf
    old = route_terms(fleet, r, load(sol.fw, r, n + 1), n)
    a, b = sol.routes[r, p - 1], sol.routes[r, p + 1]
    s = cat(cat(load(sol.fw, r, p - 1), node_segment(problem, u), arc(problem, a, u)),
            load(sol.bw, r, p + 1), arc(problem, u, b))  # fmt: skip
    new = route_terms(fleet, r, s, n)
    return new[0] - old[0], new[1] - old[1], new[2] - old[2]


@njit(cache=True)
def _put(problem, sol, fleet, c, r, p):  # type: ignore[no-untyped-def]
    """Put ``c`` between positions ``p`` and ``p + 1`` of slot ``r``."""
    insert_customer(problem, sol, r, p, c)
    _update(problem, sol, r, fleet)


@njit(cache=True)
def _singles(problem, sol, fleet, order, prize, required, gid, nbrs, w_ex, w_tw, group, rank):  # type: ignore[no-untyped-def]
    """Insert, remove and replace optional clients outside groups; return how many moves."""
    moved = 0
    for k in range(order.shape[0]):
        c = order[k]
        if required[c] or gid[c] >= 0:
            continue
        if sol.route_of[c] >= 0:
            dc, dx, dw = removal_terms(problem, sol, fleet, c)
            if dc + w_ex * dx + w_tw * dw + prize[c] < -GAIN:
                remove_one(problem, sol, fleet, c)
                moved += 1
            continue
        d, r, p = best_feasible_insertion(problem, sol, fleet, c, group, rank)
        if r >= 0 and d - prize[c] < -GAIN:
            _put(problem, sol, fleet, c, r, p)
            moved += 1
            continue
        # Replace a served optional neighbour when that gains (ReplaceOptionalClient).
        bv, bd = -1, -GAIN
        for kk in range(nbrs.shape[1]):
            v = nbrs[c, kk]
            if sol.route_of[v] < 0 or required[v] or gid[v] >= 0:
                continue
            dc, dx, dw = replace_in_place(problem, sol, fleet, c, v)
            if dx > 1e-9 or dw > 1e-9:
                continue
            g = dc + prize[v] - prize[c]
            if g < bd:
                bv, bd = v, g
        if bv >= 0:
            r, p = sol.route_of[bv], sol.pos_of[bv]
            remove_one(problem, sol, fleet, bv)
            _put(problem, sol, fleet, c, r, p - 1)
            moved += 1
    return moved


@njit(cache=True)
def _served_member(sol, gmem, lo, hi):  # type: ignore[no-untyped-def]
    for q in range(lo, hi):
        if sol.route_of[gmem[q]] >= 0:
            return gmem[q]
    return -1


@njit(cache=True)
def _group_move(problem, sol, fleet, g, prize, gptr, gmem, greq, w_ex, w_tw, group, rank):  # type: ignore[no-untyped-def]
    """Re-decide group ``g``'s served member; return 1 if the solution changed."""
    lo, hi = gptr[g], gptr[g + 1]
    m = _served_member(sol, gmem, lo, hi)
    base = 0.0  # the penalized cost of the group's current choice, relative to none served
    r0, p0 = -1, -1
    if m >= 0:
        r0, p0 = sol.route_of[m], sol.pos_of[m]
        dc, dx, dw = removal_terms(problem, sol, fleet, m)
        base = -(dc + w_ex * dx + w_tw * dw) - prize[m]
        remove_one(problem, sol, fleet, m)
    best, by, br, bp = np.inf, -1, -1, -1
    for q in range(lo, hi):
        y = gmem[q]
        d, r, p = best_feasible_insertion(problem, sol, fleet, y, group, rank)
        if r >= 0 and d - prize[y] < best:
            best, by, br, bp = d - prize[y], y, r, p
    if not greq[g] and 0.0 < best:
        best, by = 0.0, -1  # an optional group may serve none
    if by < 0 and greq[g] and m < 0:
        # A required group with no feasible member: its least penalized one.
        for q in range(lo, hi):
            y = gmem[q]
            d, r, p = _best_insertion(problem, sol, fleet, y, w_ex, w_tw, group, rank)
            if r >= 0 and d - prize[y] < best:
                best, by, br, bp = d - prize[y], y, r, p
    if m >= 0 and not best < base - GAIN:
        _put(problem, sol, fleet, m, r0, p0 - 1)  # no gain: as it was
        return 0
    if by >= 0 and br >= 0:
        _put(problem, sol, fleet, by, br, bp)
        return 1
    return 1 if m >= 0 else 0


@njit(cache=True)
def optional_pass(
    problem,
    sol,
    fleet,
    order,
    prize,
    required,
    gid,
    gptr,
    gmem,
    greq,
    nbrs,
    w_ex,
    w_tw,
    group,
    rank,
    sweeps,
):  # type: ignore[no-untyped-def]
    """Up to ``sweeps`` sweeps of the optional moves (singles in ``order``, then every
    group), until one changes nothing; return how many moves were made."""
    total = 0
    for _ in range(sweeps):
        moved = _singles(problem, sol, fleet, order, prize, required, gid, nbrs, w_ex, w_tw,
                         group, rank)  # fmt: skip
        for g in range(greq.shape[0]):
            moved += _group_move(problem, sol, fleet, g, prize, gptr, gmem, greq, w_ex, w_tw,
                                 group, rank)  # fmt: skip
        total += moved
        if moved == 0:
            break
    return total


@njit(cache=True)
def drop_routes(problem, sol, fleet, prize, required, gid, w_ex, w_tw):  # type: ignore[no-untyped-def]
    """Empty every route of optional clients only (no group member) whose penalized cost
    exceeds their prizes; return how many routes were emptied."""
    dropped = 0
    for r in range(sol.rlen.shape[0]):
        n = sol.rlen[r]
        if n == 0:
            continue
        keep = False
        worth = 0.0
        for p in range(1, n + 1):
            c = sol.routes[r, p]
            if required[c] or gid[c] >= 0:
                keep = True
            worth += prize[c]
        if keep:
            continue
        cost = _weighted(route_terms(fleet, r, load(sol.fw, r, n + 1), n), w_ex, w_tw)
        if cost > worth + GAIN:
            for p in range(1, n + 1):
                sol.route_of[sol.routes[r, p]] = -1
            sol.routes[r, 1] = sol.routes[r, n + 1]
            sol.rlen[r] = 0
            _update(problem, sol, r, fleet)
            dropped += 1
    return dropped


@njit(cache=True)
def insert_feasible(problem, sol, fleet, order, group, rank):  # type: ignore[no-untyped-def]
    """Insert each left-out client of ``order`` at its cheapest feasible position, whatever
    its prize (a new vehicle included); return how many found none. The construction then
    trims what does not pay (:func:`optional_pass`, :func:`drop_routes`)."""
    missed = 0
    for k in range(order.shape[0]):
        c = order[k]
        if sol.route_of[c] >= 0:
            continue
        _, r, p = best_feasible_insertion(problem, sol, fleet, c, group, rank)
        if r < 0:
            missed += 1
            continue
        _put(problem, sol, fleet, c, r, p)
    return missed


@njit(cache=True)
def group_pass(problem, sol, fleet, prize, gptr, gmem, greq, w_ex, w_tw, group, rank):  # type: ignore[no-untyped-def]
    """The group move on every group once (a required group with none served gets its
    cheapest member); return how many groups changed."""
    moved = 0
    for g in range(greq.shape[0]):
        moved += _group_move(problem, sol, fleet, g, prize, gptr, gmem, greq, w_ex, w_tw,
                             group, rank)  # fmt: skip
    return moved
