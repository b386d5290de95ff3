"""Compiled kernels of the assignment-phase tabu search (paper §IV, assignment phase).

The search state lives in numpy arrays, grouped into a few named tuples that numba takes
as records, so that every move of the granular neighbourhood is evaluated in constant time
with the segment algebra of :mod:`hqts.model.segments`:

:class:`hqts.model.segments.Problem`
    the instance's arrays.
:class:`Solution`
    one solution: ``routes[r, 0..len+1]``, the node sequence of route slot ``r`` with the
    depot (0) at both ends (on a fleet, the slot's vehicle's terminal nodes: see
    :mod:`hqts.search.vehicles`); ``rlen[r]``, its number of customers; ``route_of[c]`` and
    ``pos_of[c]``, where customer ``c`` is; ``fw[r, p]`` and ``bw[r, p]``, the segment data
    of the prefix ``routes[r, 0..p]`` and of the suffix ``routes[r, p..len+1]``.
:class:`Record`
    the best feasible solution so far and the best since the last restart.
:class:`Memory`
    the tabu and frequency memories of (customer, route) attributes.
:class:`MoveCache`
    the (distance, excess, warp) deltas of every move, kept between iterations.
:class:`Penalties` and :class:`Schedule`
    the adaptive penalty weights, and which iterations to run.

Moves (``u`` at position ``i`` of route ``A``; ``v`` at ``j`` of route ``B``); the
neighbourhood is granular: only pairs where ``v`` is among the nearest neighbours of ``u``.

====  ==================  =====================================================
code  name                effect
====  ==================  =====================================================
0     relocate-after      ``u`` moves right after ``v``
1     relocate-before     ``u`` moves right before ``v``
2     swap                ``u`` and ``v`` exchange places
3     2-opt*              ``A[..u] + B[v..]`` and ``B[..v-1] + A[u+1..]`` (inter-route)
                          or the reversal of ``A[i+1..j]`` (intra-route 2-opt)
4     or-opt-after        ``u`` and its successor move right after ``v``
5     or-opt-3            ``u`` and its two successors move right after ``v``
6     swap-2-1            ``u`` and its successor take ``v``'s place, ``v`` theirs
                          (inter-route only; void within a route)
7     relocate-empty      ``u`` opens an empty route ``v`` (``v`` is a route slot)
8     split               ``A[..u]`` stays, ``A[u+1..]`` becomes the empty route ``v``
                          (2-opt* with an empty route; ``Schedule.split_moves``)
====  ==================  =====================================================

Codes 5 and 6 are the string moves of PyVRP's and HGS's exchange neighbourhoods
(``(3, 0)`` and ``(2, 1)`` in Vidal's notation); ``Schedule.pair_moves`` turns them off
(``TabuParams(string_moves=False)``), leaving codes 0-4, 7 and 8.

Moves within a route are taken only when they improve (``Schedule.intra_descent``): the
tabu walk is over the assignment, as in the paper, and the order within a route descends.

Infeasible solutions are allowed and penalized (capacity excess times ``alpha``, time warp
times ``beta``), with weights adapted every iteration as in Cordeau, Laporte and Mercier's
unified tabu search (2001); attributes are (customer, route) pairs.

Every kernel takes ``fleet=None`` on today's CVRPTW, and numba prunes the fleet branches at
compile time; with a :class:`hqts.search.vehicles.FleetArrays` record each route slot is a
vehicle and every move is judged against the vehicles of the routes it changes (issue 28).

One iteration is four phases, each a function: :func:`evaluate_moves` (re-evaluate the
moves that touch a changed route), :func:`select_move`, :func:`apply_move`, and
:func:`update_record` with :func:`adapt_weights`. :func:`tabu_iterations` runs them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.segments import TW, C, Problem, Q, arc, cat, load, node_segment, store
from hqts.search.vehicles import (
    allowed_run,
    empties_changed,
    extra_excess_delta,
    fleet_totals,
    tail_onto,
    terms,
    update_open_suffix,
    vehicle_of,
    vehicle_row,
)

_INF = 1e300

(RELOCATE_AFTER, RELOCATE_BEFORE, SWAP, TWO_OPT, OR_OPT, OR_OPT3, SWAP21, RELOCATE_EMPTY,
 SPLIT) = range(9)  # fmt: skip
#: Number of move codes; the moves of a (customer, neighbour) pair are the first
#: ``INTRA_MOVES`` (the name is historical: they are also the inter-route ones), and those
#: onto an empty route the last two.
NUM_MOVES = 9
INTRA_MOVES = 7
#: ``Schedule.pair_moves`` without the string moves (codes 5 and 6).
BASIC_PAIR_MOVES = 5


class Solution(NamedTuple):
    """One solution's arrays (see the module docstring)."""

    routes: NDArray[np.int64]
    rlen: NDArray[np.int64]
    route_of: NDArray[np.int64]
    pos_of: NDArray[np.int64]
    fw: NDArray[np.float64]
    bw: NDArray[np.float64]


class Record(NamedTuple):
    """The best feasible solution so far, and the best since the last restart (the walk).

    Only the node sequences are kept (not the segment data); the costs are one-element
    arrays so that the kernel can update them in place (``inf`` when there is none).
    """

    best_routes: NDArray[np.int64]
    best_rlen: NDArray[np.int64]
    best_cost: NDArray[np.float64]
    walk_routes: NDArray[np.int64]
    walk_rlen: NDArray[np.int64]
    walk_cost: NDArray[np.float64]


class Memory(NamedTuple):
    """Tabu and long-term memories, both ``(N, R)`` over (customer, route slot).

    ``tabu[c, r]`` is the iteration until which ``c`` may not be put in ``r``;
    ``freq[c, r]`` counts how often it was.
    """

    tabu: NDArray[np.int64]
    freq: NDArray[np.float64]


class MoveCache(NamedTuple):
    """Deltas of every move ``[u, k, code]``, ``k`` indexing ``u``'s neighbours (``K``: an
    empty route), kept between iterations: only moves that touch a changed route are
    re-evaluated, and the others' deltas are still exact.
    """

    distance: NDArray[np.float64]
    excess: NDArray[np.float64]
    warp: NDArray[np.float64]
    valid: NDArray[np.bool_]


class Penalties(NamedTuple):
    """Penalty weights and the diversification term.

    Attributes
    ----------
    weights
        ``[alpha, beta]``: the weights of capacity excess and time warp, updated in place.
    step
        ``delta`` of the updates ``w *= 1 + delta`` / ``w /= 1 + delta``.
    diversification
        ``lambda`` of the frequency penalty on non-improving moves.
    scale
        ``sqrt(n m)``, the scale of that penalty (Cordeau et al. 2001).
    """

    weights: NDArray[np.float64]
    step: float
    diversification: float
    scale: float


class Schedule(NamedTuple):
    """Which iterations to run.

    Attributes
    ----------
    first
        Global number of the first iteration (the memories use it).
    iterations
        Iterations to run.
    tenures
        Pre-drawn tabu tenure of each of those iterations, so that the kernel needs no
        random state of its own.
    last_improvement
        Global number of the iteration of the last new best (or of the last restart).
    restart_after
        Iterations without a new best after which the kernel returns for a restart.
    cached
        The move cache holds the deltas of the current solution (it has not changed since
        the previous call returned): the first iteration then re-evaluates nothing.
    pair_moves
        How many of the pair move codes (0 to ``INTRA_MOVES - 1``) are evaluated:
        ``INTRA_MOVES`` for all, ``BASIC_PAIR_MOVES`` without the string moves.
    intra_descent
        A move within a route is admissible only when it lowers the penalized objective
        (``TabuParams(intra_descent=...)``).
    split_moves
        Evaluate the split of a route into two (code 8, ``TabuParams(split_moves=...)``).
    """

    first: int
    iterations: int
    tenures: NDArray[np.int64]
    last_improvement: int
    restart_after: int
    cached: bool = False
    pair_moves: int = INTRA_MOVES
    intra_descent: bool = True
    split_moves: bool = False


@njit(cache=True)
def update_route(problem: Problem, sol: Solution, r: int) -> None:
    """Recompute the prefix/suffix segment data and positions of route ``r``."""
    routes = sol.routes
    m = sol.rlen[r] + 2
    store(sol.fw, r, 0, node_segment(problem, routes[r, 0]))
    for p in range(1, m):
        b = routes[r, p]
        s = cat(load(sol.fw, r, p - 1), node_segment(problem, b), arc(problem, routes[r, p - 1], b))
        store(sol.fw, r, p, s)
    store(sol.bw, r, m - 1, node_segment(problem, routes[r, m - 1]))
    for p in range(m - 2, -1, -1):
        a = routes[r, p]
        s = cat(node_segment(problem, a), load(sol.bw, r, p + 1), arc(problem, a, routes[r, p + 1]))
        store(sol.bw, r, p, s)
    for p in range(1, m - 1):
        c = routes[r, p]
        sol.route_of[c] = r
        sol.pos_of[c] = p


@njit(cache=True, inline="always")
def _first(fleet):  # type: ignore[no-untyped-def]
    """The first client node: 1 (after the depot), or after a fleet's terminal nodes."""
    if fleet is None:
        return 1
    return fleet.first


@njit(cache=True)
def _update(problem, sol, r, fleet):  # type: ignore[no-untyped-def]
    """:func:`update_route`, and a fleet's open suffixes (:mod:`hqts.search.vehicles`)."""
    update_route(problem, sol, r)
    if fleet is not None:
        update_open_suffix(problem, sol, fleet, r)


@njit(cache=True)
def insert_customer(problem: Problem, sol: Solution, r: int, p: int, c: int) -> None:
    """Put customer ``c`` between positions ``p`` and ``p + 1`` of route ``r``."""
    routes, rlen = sol.routes, sol.rlen
    m = rlen[r]
    for q in range(m + 1, p, -1):
        routes[r, q + 1] = routes[r, q]
    routes[r, p + 1] = c
    rlen[r] = m + 1
    update_route(problem, sol, r)


@njit(cache=True)
def totals(problem: Problem, sol: Solution) -> tuple[float, float, float, int, int]:
    """(distance, capacity excess, time warp, first empty slot or -1, routes used)."""
    dist = 0.0
    excess = 0.0
    warp = 0.0
    empty = -1
    used = 0
    for r in range(sol.rlen.shape[0]):
        s = load(sol.fw, r, sol.rlen[r] + 1)
        dist += s[C]
        excess += max(0.0, s[Q] - problem.capacity)
        warp += s[TW]
        if sol.rlen[r] > 0:
            used += 1
        elif empty < 0:
            empty = r
    return dist, excess, warp, empty, used


@njit(cache=True, inline="always")
def _totals(problem, sol, fleet):  # type: ignore[no-untyped-def]
    """:func:`totals`, or a fleet's (cost, excess, violation, -1, used), which fills
    ``fleet.empty`` with a free vehicle of each type."""
    if fleet is None:
        return totals(problem, sol)
    cost, excess, warp, used = fleet_totals(sol, fleet)
    return cost, excess, warp, -1, used


# --- phase 1: evaluate moves -------------------------------------------------------------


@njit(cache=True)
def _seq_with_middle(problem, sol, r, lo, hi, mid, nmid):  # type: ignore[no-untyped-def]
    """Segment of route ``r`` with positions ``lo..hi`` replaced by ``mid[0:nmid]``."""
    s = load(sol.fw, r, lo - 1)
    prev = sol.routes[r, lo - 1]
    for k in range(nmid):
        b = mid[k]
        s = cat(s, node_segment(problem, b), arc(problem, prev, b))
        prev = b
    return cat(s, load(sol.bw, r, hi + 1), arc(problem, prev, sol.routes[r, hi + 1]))


@njit(cache=True)
def _copy_run(routes, r, lo, hi, out, n):  # type: ignore[no-untyped-def]
    """Append ``routes[r, lo:hi]`` to ``out[n:]``; return the new length."""
    for p in range(lo, hi):
        out[n] = routes[r, p]
        n += 1
    return n


@njit(cache=True, inline="always")
def _string_length(mtype):  # type: ignore[no-untyped-def]
    """How many consecutive customers, from ``u`` on, move under ``mtype`` (or-opt: 2 or 3)."""
    return 2 if mtype == OR_OPT else 3 if mtype == OR_OPT3 else 1


@njit(cache=True)
def intra_sequence(mtype, routes, r, i, j, out, first=1):  # type: ignore[no-untyped-def]
    """Write the new customer order of route ``r`` after an intra-route move into ``out``.

    Returns ``(lo, hi, nmid)``: positions ``lo..hi`` of the old route are replaced by
    ``out[0:nmid]``; ``nmid == -1`` when the move is void. It takes ``routes``, not the
    :class:`Solution`, as the per-move helpers do (see :func:`_around`). ``first``: the first
    client node (nodes below it end a route).
    """
    if mtype == RELOCATE_AFTER:  # u (at i) right after v (at j)
        if j == i - 1 or j == i:
            return 0, 0, -1
        if i < j:
            n = _copy_run(routes, r, i + 1, j + 1, out, 0)
            out[n] = routes[r, i]
            return i, j, n + 1
        out[0] = routes[r, i]
        return j + 1, i, _copy_run(routes, r, j + 1, i, out, 1)
    if mtype == RELOCATE_BEFORE:
        if j == i + 1 or j == i:
            return 0, 0, -1
        if i < j:
            n = _copy_run(routes, r, i + 1, j, out, 0)
            out[n] = routes[r, i]
            return i, j - 1, n + 1
        out[0] = routes[r, i]
        return j, i, _copy_run(routes, r, j, i, out, 1)
    if mtype == SWAP:
        lo = min(i, j)
        hi = max(i, j)
        n = _copy_run(routes, r, lo, hi + 1, out, 0)
        out[0] = routes[r, hi]
        out[n - 1] = routes[r, lo]
        return lo, hi, n
    if mtype == TWO_OPT:  # reverse positions i+1..j (creates arc u -> v)
        if j <= i + 1:
            return 0, 0, -1
        n = 0
        for p in range(j, i, -1):
            out[n] = routes[r, p]
            n += 1
        return i + 1, j, n
    if mtype == OR_OPT or mtype == OR_OPT3:  # u and its successor(s) right after v
        cnt = _string_length(mtype)
        if routes[r, i + 1] < first or (cnt == 3 and routes[r, i + 2] < first):
            return 0, 0, -1
        if i - 1 <= j <= i + cnt - 1:
            return 0, 0, -1
        if i < j:
            n = _copy_run(routes, r, i + cnt, j + 1, out, 0)
            _copy_run(routes, r, i, i + cnt, out, n)
            return i, j, n + cnt
        _copy_run(routes, r, i, i + cnt, out, 0)
        return j + 1, i + cnt - 1, _copy_run(routes, r, j + 1, i, out, cnt)
    return 0, 0, -1


@njit(cache=True, inline="always")
def _arc(time, cost, i, j):  # type: ignore[no-untyped-def]
    """:func:`hqts.model.segments.arc` from the two matrices (see :func:`_around`)."""
    return (time[i, j], cost[i, j])


@njit(cache=True, inline="always")
def _around(routes, fw, bw, time, cost, a, i, b, j):  # type: ignore[no-untyped-def]
    """What the inter-route moves of ``u`` (at ``i`` of ``a``) towards ``v`` (at ``j`` of
    ``b``) read from the arrays: ``(segments, arcs)``, for :func:`_inter_segments`.

    ``segments``: the prefix segments ``A[..i-1]``, ``A[..i]``, ``B[..j-1]``, ``B[..j]`` and
    the suffixes ``A[i+1..]``, ``B[j..]``, ``B[j+1..]``; ``arcs``, with ``p``/``q`` the stops
    before/after ``u`` in ``a`` and ``v`` in ``b``: ``v->u, u->qb, pb->u, u->v, pa->v,
    v->qa, pb->qa, qa->qb``.

    Why arrays in, values out, and no branch: this runs for every (customer, neighbour)
    pair, and numba counts a reference to every array that a function binds: an atomic
    increment and decrement per array, per call (per record: one per array it holds).
    Numba prunes the pair in straight-line code, but not across the branches of a helper
    such as :func:`_inter_segments`; reading the records there made the move evaluation
    about twice as slow.
    """
    u, v = routes[a, i], routes[b, j]
    pa, qa = routes[a, i - 1], routes[a, i + 1]
    pb, qb = routes[b, j - 1], routes[b, j + 1]
    segments = (
        load(fw, a, i - 1), load(fw, a, i), load(fw, b, j - 1), load(fw, b, j),
        load(bw, a, i + 1), load(bw, b, j), load(bw, b, j + 1),
    )  # fmt: skip
    arcs = (
        _arc(time, cost, v, u), _arc(time, cost, u, qb), _arc(time, cost, pb, u),
        _arc(time, cost, u, v), _arc(time, cost, pa, v), _arc(time, cost, v, qa),
        _arc(time, cost, pb, qa), _arc(time, cost, qa, qb),
    )  # fmt: skip
    return segments, arcs


@njit(cache=True, inline="always")
def _inter_segments(mtype, pieces, nv, around, extra):  # type: ignore[no-untyped-def]
    """New segments of routes ``a`` and ``b`` after an inter-route move (O(1)).

    ``pieces = (nu, rem1, pair, rem2, triple, rem3, tail2)``: ``u``'s own segment, route
    ``a`` without ``u``; the segment of ``u`` and its successor and route ``a`` without
    both; the same for ``u`` and its two successors; and ``a``'s suffix after ``u``'s
    successor (valid only when ``u`` has that many successors; the caller skips the move
    otherwise). They depend on ``u`` only, so the caller computes them once for all of
    ``u``'s neighbours; ``nv`` is ``v``'s own segment and ``around`` what :func:`_around`
    read. ``extra``: the arcs ``z -> qb`` and ``v -> z``, with ``z`` the stop two after
    ``u`` in ``a``. Only values come in: see :func:`_around`.
    Returns ``(valid, new a, new b)``.
    """
    nu, rem1, pair, rem2, triple, rem3, tail2 = pieces
    (fa_p, fa, fb_p, fb, ba_q, bb, bb_q), arcs = around
    vu, u_qb, pb_u, uv, pa_v, v_qa, pb_qa, qa_qb = arcs
    z_qb, v_z = extra
    if mtype == RELOCATE_AFTER:
        return True, rem1, cat(cat(fb, nu, vu), bb_q, u_qb)
    if mtype == RELOCATE_BEFORE:
        return True, rem1, cat(cat(fb_p, nu, pb_u), bb, uv)
    if mtype == SWAP:
        sa = cat(cat(fa_p, nv, pa_v), ba_q, v_qa)
        sb = cat(cat(fb_p, nu, pb_u), bb_q, u_qb)
        return True, sa, sb
    if mtype == TWO_OPT:  # 2-opt*: A[..u] + B[v..], B[..v-1] + A[u+1..]
        return True, cat(fa, bb, uv), cat(fb_p, ba_q, pb_qa)
    if mtype == OR_OPT:  # u, succ(u) after v
        return True, rem2, cat(cat(fb, pair, vu), bb_q, qa_qb)
    if mtype == OR_OPT3:  # u and two successors (the last is z) after v
        return True, rem3, cat(cat(fb, triple, vu), bb_q, z_qb)
    if mtype == SWAP21:  # A[..u-1] + v + A[z..], B[..v-1] + u succ(u) + B[v+1..]
        sa = cat(cat(fa_p, nv, pa_v), tail2, v_z)
        sb = cat(cat(fb_p, pair, pb_u), bb_q, qa_qb)
        return True, sa, sb
    return False, nu, nu


@njit(cache=True, inline="always")
def _removal_pieces(problem, sol, u, a, i):  # type: ignore[no-untyped-def]
    """The ``pieces`` of :func:`_inter_segments` for ``u`` at ``i`` of ``a``."""
    routes, fw, bw = sol.routes, sol.fw, sol.bw
    la = sol.rlen[a]
    pa = routes[a, i - 1]
    fa_p = load(fw, a, i - 1)
    nu = node_segment(problem, u)
    rem1 = cat(fa_p, load(bw, a, i + 1), arc(problem, pa, routes[a, i + 1]))
    pair = rem2 = triple = rem3 = tail2 = nu
    if i + 1 <= la:
        x = routes[a, i + 1]
        pair = cat(nu, node_segment(problem, x), arc(problem, u, x))
        tail2 = load(bw, a, i + 2)
        rem2 = cat(fa_p, tail2, arc(problem, pa, routes[a, i + 2]))
        if i + 2 <= la:
            y = routes[a, i + 2]
            triple = cat(pair, node_segment(problem, y), arc(problem, x, y))
            rem3 = cat(fa_p, load(bw, a, i + 3), arc(problem, pa, routes[a, i + 3]))
    return nu, rem1, pair, rem2, triple, rem3, tail2


@njit(cache=True, inline="always")
def _store_move(moves, u, kk, mtype, dc, dex, dtw):  # type: ignore[no-untyped-def]
    moves.valid[u, kk, mtype] = True
    moves.distance[u, kk, mtype] = dc
    moves.excess[u, kk, mtype] = dex
    moves.warp[u, kk, mtype] = dtw


@njit(cache=True)
def _evaluate_intra(problem, sol, moves, u, kk, a, i, j, scratch, n_pair, first, va):  # type: ignore[no-untyped-def]
    """Deltas of the intra-route moves of ``u`` (at ``i``) towards the stop at ``j``;
    ``va``: ``None``, or route ``a``'s vehicle (:func:`hqts.search.vehicles.vehicle_of`)."""
    n = sol.rlen[a]
    old = load(sol.fw, a, n + 1)
    ex_old = max(0.0, old[Q] - problem.capacity)
    routes = sol.routes
    for mtype in range(n_pair):
        lo, hi, nmid = intra_sequence(mtype, routes, a, i, j, scratch, first)
        if nmid < 0:
            continue
        s = _seq_with_middle(problem, sol, a, lo, hi, scratch, nmid)
        if va is None:
            _store_move(
                moves, u, kk, mtype,
                s[C] - old[C], max(0.0, s[Q] - problem.capacity) - ex_old, s[TW] - old[TW],
            )  # fmt: skip
        else:
            c0, x0, w0 = terms(va, old, n)
            c1, x1, w1 = terms(va, s, n)
            _store_move(moves, u, kk, mtype, c1 - c0, x1 - x0, w1 - w0)


@njit(cache=True, inline="always")
def _excess(problem, old_a, old_b):  # type: ignore[no-untyped-def]
    """Capacity excess of routes ``a`` and ``b`` as they are (before a move)."""
    cap = problem.capacity
    return max(0.0, old_a[Q] - cap) + max(0.0, old_b[Q] - cap)


@njit(cache=True, inline="always")
def _store_inter(problem, moves, u, kk, mtype, old_a, old_b, ex_ab, na, nb):  # type: ignore[no-untyped-def]
    """Store the deltas of an inter-route move; ``ex_ab`` is :func:`_excess` of the pair."""
    cap = problem.capacity
    _store_move(
        moves, u, kk, mtype,
        na[C] + nb[C] - old_a[C] - old_b[C],
        max(0.0, na[Q] - cap) + max(0.0, nb[Q] - cap) - ex_ab,
        na[TW] + nb[TW] - old_a[TW] - old_b[TW],
    )  # fmt: skip


@njit(cache=True, inline="always")
def _fits(room, la, lb, mtype, i, j):  # type: ignore[no-untyped-def]
    """Whether both routes of an inter-route move still fit in a route slot.

    ``room``: the customers a slot holds, ``routes.shape[1] - 2`` (all of them up to 1,000
    customers, see :func:`hqts.search.construction.max_route_length`, where this never refuses a
    move); ``la``, ``lb``: the lengths of routes ``a`` and ``b``.
    """
    if mtype == RELOCATE_AFTER or mtype == RELOCATE_BEFORE or mtype == SWAP21:
        return lb + 1 <= room
    if mtype == OR_OPT:
        return lb + 2 <= room
    if mtype == OR_OPT3:
        return lb + 3 <= room
    if mtype == TWO_OPT:  # A[..i] + B[j..] and B[..j-1] + A[i+1..]
        return i + lb - j + 1 <= room and j - 1 + la - i <= room
    return True


@njit(cache=True, inline="always")
def _new_lengths(mtype, la, lb, i, j):  # type: ignore[no-untyped-def]
    """Client counts of routes ``a`` and ``b`` after an inter-route move."""
    if mtype == SWAP:
        return la, lb
    if mtype == TWO_OPT:
        return i + lb - j + 1, j - 1 + la - i
    if mtype == SPLIT:
        return i, la - i
    cnt = _string_length(mtype)
    if mtype == SWAP21:
        return la - 1, lb + 1
    return la - cnt, lb + cnt


@njit(cache=True, inline="always")
def _site_ok(fleet, routes, mtype, a, i, b, j, la, lb):  # type: ignore[no-untyped-def]
    """Whether the clients an inter-route move puts on ``a`` and ``b`` may go there."""
    ka, kb = fleet.klass[a], fleet.klass[b]
    if ka == kb:
        return True
    if mtype == TWO_OPT:
        return allowed_run(fleet, routes, a, i + 1, la, kb) and allowed_run(
            fleet, routes, b, j, lb, ka
        )
    if mtype == SPLIT:
        return allowed_run(fleet, routes, a, i + 1, la, kb)
    cnt = 2 if mtype == SWAP21 else _string_length(mtype)
    if not allowed_run(fleet, routes, a, i, i + cnt - 1, kb):
        return False
    if mtype == SWAP or mtype == SWAP21:
        return fleet.allowed[ka, routes[b, j]]
    return True


@njit(cache=True, inline="always")
def _store_fleet(moves, u, kk, mtype, va, vb, old_a, old_b, la, lb, na, nb, i, j, dx):  # type: ignore[no-untyped-def]
    """Store the deltas of an inter-route move against each route's own vehicle; ``dx``: the
    excess change over the load dimensions after the first."""
    ma, mb = _new_lengths(mtype, la, lb, i, j)
    ca, xa, wa = terms(va, old_a, la)
    cb, xb, wb = terms(vb, old_b, lb)
    ca2, xa2, wa2 = terms(va, na, ma)
    cb2, xb2, wb2 = terms(vb, nb, mb)
    _store_move(moves, u, kk, mtype, ca2 + cb2 - ca - cb, xa2 + xb2 - xa - xb + dx,
                wa2 + wb2 - wa - wb)  # fmt: skip


@njit(cache=True)  # not inlined, so that its fleet branches are pruned before inlining
def _evaluate_empty(problem, sol, moves, u, kk, a, i, b, old_a, pieces, split, fleet):  # type: ignore[no-untyped-def]
    """Deltas of moving ``u`` onto the empty route ``b`` and of splitting ``a`` after ``u``."""
    routes, la = sol.routes, sol.rlen[a]
    s0, s1 = routes[b, 0], routes[b, 1]  # the empty route's terminals (the depot, twice)
    start, end = node_segment(problem, s0), node_segment(problem, s1)
    alone = cat(cat(start, pieces[0], arc(problem, s0, u)), end, arc(problem, u, s1))
    old_b = load(sol.fw, b, 1)
    if fleet is None:
        ex_ab = _excess(problem, old_a, old_b)
        _store_inter(problem, moves, u, kk, RELOCATE_EMPTY, old_a, old_b, ex_ab, pieces[1],
                     alone)  # fmt: skip
    elif fleet.allowed[fleet.klass[b], u]:
        va, vb = vehicle_of(fleet, a), vehicle_of(fleet, b)
        dx = 0.0
        if fleet.qx.shape[1]:
            dx = extra_excess_delta(fleet, routes, RELOCATE_EMPTY, a, i, b, 0, la, 0)
        _store_fleet(moves, u, kk, RELOCATE_EMPTY, va, vb, old_a, old_b, la, 0,
                     pieces[1], alone, i, 0, dx)  # fmt: skip
    if split and i < la:
        # A[..u] -> depot, and depot -> A[u+1..] on the empty route. In distance it never
        # gains (triangle inequality), but it can remove time warp and opens a route where
        # the walk can gather customers: relocate-empty opens one with a single customer.
        ea = routes[a, la + 1]
        head = cat(load(sol.fw, a, i), node_segment(problem, ea), arc(problem, u, ea))
        if fleet is None:
            tail = cat(start, load(sol.bw, a, i + 1), arc(problem, s0, routes[a, i + 1]))
            ex_ab = _excess(problem, old_a, old_b)
            _store_inter(problem, moves, u, kk, SPLIT, old_a, old_b, ex_ab, head, tail)
        elif _site_ok(fleet, routes, SPLIT, a, i, b, 0, la, 0):
            tail = tail_onto(problem, sol, fleet.bw0, start, s0, a, i + 1, b)
            va, vb = vehicle_of(fleet, a), vehicle_of(fleet, b)
            dx = 0.0
            if fleet.qx.shape[1]:
                dx = extra_excess_delta(fleet, routes, SPLIT, a, i, b, 0, la, 0)
            _store_fleet(moves, u, kk, SPLIT, va, vb, old_a, old_b, la, 0, head, tail, i, 0, dx)


@njit(cache=True, inline="always")
def _fleet_two_opt(problem, sol, bw0, a, i, b, j):  # type: ignore[no-untyped-def]
    """2-opt* segments that keep each vehicle's own end terminal."""
    routes = sol.routes
    na = tail_onto(problem, sol, bw0, load(sol.fw, a, i), routes[a, i], b, j, a)
    nb = tail_onto(problem, sol, bw0, load(sol.fw, b, j - 1), routes[b, j - 1], a, i + 1, b)
    return na, nb


# Compiled on its own, not inlined into evaluate_moves: numba inlines by copying a callee's
# IR, with every helper inlined into it, before it prunes the fleet branches, and that copy
# was half of the first run's compile. Called once per re-evaluated customer, the call costs
# nothing measurable (benchmarks/results/first-run/).
@njit(cache=True)
def _evaluate_customer(  # type: ignore[no-untyped-def]
    problem, nbrs, sol, moves, dirty, empty, scratch, u, with_empty, n_pair, split, fleet
):
    """Re-evaluate the moves of ``u`` that touch a route changed by the last move.

    ``n_pair``: the pair move codes evaluated (``Schedule.pair_moves``); ``split``: whether
    the split after ``u`` is (``Schedule.split_moves``); ``fleet``: ``None``, or the
    vehicles of the slots (:mod:`hqts.search.vehicles`).

    The moves onto the empty route are re-evaluated when ``u``'s route changed or when
    ``with_empty`` is set (whether there is an empty route changed): their deltas do not
    depend on which slot is empty (of a fleet: which slot of a vehicle type).
    """
    a = sol.route_of[u]
    i = sol.pos_of[u]
    K = nbrs.shape[1]
    la = sol.rlen[a]
    old_a = load(sol.fw, a, la + 1)
    pieces = _removal_pieces(problem, sol, u, a, i)
    # The arrays of the per-move helpers, bound once per customer (see _around).
    routes, fw, bw = sol.routes, sol.fw, sol.bw
    time, cost = problem.time, problem.cost
    room = routes.shape[1] - 2
    first = _first(fleet)
    n_empty = 1
    if fleet is not None:  # what the pairs read of the fleet, bound once (see _around)
        n_empty, klass, bw0, site, veh = (
            fleet.empty.shape[0], fleet.klass, fleet.bw0, fleet.site, fleet.veh
        )  # fmt: skip
        multi = fleet.qx.shape[1] > 0
        va = vehicle_row(veh, a)
    for kk in range(K + n_empty):
        if kk < K:
            v = nbrs[u, kk]
            b = sol.route_of[v]
            j = sol.pos_of[v]
            if b < 0:  # v is left out (optional visits): no move with it
                for mtype in range(NUM_MOVES):
                    moves.valid[u, kk, mtype] = False
                continue
            if not (dirty[a] or dirty[b]):
                continue
        else:
            b = empty if fleet is None else fleet.empty[kk - K]
            j = 0
            if not (dirty[a] or with_empty):
                continue
        for mtype in range(NUM_MOVES):
            moves.valid[u, kk, mtype] = False
        if kk >= K:
            # A lone customer onto an empty route is no change, unless it changes vehicle.
            if b < 0 or (la == 1 and (fleet is None or fleet.klass[a] == fleet.klass[b])):
                continue
            _evaluate_empty(problem, sol, moves, u, kk, a, i, b, old_a, pieces, split, fleet)
        elif b == a:
            if fleet is None:  # (no fleet variable exists on today's problem)
                _evaluate_intra(problem, sol, moves, u, kk, a, i, j, scratch, n_pair, first, None)
            else:
                _evaluate_intra(problem, sol, moves, u, kk, a, i, j, scratch, n_pair, first, va)
        else:
            lb = sol.rlen[b]
            old_b = load(fw, b, lb + 1)
            ex_ab = _excess(problem, old_a, old_b)  # once per pair, not per move type
            nv = node_segment(problem, v)
            around = _around(routes, fw, bw, time, cost, a, i, b, j)
            z = routes[a, min(i + 2, la + 1)]
            extra = (_arc(time, cost, z, routes[b, j + 1]), _arc(time, cost, v, z))
            for mtype in range(n_pair):
                if (mtype == OR_OPT or mtype == SWAP21) and i == la:
                    continue  # u has no successor
                if mtype == OR_OPT3 and i + 2 > la:
                    continue  # u has fewer than two successors
                if not _fits(room, la, lb, mtype, i, j):
                    continue
                if fleet is None:
                    ok, na, nb = _inter_segments(mtype, pieces, nv, around, extra)
                    if ok:
                        _store_inter(problem, moves, u, kk, mtype, old_a, old_b, ex_ab, na, nb)
                elif not (site and klass[a] != klass[b]) or _site_ok(
                    fleet, routes, mtype, a, i, b, j, la, lb
                ):
                    ok, na, nb = _inter_segments(mtype, pieces, nv, around, extra)
                    if mtype == TWO_OPT:
                        na, nb = _fleet_two_opt(problem, sol, bw0, a, i, b, j)
                    dx = 0.0
                    if multi:
                        dx = extra_excess_delta(fleet, routes, mtype, a, i, b, j, la, lb)
                    if ok:
                        _store_fleet(moves, u, kk, mtype, va, vehicle_row(veh, b), old_a,
                                     old_b, la, lb, na, nb, i, j, dx)  # fmt: skip


@njit(cache=True, inline="always")
def _bound_customer(moves, bound, u):  # type: ignore[no-untyped-def]
    """Smallest distance, excess and warp deltas over ``u``'s valid moves (``_INF``: none)."""
    bc = _INF
    bx = _INF
    bt = _INF
    for kk in range(moves.valid.shape[1]):
        for mtype in range(NUM_MOVES):
            if moves.valid[u, kk, mtype]:
                bc = min(bc, moves.distance[u, kk, mtype])
                bx = min(bx, moves.excess[u, kk, mtype])
                bt = min(bt, moves.warp[u, kk, mtype])
    bound[u, 0] = bc
    bound[u, 1] = bx
    bound[u, 2] = bt


@njit(cache=True)
def evaluate_moves(  # type: ignore[no-untyped-def]
    problem, nbrs, sol, moves, dirty, empty, scratch, bound, with_empty, n_pair, split, fleet=None
):
    """Phase 1: re-evaluate every move that touches a route marked ``dirty``.

    The cached deltas of all other moves are still exact; only their weighting changes,
    which :func:`select_move` applies. ``bound[u]`` gets the smallest (distance, excess,
    warp) delta over the moves of each re-evaluated ``u``; ``with_empty``: re-evaluate
    every customer's move onto an empty route (needed when one appeared or the last
    disappeared); ``n_pair`` and ``split``: ``Schedule.pair_moves`` and
    ``Schedule.split_moves``; ``fleet``: ``None`` or the slots' vehicles
    (:mod:`hqts.search.vehicles`).
    """
    route_of = sol.route_of
    K = nbrs.shape[1]
    for u in range(_first(fleet), problem.cost.shape[0]):
        if route_of[u] < 0:
            continue  # left out (optional visits, hqts.search.visits_engine): no move
        # Only customers with a move that touches a changed route (checked here, not in a
        # call per customer: the calls would dominate at thousands of customers).
        touched = with_empty or dirty[route_of[u]]
        kk = 0
        while not touched and kk < K:
            touched = dirty[route_of[nbrs[u, kk]]]
            kk += 1
        if touched:
            _evaluate_customer(
                problem, nbrs, sol, moves, dirty, empty, scratch, u, with_empty, n_pair, split,
                fleet,
            )  # fmt: skip
            _bound_customer(moves, bound, u)


# --- phase 2: select ---------------------------------------------------------------------


@njit(cache=True, inline="always")
def _attribute(sol, memory, mtype, u, v, a, b, it, first):  # type: ignore[no-untyped-def]
    """(is tabu, frequency) of the (customer, route) attributes an inter-route move adds
    (for the moves onto the empty route, ``v`` is its slot)."""
    tabu, freq = memory.tabu, memory.freq
    if mtype == SWAP or mtype == SWAP21:
        return tabu[u, b] > it or tabu[v, a] > it, freq[u, b] + freq[v, a]
    if mtype == TWO_OPT:
        x = sol.routes[a, sol.pos_of[u] + 1]
        if x >= first:
            return tabu[v, a] > it or tabu[x, b] > it, freq[v, a] + freq[x, b]
        return tabu[v, a] > it, freq[v, a] + 0.0
    if mtype == SPLIT:  # u's successor leads the stops that move to the empty route b
        x = sol.routes[a, sol.pos_of[u] + 1]
        return tabu[x, b] > it, freq[x, b]
    return tabu[u, b] > it, freq[u, b]


@njit(cache=True)
def select_move(  # type: ignore[no-untyped-def]
    problem,
    nbrs,
    sol,
    record,
    memory,
    moves,
    penalties,
    current,
    empty,
    it,
    bound,
    intra_descent,
    fleet=None,
):
    """Phase 2: the best admissible move under the current weights.

    ``current`` is the (distance, excess, warp) of the solution. A tabu move is admissible
    when it gives a new best feasible solution (aspiration); non-improving inter-route
    moves pay the frequency penalty. With ``intra_descent``, a move within a route is
    admissible only when it improves: the walk's non-improving steps are assignment
    changes. Returns ``(code, u, v)``, code ``-1`` when every move is tabu or void. A
    customer whose ``bound`` (the smallest deltas over its moves, see
    :func:`evaluate_moves`) cannot beat the best value so far is skipped: with
    non-negative weights no move of it could, so the choice is the one of the full scan.
    """
    alpha = penalties.weights[0]
    beta = penalties.weights[1]
    tot_c, tot_ex, tot_tw = current
    K = nbrs.shape[1]
    best_val = _INF
    bm, bu, bv = -1, -1, -1
    div_base = penalties.diversification * tot_c * penalties.scale / (it + 1.0)
    first = _first(fleet)
    n_empty = 1 if fleet is None else fleet.empty.shape[0]
    for u in range(first, problem.cost.shape[0]):
        if bound[u, 0] + alpha * bound[u, 1] + beta * bound[u, 2] >= best_val:
            continue
        a = sol.route_of[u]
        if a < 0:
            continue  # left out (optional visits): its cached moves are stale
        for kk in range(K + n_empty):
            if kk < K:
                v = nbrs[u, kk]
                b = sol.route_of[v]
                if b < 0:
                    continue
                lo, hi = 0, INTRA_MOVES
            else:
                v = empty if fleet is None else fleet.empty[kk - K]
                b = v
                lo, hi = RELOCATE_EMPTY, NUM_MOVES
            for mtype in range(lo, hi):
                if not moves.valid[u, kk, mtype]:
                    continue
                dc = moves.distance[u, kk, mtype]
                dex = moves.excess[u, kk, mtype]
                dtw = moves.warp[u, kk, mtype]
                d = dc + alpha * dex + beta * dtw
                if d >= best_val:
                    continue  # the diversification term only adds: it cannot win
                if b == a and intra_descent and d >= -FEASIBILITY_TOL:
                    continue  # within a route only descents, whatever the aspiration
                feas = tot_ex + dex <= FEASIBILITY_TOL and tot_tw + dtw <= FEASIBILITY_TOL
                aspired = feas and tot_c + dc < record.best_cost[0] - FEASIBILITY_TOL
                if b == a:
                    if memory.tabu[u, a] > it and not aspired:
                        continue
                else:
                    is_tabu, fr = _attribute(sol, memory, mtype, u, v, a, b, it, first)
                    if is_tabu and not aspired:
                        continue
                    if d >= 0.0 and not aspired:
                        d += div_base * fr
                if d < best_val:
                    best_val = d
                    bm, bu, bv = mtype, u, v
    return bm, bu, bv


# --- phase 3: apply ----------------------------------------------------------------------


@njit(cache=True)
def _relocate(sol, memory, mtype, a, i, b, j, it, tenure, newa, newb):  # type: ignore[no-untyped-def]
    """Sequences after moving ``u`` (or ``u`` and its successor) from ``a`` into ``b``."""
    routes = sol.routes
    la, lb = sol.rlen[a], sol.rlen[b]
    cnt = _string_length(mtype)
    na = 0
    for p in range(0, la + 2):
        if p < i or p >= i + cnt:
            newa[na] = routes[a, p]
            na += 1
    if mtype == RELOCATE_AFTER or mtype == OR_OPT or mtype == OR_OPT3:
        ins = j + 1
    elif mtype == RELOCATE_BEFORE:
        ins = j
    else:
        ins = 1
    nb = 0
    for p in range(0, lb + 2):
        if p == ins:
            for t in range(cnt):
                newb[nb] = routes[a, i + t]
                nb += 1
        newb[nb] = routes[b, p]
        nb += 1
    for t in range(cnt):
        c = routes[a, i + t]
        memory.tabu[c, a] = it + tenure
        memory.freq[c, b] += 1.0
    return na, nb


@njit(cache=True)
def _swap(sol, memory, a, i, b, j, it, tenure, newa, newb):  # type: ignore[no-untyped-def]
    """Sequences after ``u`` (at ``i`` of ``a``) and ``v`` (at ``j`` of ``b``) swap routes."""
    routes = sol.routes
    u, v = routes[a, i], routes[b, j]
    na = _copy_run(routes, a, 0, sol.rlen[a] + 2, newa, 0)
    newa[i] = v
    nb = _copy_run(routes, b, 0, sol.rlen[b] + 2, newb, 0)
    newb[j] = u
    memory.tabu[u, a] = it + tenure
    memory.tabu[v, b] = it + tenure
    memory.freq[u, b] += 1.0
    memory.freq[v, a] += 1.0
    return na, nb


@njit(cache=True)
def _swap21(sol, memory, a, i, b, j, it, tenure, newa, newb):  # type: ignore[no-untyped-def]
    """Sequences after ``u`` and its successor (at ``i``, ``i + 1`` of ``a``) and ``v`` (at
    ``j`` of ``b``) exchange places."""
    routes = sol.routes
    u, x, v = routes[a, i], routes[a, i + 1], routes[b, j]
    na = _copy_run(routes, a, 0, i, newa, 0)
    newa[na] = v
    na = _copy_run(routes, a, i + 2, sol.rlen[a] + 2, newa, na + 1)
    nb = _copy_run(routes, b, 0, j, newb, 0)
    newb[nb] = u
    newb[nb + 1] = x
    nb = _copy_run(routes, b, j + 1, sol.rlen[b] + 2, newb, nb + 2)
    for c in (u, x):
        memory.tabu[c, a] = it + tenure
        memory.freq[c, b] += 1.0
    memory.tabu[v, b] = it + tenure
    memory.freq[v, a] += 1.0
    return na, nb


@njit(cache=True)
def _two_opt_star(sol, memory, a, i, b, j, it, tenure, newa, newb, first):  # type: ignore[no-untyped-def]
    """Sequences after exchanging the tails of ``a`` (after ``i``) and ``b`` (from ``j``).

    Each route keeps its own end terminal (its vehicle's end depot, see
    :mod:`hqts.search.vehicles`; on today's CVRPTW both are the depot).
    """
    routes = sol.routes
    x = routes[a, i + 1]
    v = routes[b, j]
    end_a, end_b = routes[a, sol.rlen[a] + 1], routes[b, sol.rlen[b] + 1]
    na = _copy_run(routes, a, 0, i + 1, newa, 0)
    na = _copy_run(routes, b, j, sol.rlen[b] + 2, newa, na)
    nb = _copy_run(routes, b, 0, j, newb, 0)
    nb = _copy_run(routes, a, i + 1, sol.rlen[a] + 2, newb, nb)
    newa[na - 1] = end_a
    newb[nb - 1] = end_b
    if x >= first:
        memory.tabu[x, a] = it + tenure
        memory.freq[x, b] += 1.0
    memory.tabu[v, b] = it + tenure
    memory.freq[v, a] += 1.0
    return na, nb


@njit(cache=True)
def _write_route(sol, r, seq, n):  # type: ignore[no-untyped-def]
    for p in range(n):
        sol.routes[r, p] = seq[p]
    sol.rlen[r] = n - 2


@njit(cache=True)
def apply_move(problem, sol, memory, mtype, u, v, it, tenure, scratch, fleet=None):  # type: ignore[no-untyped-def]
    """Phase 3: apply move ``(mtype, u, v)`` and mark its attributes tabu.

    Returns the two route slots it changed (the same slot twice for an intra-route move).
    """
    a = sol.route_of[u]
    i = sol.pos_of[u]
    if mtype == RELOCATE_EMPTY:
        b, j = v, 0
    elif mtype == SPLIT:
        # 2-opt* with the empty route b, whose tail from j = 1 is its end depot. The
        # depot's (0, route) attributes that this also marks are never read.
        b, j = v, 1
    else:
        b, j = sol.route_of[v], sol.pos_of[v]
    if a == b:
        lo, hi, nmid = intra_sequence(mtype, sol.routes, a, i, j, scratch, _first(fleet))
        for k in range(nmid):
            sol.routes[a, lo + k] = scratch[k]
        memory.tabu[u, a] = it + max(1, tenure // 2)
        _update(problem, sol, a, fleet)
        return a, b
    size = sol.rlen[a] + sol.rlen[b] + 2
    newa = np.empty(size, dtype=np.int64)
    newb = np.empty(size, dtype=np.int64)
    if mtype == SWAP:
        na, nb = _swap(sol, memory, a, i, b, j, it, tenure, newa, newb)
    elif mtype == TWO_OPT or mtype == SPLIT:
        na, nb = _two_opt_star(sol, memory, a, i, b, j, it, tenure, newa, newb, _first(fleet))
    elif mtype == SWAP21:
        na, nb = _swap21(sol, memory, a, i, b, j, it, tenure, newa, newb)
    else:
        na, nb = _relocate(sol, memory, mtype, a, i, b, j, it, tenure, newa, newb)
    _write_route(sol, a, newa, na)
    _write_route(sol, b, newb, nb)
    _update(problem, sol, a, fleet)
    _update(problem, sol, b, fleet)
    return a, b


# --- phase 4: record and weights ---------------------------------------------------------


@njit(cache=True)
def _copy_routes(routes, rlen, dst_routes, dst_rlen):  # type: ignore[no-untyped-def]
    """Copy the node sequences (only; not the segment data) of every route slot."""
    for r in range(routes.shape[0]):
        dst_rlen[r] = rlen[r]
        for p in range(rlen[r] + 2):
            dst_routes[r, p] = routes[r, p]


@njit(cache=True)
def update_record(problem, sol, record, current, used):  # type: ignore[no-untyped-def]
    """Phase 4a: keep the solution as the walk's best and the best; True on a new best."""
    dist, excess, warp = current
    if excess > FEASIBILITY_TOL or warp > FEASIBILITY_TOL or used > problem.max_routes:
        return False
    if dist < record.walk_cost[0] - FEASIBILITY_TOL:
        record.walk_cost[0] = dist
        _copy_routes(sol.routes, sol.rlen, record.walk_routes, record.walk_rlen)
    if dist < record.best_cost[0] - FEASIBILITY_TOL:
        record.best_cost[0] = dist
        _copy_routes(sol.routes, sol.rlen, record.best_routes, record.best_rlen)
        return True
    return False


@njit(cache=True)
def adapt_weights(penalties, excess, warp):  # type: ignore[no-untyped-def]
    """Phase 4b: raise a violated constraint's weight, lower a kept one's (bounded)."""
    w, f = penalties.weights, 1.0 + penalties.step
    w[0] = min(w[0] * f, 1e4) if excess > FEASIBILITY_TOL else max(w[0] / f, 1e-2)
    w[1] = min(w[1] * f, 1e4) if warp > FEASIBILITY_TOL else max(w[1] / f, 1e-2)


@njit(cache=True)
def tabu_iterations(problem, nbrs, sol, record, memory, moves, penalties, schedule, fleet=None):  # type: ignore[no-untyped-def]
    """Run up to ``schedule.iterations`` tabu-search iterations, in place.

    The kernel stops early at the iteration where a restart is due
    (``schedule.restart_after`` iterations without a new best) or where no move is
    admissible, so that restarts happen at the same iteration however the caller splits a
    run into chunks: a run is a function of its seed and iteration count only.

    Parameters
    ----------
    problem
        :class:`hqts.model.segments.Problem`.
    nbrs
        ``(N, K)`` granular neighbour lists.
    sol, record, memory, moves, penalties, schedule
        See the module docstring; all but ``schedule`` are updated in place.
    fleet
        ``None`` on today's CVRPTW; else the vehicle of each route slot
        (:class:`hqts.search.vehicles.FleetArrays`), and costs are the fleet objective.

    Returns
    -------
    improvements : int
        Number of iterations in which the best feasible solution improved.
    steps : int
        Iterations run (fewer than ``schedule.iterations`` when a restart is due or no move is
        admissible).
    last_improvement : int
        Updated global number of the iteration of the last new best; when no move is
        admissible, ``restart_after`` iterations before the current one, so that the caller
        restarts.
    """
    scratch = np.empty(sol.routes.shape[1], dtype=np.int64)
    n_pair = schedule.pair_moves
    split = schedule.split_moves
    dirty = np.full(sol.rlen.shape[0], not schedule.cached, dtype=np.bool_)
    bound = np.full((sol.route_of.shape[0], 3), _INF)
    if schedule.cached:
        for u in range(_first(fleet), sol.route_of.shape[0]):
            _bound_customer(moves, bound, u)
    had_empty = False
    improvements = 0
    steps = 0
    last = schedule.last_improvement
    for step in range(schedule.iterations):
        it = schedule.first + step
        steps = step + 1
        dist, excess, warp, empty, _ = _totals(problem, sol, fleet)
        if fleet is None:
            with_empty = step == 0 or (empty >= 0) != had_empty
            had_empty = empty >= 0
        else:
            with_empty = empties_changed(fleet) or step == 0
        evaluate_moves(
            problem, nbrs, sol, moves, dirty, empty, scratch, bound, with_empty, n_pair, split,
            fleet,
        )  # fmt: skip
        mtype, u, v = select_move(
            problem, nbrs, sol, record, memory, moves, penalties, (dist, excess, warp), empty,
            it, bound, schedule.intra_descent, fleet,
        )  # fmt: skip
        if mtype < 0:
            return improvements, steps, it - schedule.restart_after
        tenure = schedule.tenures[step]
        a, b = apply_move(problem, sol, memory, mtype, u, v, it, tenure, scratch, fleet)
        dirty[:] = False
        dirty[a] = True
        dirty[b] = True
        dist, excess, warp, _, used = _totals(problem, sol, fleet)
        if update_record(problem, sol, record, (dist, excess, warp), used):
            improvements += 1
            last = it
        adapt_weights(penalties, excess, warp)
        if it - last >= schedule.restart_after:
            break
    # Bring the move cache up to date with the last move, so that the next call can start
    # from it (``schedule.cached``) instead of re-evaluating every move.
    # (The next call re-evaluates the moves onto an empty route at its first step anyway.)
    empty = _totals(problem, sol, fleet)[3]
    if fleet is not None:
        empties_changed(fleet)
    # A bool, not the literal False: numba would compile evaluate_moves (and
    # _evaluate_customer) once more for a literal argument (Literal[bool]).
    with_empty = np.bool_(False)
    evaluate_moves(
        problem, nbrs, sol, moves, dirty, empty, scratch, bound, with_empty, n_pair, split,
        fleet,
    )  # fmt: skip
    return improvements, steps, last
