"""The route cache: best known order for each set of customers (paper §IV)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class CachedRoute:
    """A cached route: its order, distance, and whether it keeps every time window."""

    route: tuple[int, ...]
    distance: float
    feasible: bool


class RouteCache:
    """Routes keyed by the (unordered) set of their customers.

    Only improvements are stored: a feasible route replaces an infeasible one, and among
    routes of the same feasibility the shorter one wins.
    """

    def __init__(self) -> None:
        self._store: dict[frozenset[int], CachedRoute] = {}
        self.hits = 0
        self.misses = 0

    @staticmethod
    def key(customers: Iterable[int]) -> frozenset[int]:
        return frozenset(int(c) for c in customers)

    def get(self, customers: Iterable[int]) -> CachedRoute | None:
        """Look up a set of customers, counting hits and misses."""
        hit = self._store.get(self.key(customers))
        if hit is None:
            self.misses += 1
        else:
            self.hits += 1
        return hit

    def put(self, route: Iterable[int], distance: float, feasible: bool) -> CachedRoute:
        """Store a route if it beats what is cached for its set; return what is cached."""
        r = tuple(int(c) for c in route)
        k = self.key(r)
        new = CachedRoute(r, float(distance), bool(feasible))
        old = self._store.get(k)
        if old is None or (new.feasible, -new.distance) > (old.feasible, -old.distance):
            self._store[k] = new
            return new
        return old

    def __len__(self) -> int:
        return len(self._store)

    def __contains__(self, customers: object) -> bool:
        if not isinstance(customers, Iterable):
            return False
        return self.key(customers) in self._store
