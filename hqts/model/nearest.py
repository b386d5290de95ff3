"""The ``k`` nearest (or most related) nodes of every node, without ``N x N`` temporaries.

Construction (sparse savings), the granular neighbour lists and the SISR adjacency lists
all need, for every node, its ``k`` nearest (or most related) others. A full ``argsort`` of
an ``N x N`` matrix costs ``O(N^2 log N)`` time and several ``N x N`` temporaries (about
200 MB each at 5,000 customers). The compiled scans here keep a sorted list of the ``k``
best seen so far (:func:`push_top`) and return exactly what the first ``k`` columns of a
stable ``argsort`` would: ties go to the lower index.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def push_top(best_v, best_i, m, k, val, idx):  # type: ignore[no-untyped-def]
    """Insert ``(val, idx)`` into the sorted top list of length ``m``; return the new length.

    Candidates arrive by increasing ``idx``, so a value equal to one already listed goes
    after it: the order of a stable sort.
    """
    if m == k and not val < best_v[k - 1]:
        return m
    p = m if m < k else k - 1
    while p > 0 and best_v[p - 1] > val:
        if p < k:
            best_v[p] = best_v[p - 1]
            best_i[p] = best_i[p - 1]
        p -= 1
    best_v[p] = val
    best_i[p] = idx
    return m + 1 if m < k else m


@njit(cache=True)
def _top_k(dist, k, lo, hi, first, by_saving):  # type: ignore[no-untyped-def]
    """Rows ``lo..hi-1`` of the ``k`` nodes ``j >= first``, ``j != i``, of smallest key:
    ``dist[i, j]``, or ``dist[i, j] - dist[0, j]`` with ``by_saving``. Ties to the lower ``j``."""
    out = np.zeros((hi - lo, k), dtype=np.int64)
    if k == 0:
        return out
    best_v = np.empty(k)
    best_i = np.empty(k, dtype=np.int64)
    for r in range(hi - lo):
        i = lo + r
        m = 0
        for j in range(first, dist.shape[1]):
            if j != i:
                key = dist[i, j] - dist[0, j] if by_saving else dist[i, j]
                m = push_top(best_v, best_i, m, k, key, j)
        out[r, :m] = best_i[:m]
    return out


@njit(cache=True)
def nearest_by_distance(dist, k, lo, hi, first):  # type: ignore[no-untyped-def]
    """Rows ``lo..hi-1`` of the ``k`` nodes ``j >= first``, ``j != i``, nearest to ``i``.

    By ``dist[i, j]``, ties to the lower ``j``: the first ``k`` columns of a stable argsort
    of the row with the excluded entries set to ``inf`` (``k`` at most the number of
    candidates).
    """
    return _top_k(dist, k, lo, hi, first, False)


@njit(cache=True)
def best_savings(dist, k, lo, hi):  # type: ignore[no-untyped-def]
    """Rows ``lo..hi-1`` of the ``k`` customers ``j != i`` of largest saving ``i -> j``.

    The saving ``d(i, 0) + d(0, j) - d(i, j)``; for a fixed ``i`` the largest are the
    smallest ``d(i, j) - d(0, j)``. Ties go to the lower ``j``.
    """
    return _top_k(dist, k, lo, hi, 1, True)


@njit(cache=True)
def savings_candidates(dist, k):  # type: ignore[no-untyped-def]
    """For every customer ``i`` (row ``i - 1``): its ``k`` nearest customers, then its ``k``
    customers of largest saving ``i -> j``, in one pass over the row.

    The same lists as :func:`nearest_by_distance` ``(dist, k, 1, n + 1, 1)`` and
    :func:`best_savings` ``(dist, k, 1, n + 1)`` side by side, shape ``(n, 2k)``.
    """
    n1 = dist.shape[0]
    out = np.zeros((n1 - 1, 2 * k), dtype=np.int64)
    if k == 0:
        return out
    near_v = np.empty(k)
    near_i = np.empty(k, dtype=np.int64)
    sav_v = np.empty(k)
    sav_i = np.empty(k, dtype=np.int64)
    for i in range(1, n1):
        m1 = 0
        m2 = 0
        for j in range(1, n1):
            if j != i:
                d = dist[i, j]
                m1 = push_top(near_v, near_i, m1, k, d, j)
                m2 = push_top(sav_v, sav_i, m2, k, d - dist[0, j], j)
        out[i - 1, :m1] = near_i[:m1]
        out[i - 1, k : k + m2] = sav_i[:m2]
    return out
