"""Route elimination: empty whole routes by feasible reinsertion of their customers.

The Clarke–Wright start leaves far more routes than good solutions have on long-route
instances (91 routes on Gehring–Homberger R2_6_1, whose best known solution has 27), and
the penalized tabu search seldom empties a route by itself, since that takes several
worsening moves in a row. Route dissolution at restarts (:meth:`TabuEngine.restart
<hqts.search.tabu.TabuEngine.restart>`) removes one route per restart, and restarts were
``max(300, 5 n)`` iterations apart: far too few at 600 customers and more.

This module implements the route-removal step of Nagata and Bräysy's route minimization
heuristic in its simplest, ejection-free form (as in the first stage of their
``DeleteRoute`` procedure and of Bent and Van Hentenryck's route elimination): take a
route out, and put each of its customers back at the position of least added distance
among those that keep every time window and the capacity (in the search, only in the
routes of its granular neighbours, as every move of the tabu search is). When every
customer finds such a position the route is gone; otherwise, or when the total distance
grew by more than a tolerance, the solution is restored. The objective stays distance
only: a removal is kept only when it does not lengthen the solution by more than
``tolerance`` (a fraction), so on tight-window families, where fewer routes are longer, it
changes little.

References
----------
Nagata, Y., & Bräysy, O. (2009). A powerful route minimization heuristic for the vehicle
routing problem with time windows. *Operations Research Letters*, 37(5), 333–338.

Bent, R., & Van Hentenryck, P. (2004). A two-stage hybrid local search for the vehicle
routing problem with time windows. *Transportation Science*, 38(4), 515–530.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.instance import Instance
from hqts.model.segments import TW, C, Problem, Q, arc, cat, load, node_segment, problem_of
from hqts.search.kernels import Solution, insert_customer, update_route
from hqts.search.state import SearchState


@njit(cache=True)
def _violation(problem, s):  # type: ignore[no-untyped-def]
    return s[TW] + max(0.0, s[Q] - problem.capacity)


@njit(cache=True)
def _candidate_routes(sol, c, skip, nbrs, out):  # type: ignore[no-untyped-def]
    """Write the routes ``c`` may go into to ``out``; return how many.

    With neighbour lists (``nbrs.shape[1] > 0``): the distinct routes, other than ``skip``,
    of ``c``'s granular neighbours, so that a pass of route elimination costs
    ``O(n k L)`` rather than ``O(n^2)``; without: every non-empty route but ``skip``.
    """
    n = 0
    if nbrs.shape[1] == 0:
        for r in range(sol.rlen.shape[0]):
            if sol.rlen[r] > 0 and r != skip:
                out[n] = r
                n += 1
        return n
    for kk in range(nbrs.shape[1]):
        r = sol.route_of[nbrs[c, kk]]
        if r < 0 or r == skip or sol.rlen[r] == 0:
            continue
        seen = False
        for q in range(n):
            if out[q] == r:
                seen = True
                break
        if not seen:
            out[n] = r
            n += 1
    return n


@njit(cache=True)
def _best_feasible_position(problem, sol, c, skip, nbrs, cand):  # type: ignore[no-untyped-def]
    """``(added distance, route, position)`` of ``c``'s cheapest feasible insertion.

    Only the routes of :func:`_candidate_routes` are considered (``cand`` is its scratch
    array), and a position is feasible when it does not add time warp or capacity excess
    to its route. Route ``-1`` when there is none.
    """
    routes, rlen, fw, bw, cost = sol.routes, sol.rlen, sol.fw, sol.bw, problem.cost
    nc = node_segment(problem, c)
    best = 1e300
    br = -1
    bp = -1
    for t in range(_candidate_routes(sol, c, skip, nbrs, cand)):
        r = cand[t]
        m = rlen[r]
        old = load(fw, r, m + 1)
        if problem.demand[c] > 0.0 and old[Q] + problem.demand[c] > problem.capacity:
            continue  # every position of r would add capacity excess
        v_old = _violation(problem, old)
        for p in range(m + 1):
            a = routes[r, p]
            b = routes[r, p + 1]
            added = cost[a, c] + cost[c, b] - cost[a, b]
            if added >= best:
                continue
            s = cat(
                cat(load(fw, r, p), nc, arc(problem, a, c)), load(bw, r, p + 1), arc(problem, c, b)
            )
            if _violation(problem, s) - v_old > FEASIBILITY_TOL:
                continue
            best = added
            br = r
            bp = p
    return best, br, bp


@njit(cache=True)
def _remove_customers(problem, sol, r, marked):  # type: ignore[no-untyped-def]
    """Drop the customers with ``marked[c]`` from route ``r``."""
    routes, rlen = sol.routes, sol.rlen
    m = rlen[r]
    k = 1
    for q in range(1, m + 1):
        c = routes[r, q]
        if not marked[c]:
            routes[r, k] = c
            k += 1
    for q in range(k, m + 2):
        routes[r, q] = 0
    rlen[r] = k - 1
    update_route(problem, sol, r)


@njit(cache=True)
def remove_route(problem, sol, victim, tolerance, nbrs):  # type: ignore[no-untyped-def]
    """Try to empty route ``victim`` by feasible cheapest reinsertion of its customers.

    Parameters
    ----------
    problem, sol
        The instance's arrays and the solution (:mod:`hqts.search.kernels`), changed in
        place on success and left as they were on failure.
    victim
        The route slot to empty.
    tolerance
        Largest accepted growth of the total distance, as a fraction of it.
    nbrs
        Granular neighbour lists, shape ``(N, k)``: a customer goes back only into routes
        of its neighbours; ``k == 0``: into any route.

    Returns
    -------
    bool
        Whether the route was removed.
    """
    m = sol.rlen[victim]
    if m == 0:
        return False
    customers = sol.routes[victim, 1 : m + 1].copy()
    before = 0.0
    for r in range(sol.rlen.shape[0]):
        before += load(sol.fw, r, sol.rlen[r] + 1)[C]
    removed_len = load(sol.fw, victim, m + 1)[C]
    # Customers with the narrowest windows first: they have the fewest feasible positions.
    width = np.empty(m)
    for k in range(m):
        c = customers[k]
        width[k] = problem.due[c] - problem.ready[c]
    order = np.argsort(width, kind="mergesort")
    into = np.full(m, -1, dtype=np.int64)
    cand = np.empty(sol.rlen.shape[0], dtype=np.int64)
    added = 0.0
    ok = True
    for k in range(m):
        c = customers[order[k]]
        cost, r, p = _best_feasible_position(problem, sol, c, victim, nbrs, cand)
        if r < 0:
            ok = False
            break
        insert_customer(problem, sol, r, p, c)
        into[k] = r
        added += cost
    if ok and added - removed_len <= tolerance * before + FEASIBILITY_TOL:
        sol.rlen[victim] = 0
        for q in range(m + 2):
            sol.routes[victim, q] = 0
        update_route(problem, sol, victim)
        return True
    # Undo: take the inserted customers out again (the victim route was never touched).
    marked = np.zeros(problem.cost.shape[0], dtype=np.bool_)
    for k in range(m):
        marked[customers[k]] = True
    for k in range(m):
        r = into[k]
        if r >= 0:
            into[k] = -1
            for kk in range(k + 1, m):
                if into[kk] == r:
                    into[kk] = -1
            _remove_customers(problem, sol, r, marked)
    update_route(problem, sol, victim)
    return False


@njit(cache=True)
def _eliminate(problem: Problem, sol: Solution, priority, tolerance, max_passes, nbrs):  # type: ignore[no-untyped-def]
    """Passes over the routes (by increasing ``priority``) until none can be removed."""
    removed = 0
    for _ in range(max_passes):
        order = np.argsort(priority, kind="mergesort")
        progress = False
        for k in range(order.shape[0]):
            r = order[k]
            if sol.rlen[r] == 0:
                continue
            used = 0
            for q in range(sol.rlen.shape[0]):
                if sol.rlen[q] > 0:
                    used += 1
            if used < 2:
                return removed
            if remove_route(problem, sol, r, tolerance, nbrs):
                removed += 1
                progress = True
        if not progress:
            break
        for r in range(sol.rlen.shape[0]):
            priority[r] = sol.rlen[r] + (priority[r] - np.floor(priority[r]))
    return removed


@dataclass(frozen=True)
class RouteElimination:
    """Empty routes by feasible reinsertion (Nagata & Bräysy 2009, route-removal step).

    Parameters
    ----------
    tolerance
        A removal is kept when the total distance grows by at most this fraction.
    max_passes
        Passes over all routes (shortest first) at most; a pass that removes nothing ends
        the elimination.

    References
    ----------
    Nagata, Y., & Bräysy, O. (2009). A powerful route minimization heuristic for the
    vehicle routing problem with time windows. *Operations Research Letters*, 37(5),
    333–338.
    """

    tolerance: float = 0.0
    max_passes: int = 50

    def __call__(
        self,
        state: SearchState,
        instance: Instance,
        rng: np.random.Generator,
        neighbours: NDArray[np.int64] | None = None,
    ) -> int:
        """Remove as many routes of ``state`` as possible, in place; return how many.

        Routes are tried shortest first, ties broken at random (from ``rng``), so that two
        trajectories from the same start may empty different routes. With ``neighbours``
        (the search's granular lists, :func:`hqts.search.state.granular_neighbours`), a
        customer goes back only into routes that hold one of its neighbours: a pass then
        costs ``O(n k L)`` (``L`` the route length) instead of ``O(n^2)``. ``None``: into
        any route.
        """
        slots = len(state.rlen)
        priority = state.rlen.astype(np.float64) + rng.random(slots) * 0.5
        nbrs = np.zeros((instance.num_nodes, 0), np.int64) if neighbours is None else neighbours
        return int(
            _eliminate(problem_of(instance), state.arrays(), priority, self.tolerance,
                       self.max_passes, nbrs)
        )  # fmt: skip
