"""What the pipeline needs of an assignment-phase search engine.

:func:`hqts.pipeline.solver.solve` and its routing phase talk to the search only through this
protocol; the arrays inside an engine are its own. :class:`hqts.search.tabu.TabuEngine`
(one tabu trajectory) and :class:`hqts.search.multistart.MultiStart` (several, in turns)
implement it.
"""

from __future__ import annotations

from typing import Protocol


class SearchEngine(Protocol):
    """An assignment-phase search that keeps a best feasible solution in route slots."""

    #: Iterations run so far.
    iteration: int

    @property
    def best_distance(self) -> float:
        """Distance of the best feasible solution (``inf`` while there is none)."""
        ...

    @property
    def best_routes(self) -> list[tuple[int, ...]]:
        """The best feasible solution's non-empty routes."""
        ...

    @property
    def trajectories(self) -> int:
        """How many search trajectories were started."""
        ...

    @property
    def swap_star_moves(self) -> int:
        """Exchanges applied by SWAP* descents so far, over all trajectories."""
        ...

    @property
    def crossovers(self) -> int:
        """Trajectories started from a crossover of two best solutions."""
        ...

    def best_slots(self) -> list[tuple[int, tuple[int, ...]]]:
        """``(slot, customers)`` of every non-empty route of the best solution."""
        ...

    def replace_best_route(self, slot: int, customers: tuple[int, ...]) -> None:
        """Put another order of slot ``slot``'s customers into the best solution."""
        ...

    def current_routes(self) -> list[tuple[int, ...]]:
        """The routes of the solution the search is at (possibly infeasible)."""
        ...

    def run(self, iterations: int) -> int:
        """Run ``iterations`` iterations; return how many of them (or turns) improved the best."""
        ...
