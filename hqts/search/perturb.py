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
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.model.instance import Instance
from hqts.model.nearest import nearest_by_distance
from hqts.model.segments import TW, C, Q, arc, cat, load, node_segment, problem_of
from hqts.search.kernels import insert_customer
from hqts.search.state import SearchState

_BLINK = 0.01
# An insertion that breaks a window or the capacity costs _INFEASIBLE plus this much per
# unit of violation, so that a feasible position always wins when there is one.
_PENALTY = 100.0
_INFEASIBLE = 1e9


@dataclass
class AdaptiveChoice:
    """Whether a restart dissolves a route or ruins and recreates: dissolve while it pays.

    Each restart applies one of the two. When the next restart comes, a dissolution is
    credited with whether the best solution improved in between, in a smoothed success
    rate; the next restart dissolves with that rate as its probability, kept within
    ``[floor, cap]``, and ruins and recreates otherwise.

    Why: dissolving routes is what brings a wide-window instance from the construction's
    route count down to the best-known one, and there it pays at almost every try. Once
    the count is right, a dissolution seldom pays, but when a repaired solution with one
    route fewer happens to be shorter than the best it becomes the best, and the search
    goes on in a basin it explores less well: at a fixed dissolution every second restart,
    gh400 R2 and RC2 ended below the best-known route count and further from its
    distance, while the clustered C2 needs the dissolutions to lose the construction's
    surplus routes (``benchmarks/results/adaptive-dissolve/``).

    Attributes
    ----------
    success
        Smoothed success rate of dissolutions.
    rate
        Smoothing factor (weight of the newest outcome).
    floor, cap
        Least and largest probability of a dissolution.
    last
        What the last restart did (:attr:`DISSOLVE`, :attr:`RUIN`; -1 before the first).
    """

    success: float = 0.5
    rate: float = 0.2
    floor: float = 0.05
    cap: float = 0.5
    last: int = -1

    DISSOLVE = 0
    RUIN = 1

    def credit(self, improved: bool) -> None:
        """Credit the last restart's dissolution, if it was one, with its interval's outcome."""
        if self.last == self.DISSOLVE:
            self.success = (1 - self.rate) * self.success + self.rate * float(improved)

    def choose(self, rng: np.random.Generator) -> int:
        """Draw the next perturbation (:attr:`DISSOLVE` or :attr:`RUIN`) and remember it."""
        p = min(max(self.success, self.floor), self.cap)
        self.last = self.DISSOLVE if rng.random() < p else self.RUIN
        return self.last


@njit(cache=True)
def _position_cost(problem, sol, r, p, c, old):  # type: ignore[no-untyped-def]
    """Penalized cost of putting ``c`` between positions ``p`` and ``p+1`` of route ``r``."""
    a = sol.routes[r, p]
    b = sol.routes[r, p + 1]
    s = cat(cat(load(sol.fw, r, p), node_segment(problem, c), arc(problem, a, c)),
            load(sol.bw, r, p + 1), arc(problem, c, b))  # fmt: skip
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
    room = routes.shape[1] - 2  # customers a route slot holds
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
            if m >= room:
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
                if (rlen[r] > 0 or r == empty) and rlen[r] < room:
                    br = r
                    bp = 0
                    break
        insert_customer(problem, sol, br, bp, c)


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
        ``(N, k)``: the nearest customers of each node (:func:`closest_customers`); when a
        ruin needs more than ``k``, the seed's full list is computed.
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
    for c in _adjacency(instance, close, seed):
        if len(ruined) >= n_strings:
            break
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


def _adjacency(instance: Instance, close: NDArray[np.int64], seed: int) -> Iterator[int]:
    """``seed``, then its customers by increasing distance: ``close[seed]``, then the rest."""
    yield seed
    yield from (int(c) for c in close[seed])
    k = close.shape[1]
    if k < instance.num_nodes - 2:
        yield from (int(c) for c in closest_row(instance, seed)[k:])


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
        arr = arr[np.argsort(-instance.cost[0, arr], kind="stable")]
    else:
        arr = arr[np.argsort(instance.cost[0, arr], kind="stable")]
    blinks = rng.random(len(arr) * (instance.num_nodes + len(state.rlen)) + 1)
    _insert_all(problem_of(instance), state.arrays(), arr, blinks, blink)


#: Length of the stored SISR adjacency lists; a ruin that needs more of a seed's list
#: computes that row in full (:func:`closest_row`), so the ruin is the same either way.
CLOSE_NEIGHBOURS = 64


def _close_rows(instance: Instance, lo: int, hi: int) -> NDArray[np.float64]:
    d = np.array(instance.cost[lo:hi], dtype=np.float64)
    d[:, 0] = math.inf
    d[np.arange(hi - lo), np.arange(lo, hi)] = math.inf
    return d


def closest_row(instance: Instance, node: int) -> NDArray[np.int64]:
    """All of ``node``'s customers by increasing distance (ties: lower node first).

    The full row of which :func:`closest_customers` keeps the first columns; ``N - 2``
    entries (a lone customer's list is the depot, which :func:`string_removal` skips).
    """
    k = max(1, instance.num_nodes - 2)
    row = _close_rows(instance, node, node + 1)[0]
    return np.argsort(row, kind="stable")[:k].astype(np.int64)


def closest_customers(instance: Instance, k: int = CLOSE_NEIGHBOURS) -> NDArray[np.int64]:
    """Every node's ``k`` nearest customers by increasing distance (SISR adjacency lists).

    Shape ``(N, min(k, N - 2))`` (at least one column); row ``i`` is the start of
    :func:`closest_row` of ``i``. Compiled, without ``N x N`` temporaries or a sort.
    """
    n1 = instance.num_nodes
    k = max(1, min(k, n1 - 2))
    # Customers only (from node 1), never the node itself; a lone customer's list is the
    # depot (zero padding), as in closest_row.
    return nearest_by_distance(instance.cost, k, 0, n1, 1)  # type: ignore[no-any-return]
