"""Stopping criteria: small stateful objects, built fresh for each run.

A criterion is called once per tabu iteration with the best feasible distance so far
(``inf`` when none) and answers whether to stop. ``start()`` is called when the run begins,
so that :class:`MaxRuntime` covers everything the run does (reading excluded only when the
caller starts it late: the CLI starts it before reading the instance).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable


@runtime_checkable
class StoppingCriterion(Protocol):
    """Decides when a search ends."""

    def start(self) -> None:
        """Reset the criterion at the beginning of a run."""

    def __call__(self, best_cost: float) -> bool:
        """Return True when the search must stop."""

    def remaining_s(self) -> float:
        """Seconds left before a wall-clock limit (``inf`` when there is none)."""

    def iterations_left(self) -> int | None:
        """How many more calls can answer False at most (``None``: no iteration bound).

        The search runs compiled chunks of iterations between calls and never runs a chunk
        longer than this, so that an iteration-bounded criterion stops the run at exactly
        the iteration where it says so. Criteria without this method are treated as
        having no iteration bound.
        """


@dataclass
class MaxRuntime:
    """Stop after ``seconds`` of wall-clock time since :meth:`start`.

    Parameters
    ----------
    seconds
        The time limit.
    started_at
        A ``time.perf_counter()`` value to count from, e.g. when the CLI started, so that
        reading the instance is covered too. ``None``: count from :meth:`start`.
    """

    seconds: float
    started_at: float | None = None

    def __post_init__(self) -> None:
        if not self.seconds >= 0:
            raise ValueError(f"time limit must be >= 0, got {self.seconds}")

    def start(self) -> None:
        if self.started_at is None:
            self.started_at = time.perf_counter()

    def elapsed_s(self) -> float:
        if self.started_at is None:
            return 0.0
        return time.perf_counter() - self.started_at

    def remaining_s(self) -> float:
        return max(0.0, self.seconds - self.elapsed_s())

    def iterations_left(self) -> int | None:
        return None

    def __call__(self, best_cost: float) -> bool:
        return self.elapsed_s() >= self.seconds


@dataclass
class MaxIterations:
    """Stop after ``iterations`` calls; runs repeat exactly for a seed."""

    iterations: int
    _count: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if self.iterations < 0:
            raise ValueError(f"iterations must be >= 0, got {self.iterations}")

    def start(self) -> None:
        self._count = 0

    def remaining_s(self) -> float:
        return math.inf

    def iterations_left(self) -> int | None:
        return max(0, self.iterations - self._count)

    def __call__(self, best_cost: float) -> bool:
        self._count += 1
        return self._count > self.iterations


@dataclass
class NoImprovement:
    """Stop after ``iterations`` consecutive calls without a better best cost."""

    iterations: int
    _best: float = field(default=math.inf, init=False)
    _since: int = field(default=0, init=False)

    def start(self) -> None:
        self._best = math.inf
        self._since = 0

    def remaining_s(self) -> float:
        return math.inf

    def iterations_left(self) -> int | None:
        # At least one: an improvement in the next chunk resets the count.
        return max(1, self.iterations - self._since + 1)

    def __call__(self, best_cost: float) -> bool:
        if best_cost < self._best - 1e-9:
            self._best = best_cost
            self._since = 0
        else:
            self._since += 1
        return self._since > self.iterations


@dataclass
class MultipleCriteria:
    """Stop as soon as any of the criteria says so."""

    criteria: Sequence[StoppingCriterion]

    def start(self) -> None:
        for c in self.criteria:
            c.start()

    def remaining_s(self) -> float:
        return min((c.remaining_s() for c in self.criteria), default=math.inf)

    def iterations_left(self) -> int | None:
        bounds = [b for c in self.criteria if (b := _iterations_left(c)) is not None]
        return min(bounds, default=None)

    def __call__(self, best_cost: float) -> bool:
        # Evaluate all, so that stateful counters stay in step.
        answers = [c(best_cost) for c in self.criteria]
        return any(answers)


def _iterations_left(criterion: object) -> int | None:
    method = getattr(criterion, "iterations_left", None)
    return None if method is None else method()


def iteration_budget(criterion: object, unbounded: int) -> int:
    """Iterations the search may run before it next asks ``criterion``.

    ``criterion.iterations_left()``, or ``unbounded`` when it has no iteration bound.
    """
    left = _iterations_left(criterion)
    return unbounded if left is None else min(left, unbounded)
