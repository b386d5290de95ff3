"""A solution as plain data: routes of customer numbers ``1..n`` (the depot, 0, not written)."""

from __future__ import annotations

from collections.abc import Sequence

Routes = tuple[tuple[int, ...], ...]


def normalize_routes(routes: Sequence[Sequence[int]]) -> Routes:
    """Drop empty routes and make everything hashable ints."""
    return tuple(tuple(int(c) for c in r) for r in routes if len(r))
