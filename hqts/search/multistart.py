"""Independent tabu-search trajectories, started when the search stalls.

One tabu trajectory with restarts from its best solution (:class:`TabuEngine`) explores one
basin well but seldom leaves it: on some instances (RC206 is the clearest) the distance a
run ends with depends mostly on the basin its first few thousand iterations fell into, and
more time does not help. This module runs a second trajectory from the same start, with its
own random stream, once the best solution has not improved for a while, and shares the
iterations between the two in turn:

- the trajectory holding the best solution (the *incumbent*) runs on as before;
- a *challenger* that has not improved its own best for as long is replaced by a fresh one;
- when a challenger finds a shorter solution than the incumbent's, it becomes the
  incumbent: the routing phase then works on its routes, and the old incumbent is the
  challenger.

A replaced challenger starts from the construction only while there is nothing better to
start from: with ``TabuParams(crossover=True)`` (the default) it starts from an SREX
offspring (:mod:`hqts.search.crossover`) of the incumbent's best solution and the stalled
challenger's, so that its iterations go to the region between two good solutions rather
than to climbing back from the construction.

This is our addition to the paper's assignment phase (§IV), which has a single tabu
search; each trajectory is that tabu search unchanged. A run that never stalls, such as a
large instance under a short time limit, runs the incumbent alone and is the same as a
single trajectory.
"""

from __future__ import annotations

import math

import numpy as np

from hqts.model.instance import Instance
from hqts.search.crossover import srex
from hqts.search.state import SearchState
from hqts.search.tabu import TabuEngine, TabuParams


class MultiStart:
    """Tabu trajectories sharing one iteration budget, in fixed turns.

    It implements :class:`hqts.search.protocol.SearchEngine` on the incumbent, so that the
    routing phase, the repair and the cache work on the incumbent's best solution as they
    would on a single engine's.

    Parameters
    ----------
    instance, initial, params, rng, slots
        As for :class:`TabuEngine`. The first trajectory draws from ``rng`` itself (with
        ``params.trajectories == 1`` the search is exactly a single :class:`TabuEngine`);
        each later one gets a generator spawned from it.

    Notes
    -----
    Turns are ``turn`` iterations long and switch at multiples of ``turn`` of the total
    iteration count, and trajectories start and are replaced only at turn ends; so, as for a
    single engine, ``run(a)`` then ``run(b)`` does what ``run(a + b)`` does, and a run with
    an iteration limit and a seed repeats exactly.
    """

    def __init__(
        self,
        instance: Instance,
        initial: list[tuple[int, ...]],
        params: TabuParams,
        rng: np.random.Generator,
        slots: int,
        turn: int = 100,
    ) -> None:
        if turn < 1:
            raise ValueError("turn must be >= 1")
        self.instance = instance
        self.params = params
        self.rng = rng
        self.slots = slots
        self.turn = turn
        self._initial = list(initial)
        self.engines = [TabuEngine(instance, self._initial, params, rng, slots)]
        self.incumbent = 0
        self.iteration = 0
        self.started = 1
        self.stall = params.stall_restarts * self.engines[0].restart_after
        self._last_global = 0
        self._retired_star_moves = 0  # of the trajectories replaced so far
        #: Trajectories started from a crossover (see :meth:`_fresh`).
        self.crossovers = 0

    # hqts.search.protocol.SearchEngine: the incumbent's best solution.
    @property
    def best(self) -> SearchState:
        return self.engines[self.incumbent].best

    @property
    def best_distance(self) -> float:
        return self.engines[self.incumbent].best_distance

    @property
    def best_routes(self) -> list[tuple[int, ...]]:
        return self.engines[self.incumbent].best_routes

    @property
    def trajectories(self) -> int:
        return self.started

    @property
    def swap_star_moves(self) -> int:
        return self._retired_star_moves + sum(e.swap_star_moves for e in self.engines)

    def best_slots(self) -> list[tuple[int, tuple[int, ...]]]:
        return self.engines[self.incumbent].best_slots()

    def current_routes(self) -> list[tuple[int, ...]]:
        return self.engines[self.incumbent].current_routes()

    def replace_best_route(self, slot: int, customers: tuple[int, ...]) -> None:
        """Put a shorter order of the same customers into the incumbent's best solution."""
        self.engines[self.incumbent].replace_best_route(slot, customers)

    def run(self, iterations: int) -> int:
        """Run ``iterations`` iterations in turns; return how many turns improved the best overall.

        The pipeline only asks whether the result is non-zero, to run the routing phase.
        """
        improved = 0
        left = iterations
        while left > 0:
            k = (self.iteration // self.turn) % len(self.engines)
            n_it = min(left, self.turn - self.iteration % self.turn)
            engine = self.engines[k]
            before = self.best_distance
            gained = engine.run(n_it)
            self.iteration += n_it
            left -= n_it
            if k == self.incumbent and gained and engine.best_distance >= before:
                # The incumbent's best changed outside the kernel (route elimination of its
                # start) without getting shorter than before this turn: still news for the
                # routing phase.
                improved += 1
            elif engine.best_distance < before:
                # Ties stay with the incumbent, whose routes the routing phase has seen.
                self.incumbent = k
                self._last_global = self.iteration
                improved += 1
            if self.iteration % self.turn == 0:
                improved += self._renew()
        return improved

    def _renew(self) -> int:
        """At a turn's end: start a challenger when the search stalls, or replace a stalled one.

        Returns 1 when a new trajectory's start is shorter than the incumbent's best (a
        crossover can be better than both parents): it is then the incumbent.
        """
        if self.params.trajectories < 2:
            return 0
        if len(self.engines) < self.params.trajectories:
            if self.iteration - self._last_global >= self.stall:
                self.engines.append(self._fresh())
                self._last_global = self.iteration
            return 0
        led = 0
        for k, engine in enumerate(self.engines):
            if k != self.incumbent and engine.iteration - engine.best_iteration >= self.stall:
                self._retired_star_moves += engine.swap_star_moves
                self.engines[k] = fresh = self._fresh(engine)
                if fresh.best_distance < self.best_distance:
                    self.incumbent = k
                    self._last_global = self.iteration
                    led = 1
        return led

    def _fresh(self, retired: TabuEngine | None = None) -> TabuEngine:
        """A new trajectory: from the start, or from a crossover of two best solutions.

        With ``params.crossover``, a trajectory that replaces the stalled ``retired`` starts
        from an SREX offspring (:func:`hqts.search.crossover.srex`) of the incumbent's best
        solution and the retired one's, when both are feasible and differ; else from the
        run's start, as the first challenger always does.
        """
        self.started += 1
        child = self.rng.spawn(1)[0]
        start = self._initial
        best = self.engines[self.incumbent]
        if (
            self.params.crossover
            and retired is not None
            and math.isfinite(best.best_distance)
            and math.isfinite(retired.best_distance)
        ):
            mine, theirs = best.best_routes, retired.best_routes  # each property builds a list
            if sorted(mine) != sorted(theirs):
                start = srex(self.instance, mine, theirs, child)
                self.crossovers += 1
        return TabuEngine(self.instance, start, self.params, child, self.slots)
