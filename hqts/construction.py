"""Initial solution: Clarke–Wright savings that respects capacity and time windows.

The paper starts HQTS from a Clarke–Wright savings solution (§IV; Clarke & Wright 1964).
Here the parallel savings algorithm merges two routes end-to-start only when the merged
route keeps every time window and the capacity, checked in constant time with the segment
algebra of :mod:`hqts.search.segments`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hqts.instance import Instance
from hqts.search.segments import merge
from hqts.solution import Routes


@njit(cache=True)
def _savings_kernel(dist, ready, due, service, demand, cap, order_i, order_j):
    n1 = dist.shape[0]
    rid = np.arange(n1)
    first = np.arange(n1)
    last = np.arange(n1)
    succ = np.zeros(n1, dtype=np.int64)
    seg = np.zeros((n1, 6))
    for c in range(1, n1):
        seg[c, 0] = service[c]
        seg[c, 2] = ready[c]
        seg[c, 3] = due[c]
        seg[c, 5] = demand[c]
    dep = (service[0], 0.0, ready[0], due[0], 0.0, demand[0])
    for k in range(order_i.shape[0]):
        for flip in range(2):
            if flip == 0:
                i = order_i[k]
                j = order_j[k]
            else:
                i = order_j[k]
                j = order_i[k]
            ri = rid[i]
            rj = rid[j]
            if ri == rj or last[ri] != i or first[rj] != j:
                continue
            if seg[ri, 5] + seg[rj, 5] > cap + 1e-9:
                continue
            s = merge(
                seg[ri, 0],
                seg[ri, 1],
                seg[ri, 2],
                seg[ri, 3],
                seg[ri, 4],
                seg[ri, 5],
                seg[rj, 0],
                seg[rj, 1],
                seg[rj, 2],
                seg[rj, 3],
                seg[rj, 4],
                seg[rj, 5],
                dist[i, j],
            )
            full = merge(
                dep[0],
                dep[1],
                dep[2],
                dep[3],
                dep[4],
                dep[5],
                s[0],
                s[1],
                s[2],
                s[3],
                s[4],
                s[5],
                dist[0, first[ri]],
            )
            full = merge(
                full[0],
                full[1],
                full[2],
                full[3],
                full[4],
                full[5],
                dep[0],
                dep[1],
                dep[2],
                dep[3],
                dep[4],
                dep[5],
                dist[last[rj], 0],
            )
            if full[1] > 1e-7:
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
            for f in range(6):
                seg[ri, f] = s[f]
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
        d,
        instance.ready,
        instance.due,
        instance.service,
        instance.demand,
        instance.capacity,
        iu[order].astype(np.int64),
        ju[order].astype(np.int64),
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
