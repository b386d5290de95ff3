"""Ruin-and-recreate perturbation of the tabu search's restarts.

A restart that goes back to the best solution unchanged tends to replay the same
trajectory. Before the search resumes, the restart therefore removes a few strings of
customers that lie close together (the "slack induction by string removals" ruin of
Christiaens & Vanden Berghe, 2020) and reinserts them one by one at their cheapest position
(with a small chance of skipping a position, their "blinks"). The tabu search then repairs
and improves the result. This is the iterated form of the paper's assignment phase; it
keeps the tabu memories and the routing phase as they are.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hqts.instance import Instance
from hqts.search.kernels import update_route
from hqts.search.state import SearchState
from hqts.segments import TW, C, Q, cat, load, node_segment, problem_of
from hqts.tolerances import FEASIBILITY_TOL

_BLINK = 0.01
# An insertion that breaks a window or the capacity costs _INFEASIBLE plus this much per
# unit of violation, so that a feasible position always wins when there is one.
_PENALTY = 100.0
_INFEASIBLE = 1e9


@njit(cache=True)
def _position_cost(problem, sol, r, p, c, old):  # type: ignore[no-untyped-def]
    """Penalized cost of putting ``c`` between positions ``p`` and ``p+1`` of route ``r``."""
    a = sol.routes[r, p]
    b = sol.routes[r, p + 1]
    s = cat(cat(load(sol.fw, r, p), node_segment(problem, c), problem.dist[a, c]),
            load(sol.bw, r, p + 1), problem.dist[c, b])  # fmt: skip
    cap = problem.capacity
    pen = s[C] - old[C]
    viol = s[TW] + max(0.0, s[Q] - cap) - (old[TW] + max(0.0, old[Q] - cap))
    if viol > FEASIBILITY_TOL:  # lexicographic: any feasible position comes first
        pen += _INFEASIBLE + _PENALTY * viol
    return pen


@njit(cache=True)
def _insert_all(problem, sol, order, blinks, blink):  # type: ignore[no-untyped-def]
    """Insert the customers of ``order`` one by one at their cheapest penalized position."""
    routes, rlen = sol.routes, sol.rlen
    R = routes.shape[0]
    draw = 0
    for c in order:
        used = 0
        empty = -1
        for r in range(R):
            if rlen[r] > 0:
                used += 1
            elif empty < 0:
                empty = r
        best = 1e300
        br = -1
        bp = -1
        for r in range(R):
            m = rlen[r]
            if m == 0 and (r != empty or used >= problem.max_routes):
                continue
            old = load(sol.fw, r, m + 1)
            for p in range(m + 1):
                if blinks[draw % blinks.shape[0]] < blink:
                    draw += 1
                    continue
                draw += 1
                pen = _position_cost(problem, sol, r, p, c, old)
                if pen < best:
                    best = pen
                    br = r
                    bp = p
        if br < 0:  # every position blinked: take the first route's front
            for r in range(R):
                if rlen[r] > 0 or r == empty:
                    br = r
                    bp = 0
                    break
        m = rlen[br]
        for p in range(m + 1, bp, -1):
            routes[br, p + 1] = routes[br, p]
        routes[br, bp + 1] = c
        rlen[br] = m + 1
        routes[br, m + 2] = 0
        update_route(problem, sol, br)


def string_removal(
    state: SearchState,
    instance: Instance,
    rng: np.random.Generator,
    close: NDArray[np.int64],
    mean_removed: float,
    max_string: int = 10,
) -> list[int]:
    """Remove strings of consecutive customers near a random seed customer (SISR ruin).

    Parameters
    ----------
    close
        ``(N, N-2)``: the other customers of each node by increasing distance.
    mean_removed
        The average number of customers removed (``c-bar`` of Christiaens & Vanden Berghe).

    Returns
    -------
    list of int
        The removed customers; the state no longer holds them.
    """
    used = [r for r in range(len(state.rlen)) if state.rlen[r] > 0]
    if not used:
        return []
    avg_len = sum(int(state.rlen[r]) for r in used) / len(used)
    ls_max = min(float(max_string), avg_len)
    ks_max = 4.0 * mean_removed / (1.0 + ls_max) - 1.0
    n_strings = int(rng.uniform(1.0, ks_max + 1.0))
    seed = int(rng.integers(1, instance.num_nodes))
    removed: list[int] = []
    ruined: set[int] = set()
    for c in (seed, *close[seed]):
        if len(ruined) >= n_strings:
            break
        c = int(c)
        if c == 0:  # the depot: closest_customers pads short lists with it
            continue
        r = int(state.route_of[c])
        if r < 0 or r in ruined or state.rlen[r] == 0:
            continue
        length = int(state.rlen[r])
        size = int(rng.uniform(1.0, min(length, ls_max) + 1.0))
        size = max(1, min(size, length))
        pos = int(state.pos_of[c]) - 1
        # A string of `size` consecutive customers that contains c, placed at random.
        start = int(rng.integers(max(0, pos - size + 1), min(pos, length - size) + 1))
        seq = [int(x) for x in state.routes[r, 1 : length + 1]]
        removed.extend(seq[start : start + size])
        state.set_route(instance, r, seq[:start] + seq[start + size :])
        ruined.add(r)
    return removed


def recreate(
    state: SearchState,
    instance: Instance,
    rng: np.random.Generator,
    customers: list[int],
    blink: float = _BLINK,
) -> None:
    """Reinsert ``customers`` greedily, in one of SISR's orders, with blinks.

    Each customer goes to the position of least distance increase among those that keep
    windows and capacity, or, when there is none, of least window and capacity violation
    (an empty route slot counts while the fleet allows one more route). Each position is
    skipped with probability ``blink``.
    """
    if not customers:
        return
    arr = np.array(customers, dtype=np.int64)
    kind = rng.choice(4, p=[0.4, 0.4, 0.1, 0.1])
    if kind == 0:
        arr = rng.permutation(arr)
    elif kind == 1:
        arr = arr[np.argsort(-instance.demand[arr], kind="stable")]
    elif kind == 2:
        arr = arr[np.argsort(-instance.distance[0, arr], kind="stable")]
    else:
        arr = arr[np.argsort(instance.distance[0, arr], kind="stable")]
    blinks = rng.random(len(arr) * (instance.num_nodes + len(state.rlen)) + 1)
    _insert_all(problem_of(instance), state.arrays(), arr, blinks, blink)


def closest_customers(instance: Instance) -> NDArray[np.int64]:
    """Every node's customers by increasing distance (the SISR adjacency lists)."""
    d = instance.distance.copy()
    d[:, 0] = math.inf
    np.fill_diagonal(d, math.inf)
    k = max(1, instance.num_nodes - 2)
    return np.argsort(d, axis=1, kind="stable")[:, :k].astype(np.int64)
