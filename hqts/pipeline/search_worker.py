"""One of the parallel searches of ``hqts solve --workers N``, run in its own process.

A :class:`SearchWorker` holds what a single-process :func:`hqts.pipeline.solver.solve` holds
between two chunks of iterations: the search (an
:class:`~hqts.search.parallel.ExchangingMultiStart`), its routing phase (the classical
router, Fix-Route and its own route cache), and its history. :meth:`SearchWorker.epoch`
runs it up to an iteration count, after taking in the elite of the other workers
(:meth:`~hqts.search.parallel.ExchangingMultiStart.receive`), and reports its best solution.

The same class runs in a child process (:mod:`hqts.pipeline.crews`, ``multiprocessing``)
and as a Dask actor on a cluster; it holds no process or network resource itself.

Worker 0 draws from the run's seed itself, so that, until the first exchange, it is the
single-process run; worker ``k > 0`` from the seed sequence ``(seed, k)``.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hqts.check.evaluation import check_solution
from hqts.model.instance import Instance
from hqts.pipeline.result import RunStats
from hqts.pipeline.solver import ROUTING_EVERY, RoutingPhase, _final_routes, _search
from hqts.pipeline.stop import MaxIterations, MaxRuntime, MultipleCriteria
from hqts.routing.protocol import Router
from hqts.search.parallel import ExchangingMultiStart
from hqts.search.tabu import TabuParams

#: ``(unix time, iteration, best distance)``: the wall clock, so that the parent can merge
#: the histories of processes (and machines) that started at different moments.
HistoryEntry = tuple[float, int, float]


def worker_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of worker ``index``: the run's seed for worker 0, else ``(seed, index)``."""
    if index == 0:
        return np.random.default_rng(seed)
    return np.random.default_rng(np.random.SeedSequence([seed, index]))


@dataclass
class EpochReport:
    """What a worker sends back after an epoch.

    Attributes
    ----------
    index
        The worker's number.
    iteration
        Its iterations so far.
    best_distance
        Its best feasible distance (``inf``: none yet).
    routes
        Its best feasible solution, else where its search is.
    stats
        Its :class:`~hqts.pipeline.result.RunStats` so far.
    history
        Every improvement of its best so far, as :data:`HistoryEntry`.
    received
        Elites it took in so far.
    finished
        It stopped before the epoch's iteration count (time limit, cancel): no more epochs.
    """

    index: int
    iteration: int
    best_distance: float
    routes: list[tuple[int, ...]]
    stats: RunStats
    history: list[HistoryEntry] = field(default_factory=list)
    received: int = 0
    finished: bool = False


@dataclass
class _Cancelled:
    """A stopping criterion that says stop once ``flag`` is set (a Dask actor's cancel)."""

    flag: threading.Event

    def start(self) -> None:
        return None

    def remaining_s(self) -> float:
        return 0.0 if self.flag.is_set() else math.inf

    def iterations_left(self) -> int | None:
        return None

    def __call__(self, best_cost: float) -> bool:
        return self.flag.is_set()


class SearchWorker:
    """One search of a parallel run: built from the start, run epoch by epoch.

    Parameters
    ----------
    instance
        Problem data (a CVRPTW without a fleet).
    start_routes
        The run's start, fitted to the fleet (the same for every worker).
    seed, index
        The run's seed and this worker's number (:func:`worker_rng`).
    params
        Tabu-search parameters.
    router
        The routing phase's router: a local one (the classical router).
    """

    def __init__(
        self,
        instance: Instance,
        start_routes: Sequence[Sequence[int]],
        seed: int,
        index: int,
        params: TabuParams,
        router: Router,
    ) -> None:
        t0 = time.perf_counter()
        self.index = index
        self._start = [list(r) for r in start_routes]
        rng = worker_rng(seed, index)
        # As solve() does: one generator for the routing phase and the search.
        self.phase = RoutingPhase(instance, router, rng)
        self.history: list[HistoryEntry] = []
        self.finished = False
        self._cancel = threading.Event()
        start = check_solution(instance, self._start)
        if start.feasible:
            self.history.append((time.time(), 0, start.cost))
        slots = max(instance.num_vehicles, len(self._start))
        tuples = [tuple(r) for r in self._start]
        self.engine = ExchangingMultiStart(instance, tuples, params, rng, slots, ROUTING_EVERY)
        if self.engine.best_distance < (start.cost if start.feasible else math.inf):
            self.history.append((time.time(), 0, self.engine.best_distance))
        self.phase.stats.construction_s = time.perf_counter() - t0

    def epoch(
        self,
        until: int,
        deadline: float,
        elite: Sequence[Sequence[int]] | None = None,
        elite_distance: float = math.inf,
    ) -> EpochReport:
        """Take in ``elite``, then search up to iteration ``until`` or the ``deadline``.

        Parameters
        ----------
        until
            Iteration count to stop at (a multiple of the exchange period, or the budget).
        deadline
            Unix time (``time.time()``) to stop by; ``inf`` for none.
        elite, elite_distance
            The best solution of the other workers at the last exchange, or ``None``.
        """
        engine = self.engine
        time_left = deadline - time.time()
        if elite is not None and not self.finished and engine.receive(elite, elite_distance):
            # A crossover start shorter than this worker's best: route it, as a new best.
            self.phase.improve(engine, max(0.0, time_left))
            self.history.append((time.time(), engine.iteration, engine.best_distance))
        n = until - engine.iteration
        if n > 0 and not self.finished:
            time_left = deadline - time.time()
            criteria: list[object] = [MaxIterations(n), _Cancelled(self._cancel)]
            if math.isfinite(deadline):
                criteria.append(MaxRuntime(max(0.0, time_left)))
            stop = MultipleCriteria(criteria)  # type: ignore[arg-type]
            stop.start()
            # _search stamps its history with perf_counter() - t_run: this t_run makes the
            # stamps unix times.
            t_run = time.perf_counter() - time.time()
            if time_left > 0:
                _search(engine, stop, self.phase, self.history, None, t_run)
            self.finished = engine.iteration < until
        return self.report()

    def report(self) -> EpochReport:
        """The worker's best solution and counts, as they are now."""
        engine = self.engine
        stats = self.phase.stats
        stats.trajectories = engine.trajectories
        stats.swap_star_moves = engine.swap_star_moves
        stats.crossovers = engine.crossovers
        routes = list(_final_routes(engine, self._start))
        return EpochReport(
            self.index, engine.iteration, engine.best_distance, routes, stats,
            list(self.history), engine.received, self.finished,
        )  # fmt: skip

    async def cancel(self) -> None:
        """Stop the running epoch at its next chunk end.

        A coroutine, so that a Dask actor runs it on the worker's event loop at once, while
        :meth:`epoch` holds the actor's thread.
        """
        self._cancel.set()
