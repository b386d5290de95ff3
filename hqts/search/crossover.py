"""Selective route exchange between two solutions, to start a new trajectory near both.

:class:`hqts.search.multistart.MultiStart` replaces a stalled challenger trajectory by a
fresh one. From the construction, a fresh trajectory spends its first thousands of
iterations getting back to solutions the search already knows. This module gives it a
start that inherits from the two best solutions found so far instead: the selective route
exchange crossover (SREX) of Nagata and Kobayashi (2010), as PyVRP and HGS-CVRP use it.

A group of neighbouring routes of parent ``A`` is replaced by the routes of parent ``B``
that share most customers with it. Customers then on two routes are dropped from one of
them (which one gives the two offspring), and customers on none are put back by cheapest
insertion with windows and capacity relaxed; the tabu search repairs what that breaks.
The better of the two offspring, by distance plus time warp plus capacity excess, is
returned.

Routes are grouped by distances between their customers, not by the polar angle of their
centres as in the original, so that instances given by a matrix, without coordinates, are
handled alike.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hqts.model.instance import Instance
from hqts.search.construction import cheapest_insertion, relaxed_cost

Routes = list[tuple[int, ...]]


def srex(
    instance: Instance,
    parent_a: Sequence[Sequence[int]],
    parent_b: Sequence[Sequence[int]],
    rng: np.random.Generator,
) -> Routes:
    """One SREX offspring of two solutions of the same instance.

    Parameters
    ----------
    instance
        Problem data.
    parent_a, parent_b
        The parents' routes, each customer exactly once in each (empty routes are ignored).
    rng
        Draws the number of exchanged routes and the first of them.

    Returns
    -------
    list of tuple of int
        The offspring's non-empty routes; each customer exactly once, at most as many
        routes as ``parent_a`` has. It may break windows or the capacity.
    """
    a = [list(r) for r in parent_a if r]
    b = [list(r) for r in parent_b if r]
    if len(a) < 2 or len(b) < 2:
        return [tuple(r) for r in a]
    k = int(rng.integers(1, max(1, min(len(a), len(b)) // 2) + 1))
    chosen_a = _route_group(instance, a, int(rng.integers(len(a))), k)
    set_a = {c for i in chosen_a for c in a[i]}
    chosen_b = _most_overlapping(b, set_a, k)
    set_b = {c for i in chosen_b for c in b[i]}
    only_b = set_b - set_a  # also on one of A's kept routes
    only_a = [c for i in chosen_a for c in a[i] if c not in set_b]  # on no route after the exchange
    group = set(chosen_a)
    kept = [a[i] for i in range(len(a)) if i not in group]
    moved = [b[i] for i in chosen_b]
    # Offspring 1 keeps B's routes whole; offspring 2 keeps A's remaining routes whole.
    first = [[c for c in r if c not in only_b] for r in kept] + [list(r) for r in moved]
    second = [list(r) for r in kept] + [[c for c in r if c not in only_b] for r in moved]
    best: Routes = []
    best_cost = np.inf
    for child in ([r for r in first if r], [r for r in second if r]):
        cheapest_insertion(instance, child, only_a)
        cost = sum(relaxed_cost(instance, r) for r in child)
        if cost < best_cost:
            best, best_cost = [tuple(r) for r in child], cost
    return best


def _route_group(instance: Instance, routes: list[list[int]], seed: int, k: int) -> list[int]:
    """Route ``seed`` and the ``k - 1`` routes closest to it (least distance between customers)."""
    d = instance.distance
    own = np.asarray(routes[seed])
    gaps = []
    for i, r in enumerate(routes):
        if i != seed:
            other = np.asarray(r)
            gap = min(d[np.ix_(own, other)].min(), d[np.ix_(other, own)].min())
            gaps.append((float(gap), i))
    gaps.sort()
    return [seed] + [i for _, i in gaps[: k - 1]]


def _most_overlapping(routes: list[list[int]], customers: set[int], k: int) -> list[int]:
    """The ``k`` routes holding most of ``customers`` (ties: the earlier route)."""
    shared = [(-sum(c in customers for c in r), i) for i, r in enumerate(routes)]
    shared.sort()
    return [i for _, i in shared[:k]]
