"""The compiled kernel of :func:`hqts.model.instance.distance_matrix` (conventions there)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def fill_distances(x, y, mode, out):  # type: ignore[no-untyped-def]
    """``out[i, j]``, in one pass without temporaries; ``mode``: the index in
    :data:`hqts.model.instance.ROUNDINGS`.

    numpy took ten passes over ``N x N`` blocks. Each value is computed once for both
    ``(i, j)`` and ``(j, i)``, in square tiles so that the transposed writes stay in cache.
    The operations are numpy's, in its order (``np.sqrt(dx * dx + dy * dy)``; ``x[j] -
    x[i]`` is exactly ``-(x[i] - x[j])``), so the values are identical to the bit
    (tests/model/test_nearest.py compares them).
    """
    n = x.shape[0]
    tile = 64
    for i0 in range(0, n, tile):
        i1 = min(n, i0 + tile)
        for j0 in range(i0, n, tile):
            j1 = min(n, j0 + tile)
            for i in range(i0, i1):
                xi = x[i]
                yi = y[i]
                for j in range(max(j0, i), j1):
                    dx = xi - x[j]
                    dy = yi - y[j]
                    d = np.sqrt(dx * dx + dy * dy)
                    if mode == 0:
                        # The tiny epsilon keeps values such as 12.3 (stored as
                        # 12.29999...) from truncating one tenth too low; with integer
                        # coordinates an exact tenth only occurs for integers.
                        d = np.floor(d * 10.0 + 1e-7) / 10.0
                    elif mode == 2:
                        d = np.floor(d + 0.5)
                    out[i, j] = d
                    out[j, i] = d
