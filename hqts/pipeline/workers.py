"""``hqts solve --workers N``: N searches in parallel processes that exchange elites.

:func:`solve` with ``workers=1`` (and no scheduler) is :func:`hqts.pipeline.solver.solve`,
unchanged. With more, :func:`solve_parallel` runs N
:class:`~hqts.pipeline.search_worker.SearchWorker` s, in child processes or on a Dask
cluster (:mod:`hqts.pipeline.crews`), in *epochs* of :data:`EXCHANGE_EVERY` iterations:

1. the parent builds the start (Clarke-Wright savings, or the warm start) once;
2. every worker searches from it with its own random stream up to the epoch's iteration
   count, running its own routing phase (the classical router, Fix-Route and a route
   cache of its own) on its own best solution, as a single-process run does;
3. at the epoch's end every worker reports its best solution, and the next epoch hands each
   one the best of the others (the *elite*), which a worker behind it takes in through the
   crossover (:class:`hqts.search.parallel.ExchangingMultiStart`).

The exchanges happen at iteration counts, never at wall times, and a worker waits at each
for the others: with an iteration budget (``MaxIterations``, per worker) the answer is a
function of the seed, N and the budget. Under a time limit every worker stops at the
deadline; the best solution reported is returned, re-checked by the independent checker in
the parent. A worker that dies (or does not answer) is *lost*: the run goes on with the
others, its last report still counts, and :class:`~hqts.pipeline.result.ParallelStats`
says so.

Not supported (refused by :func:`unsupported`, never ignored): fleet instances, routers
other than the classical one (a cloud router's budget and dispatcher live in one process),
and stopping criteria other than a time and an iteration limit.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence

from hqts.check.evaluation import check_solution
from hqts.model.instance import Instance
from hqts.model.routes import normalize_routes
from hqts.pipeline import solver
from hqts.pipeline.crews import DaskCrew, ProcessCrew, Request, Setup
from hqts.pipeline.result import ParallelStats, Result, RunStats
from hqts.pipeline.search_worker import EpochReport
from hqts.pipeline.stop import (
    MaxIterations,
    MaxRuntime,
    MultipleCriteria,
    StoppingCriterion,
)
from hqts.routing.classical import ClassicalRouter
from hqts.routing.protocol import Router
from hqts.search.tabu import TabuParams

log = logging.getLogger(__name__)

#: Iterations per worker between two exchanges: the stall period of a trajectory
#: (``stall_restarts * restart_after``, 10 x 400), so that a challenger started from an
#: elite has run half of it, in turns with the incumbent, before the next can replace it.
#: A multiple of :data:`hqts.pipeline.solver.ROUTING_EVERY`.
EXCHANGE_EVERY = 4000

#: Seconds past the deadline that the parent waits for a worker's last answer (a chunk
#: of iterations and a routing phase end by the deadline, give or take a chunk).
ANSWER_GRACE_S = 3.0


def solve(
    instance: Instance,
    stop: StoppingCriterion,
    seed: int = 0,
    router: Router | None = None,
    initial: Sequence[Sequence[int]] | None = None,
    progress: solver.ProgressCallback | None = None,
    params: TabuParams | None = None,
    workers: int = 1,
    scheduler: str | None = None,
) -> Result:
    """:func:`hqts.pipeline.solver.solve`, with ``workers`` parallel searches.

    Parameters
    ----------
    instance, stop, seed, router, initial, progress, params
        As for :func:`hqts.pipeline.solver.solve`.
    workers
        Parallel searches; 1 (and no ``scheduler``) is the single-process solve, unchanged.
    scheduler
        A Dask scheduler's address: the workers run there (``workers`` defaults to one per
        cluster worker when given as 1).

    Raises
    ------
    ValueError
        What the parallel search does not support (:func:`unsupported`).
    """
    if workers == 1 and scheduler is None:
        return solver.solve(instance, stop, seed, router, initial, progress, params)
    n = None if (scheduler is not None and workers == 1) else workers
    return solve_parallel(instance, stop, seed, n, scheduler, router, initial, progress, params)


def unsupported(
    instance: Instance, router: Router | None, stop: StoppingCriterion, workers: int | None
) -> str | None:
    """Why a parallel search cannot run this, or ``None``."""
    if workers is not None and workers < 1:
        return f"workers must be >= 1, got {workers}"
    if instance.fleet is not None:
        return "a fleet instance is searched in one process only (drop --workers/--scheduler)"
    if instance.visits is not None and not instance.visits.is_trivial:
        return (
            "optional visits (prizes, groups, several windows) are searched in one process "
            "only (drop --workers/--scheduler)"
        )
    if router is not None and type(router) is not ClassicalRouter:
        name = getattr(router, "name", type(router).__name__)
        return (
            f"the parallel search routes with the classical router only, not {name} "
            "(drop --workers/--scheduler, or --router)"
        )
    bad = _unsupported_criterion(stop)
    if bad is not None:
        return f"the parallel search stops on a time or an iteration limit only, not {bad}"
    return None


def _unsupported_criterion(stop: object) -> str | None:
    if isinstance(stop, MultipleCriteria):
        return next((b for c in stop.criteria if (b := _unsupported_criterion(c))), None)
    if isinstance(stop, (MaxRuntime, MaxIterations)):
        return None
    return type(stop).__name__


def solve_parallel(
    instance: Instance,
    stop: StoppingCriterion,
    seed: int = 0,
    workers: int | None = 2,
    scheduler: str | None = None,
    router: Router | None = None,
    initial: Sequence[Sequence[int]] | None = None,
    progress: solver.ProgressCallback | None = None,
    params: TabuParams | None = None,
) -> Result:
    """Solve with ``workers`` searches in parallel (module notes); ``None``: one per
    worker of the Dask cluster at ``scheduler``."""
    why = unsupported(instance, router, stop, workers)
    if why is not None:
        raise ValueError(why)
    router = router or ClassicalRouter()
    setup = Setup(instance, seed, params or TabuParams(), router)
    stop.start()
    t_run, t_unix = time.perf_counter(), time.time()
    left = stop.remaining_s()
    deadline = t_unix + left if math.isfinite(left) else math.inf
    bound = stop.iterations_left()
    budget = -1 if bound is None else bound  # -1: no iteration bound
    crew: ProcessCrew | DaskCrew | None = None
    reports: dict[int, EpochReport] = {}
    exchanges, interrupted = 0, False
    start_routes: list[list[int]] = []
    try:
        if scheduler is None:
            assert workers is not None
            crew = ProcessCrew(setup, workers)  # the children load while the start is built
        start_routes = solver._start_routes(instance, initial)
        if scheduler is not None:
            # An unreachable scheduler is reported within the time limit (at least 5 s).
            connect_s = max(5.0, min(30.0, deadline - time.time()))
            crew = DaskCrew(setup, workers, scheduler, start_routes, connect_s)
        assert crew is not None
        crew.start(start_routes)
        exchanges = _epochs(crew, reports, budget, deadline, progress, t_run)
    except KeyboardInterrupt:
        interrupted = True
        log.warning("interrupted: returning the best solution the workers reported")
    finally:
        if crew is not None:
            crew.close()
    n = 0 if crew is None else len(crew.alive) + len(crew.lost)
    lost = {} if crew is None else dict(crew.lost)
    return _result(instance, seed, router, reports, start_routes, t_run, t_unix, interrupted,
                   ParallelStats(n, lost, exchanges, scheduler))  # fmt: skip


def _epochs(
    crew: ProcessCrew | DaskCrew,
    reports: dict[int, EpochReport],
    budget: int,
    deadline: float,
    progress: solver.ProgressCallback | None,
    t_run: float,
) -> int:
    """Run epochs until the budget, the deadline, or every worker is done or lost; fill
    ``reports`` with each worker's last answer and return how many exchanges were made."""
    done, exchanges = 0, 0
    while crew.alive:
        until = done + EXCHANGE_EVERY
        if budget >= 0:
            until = min(until, budget)
        if until <= done or time.time() >= deadline:
            break
        requests = {i: _request(i, reports, until, deadline) for i in crew.alive}
        exchanges += any(r.elite is not None for r in requests.values())
        known = set(crew.lost)
        reports.update(crew.epoch(requests, deadline + ANSWER_GRACE_S))
        done = until
        for i in sorted(set(crew.lost) - known):
            log.warning("lost worker %d: %s", i, crew.lost[i])
        if progress is not None and reports:
            best = min(reports.values(), key=_rank)
            total = sum(r.iteration for r in reports.values())
            feasible = math.isfinite(best.best_distance)
            progress(solver.Progress(total, time.perf_counter() - t_run, best.best_distance,
                                     len(best.routes), feasible))  # fmt: skip
        if all(reports[i].finished for i in crew.alive if i in reports):
            break
    return exchanges


def _rank(report: EpochReport) -> tuple[float, int]:
    """The best report is the shortest; ties go to the lowest worker number."""
    return report.best_distance, report.index


def _request(i: int, reports: dict[int, EpochReport], until: int, deadline: float) -> Request:
    """Worker ``i``'s next epoch, with the best feasible solution of the others."""
    others = [r for j, r in reports.items() if j != i and math.isfinite(r.best_distance)]
    if not others:
        return Request(until, deadline)
    elite = min(others, key=_rank)
    return Request(until, deadline, list(elite.routes), elite.best_distance)


def _result(
    instance: Instance,
    seed: int,
    router: Router,
    reports: dict[int, EpochReport],
    start_routes: list[list[int]],
    t_run: float,
    t_unix: float,
    interrupted: bool,
    parallel: ParallelStats,
) -> Result:
    """The best report, re-checked by the independent checker, with the workers' counts."""
    ordered = [reports[i] for i in sorted(reports)]
    if ordered:
        best = min(ordered, key=_rank)
        routes = normalize_routes(best.routes)
    else:
        routes = normalize_routes(start_routes)
    report = check_solution(instance, routes)  # the independent checker has the last word
    # Per worker number; a worker lost before its first answer ran 0 and found nothing.
    every = [reports.get(i) for i in range(parallel.workers)]
    parallel.iterations = [0 if r is None else r.iteration for r in every]
    parallel.best_distances = [math.inf if r is None else r.best_distance for r in every]
    parallel.received = sum(r.received for r in ordered)
    return Result(
        instance.name, routes, report.cost, report.feasible,
        runtime_s=time.perf_counter() - t_run,
        iterations=sum(r.iteration for r in ordered), seed=seed,
        router=getattr(router, "name", type(router).__name__),
        stats=merge_stats([r.stats for r in ordered]),
        history=merge_history(ordered, t_unix), interrupted=interrupted, parallel=parallel,
    )  # fmt: skip


def merge_stats(stats: Sequence[RunStats]) -> RunStats:
    """The workers' counts and times added up (times are CPU-seconds of all workers)."""
    out = RunStats(trajectories=0)
    for s in stats:
        for name in ("construction_s", "tabu_s", "routing_s", "repair_s", "phase_s",
                     "router_calls", "cache_hits", "routing_improvements", "trajectories",
                     "swap_star_moves", "crossovers"):  # fmt: skip
            setattr(out, name, getattr(out, name) + getattr(s, name))
        for step, k in s.repairs.items():
            out.repairs[step] = out.repairs.get(step, 0) + k
        out.calls.extend(s.calls)
    if not stats:
        out.trajectories = 0
    return out


def merge_history(reports: Sequence[EpochReport], t_unix: float) -> list[tuple[float, int, float]]:
    """Each improvement of the best over all workers: ``(elapsed_s, iteration, best)``,
    the iteration being the improving worker's own."""
    entries = sorted((t, it, d) for r in reports for t, it, d in r.history)
    out: list[tuple[float, int, float]] = []
    best = math.inf
    for t, it, d in entries:
        if d < best:
            best = d
            out.append((max(0.0, t - t_unix), it, d))
    return out
