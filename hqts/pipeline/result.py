"""The outcome of one HQTS run."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from hqts.model.instance import Instance
from hqts.model.routes import Routes


@dataclass
class RunStats:
    """Where the time went and what the routing phase did.

    Attributes
    ----------
    construction_s, tabu_s, routing_s, repair_s
        Wall-clock time per phase (paper §IV: construction, assignment by tabu search,
        routing, Fix-Route repair).
    phase_s
        Wall-clock time the search was stopped for routing phases (routing, waiting for
        remote answers, repair and cache together): the time the search was blocked.
    router_calls
        Calls made to the router (cache hits excluded).
    cache_hits
        Routing-phase look-ups answered by the route cache.
    repairs
        Count of Fix-Route outcomes by step: ``feasible`` (nothing to do), ``swap``,
        ``2-opt``, ``3-opt``, ``none``.
    routing_improvements
        Routes the routing phase made shorter.
    trajectories
        Tabu trajectories started: 1, plus one per challenger
        (:mod:`hqts.search.multistart`).
    swap_star_moves
        Exchanges applied by the SWAP* descents of restarts (:mod:`hqts.search.swapstar`),
        over all trajectories.
    crossovers
        Trajectories started from an SREX crossover of two best solutions
        (:mod:`hqts.search.crossover`) rather than from the construction.
    calls
        One record per router call: router, formulation, sampler, solve time,
        time-window-feasible before repair, repair step, cache hit.
    """

    construction_s: float = 0.0
    tabu_s: float = 0.0
    routing_s: float = 0.0
    repair_s: float = 0.0
    phase_s: float = 0.0
    router_calls: int = 0
    cache_hits: int = 0
    repairs: dict[str, int] = field(
        default_factory=lambda: {"feasible": 0, "swap": 0, "2-opt": 0, "3-opt": 0, "none": 0}
    )
    routing_improvements: int = 0
    trajectories: int = 1
    swap_star_moves: int = 0
    crossovers: int = 0
    calls: list[dict[str, object]] = field(default_factory=list)

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


@dataclass
class ParallelStats:
    """How a parallel search ran (``hqts solve --workers N``, :mod:`hqts.pipeline.workers`).

    Attributes
    ----------
    workers
        Searches started.
    lost
        Worker number -> why it was lost (it died, or did not answer by the deadline); its
        last report still counted.
    exchanges
        Epochs that began by handing each worker the others' best solution.
    scheduler
        The Dask scheduler's address, or ``None`` for local processes.
    iterations
        Each worker's iterations (``Result.iterations`` is their sum).
    best_distances
        Each worker's best distance at its last report (``inf``: none feasible).
    received
        Elites taken in by a crossover, over all workers.
    """

    workers: int
    lost: dict[int, str] = field(default_factory=dict)
    exchanges: int = 0
    scheduler: str | None = None
    iterations: list[int] = field(default_factory=list)
    best_distances: list[float] = field(default_factory=list)
    received: int = 0

    def to_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["lost"] = {str(k): v for k, v in self.lost.items()}  # JSON keys are strings
        d["best_distances"] = [round(x, 6) if x != float("inf") else None
                               for x in self.best_distances]  # fmt: skip
        return d


@dataclass
class Result:
    """Best solution of a run and how it was found.

    Attributes
    ----------
    instance
        Instance name.
    routes
        Non-empty routes as tuples of customer numbers ``1..n``.
    distance
        The objective's total per the independent checker: the total distance, or the total
        travel time when the instance minimises duration (``Instance.objective``).
    feasible
        Verdict of the independent checker (:func:`hqts.check.evaluation.check_solution`).
    runtime_s
        Wall-clock seconds of the run.
    iterations
        Tabu iterations done.
    seed
        The seed of the run's ``numpy.random.Generator``.
    router
        Name of the router used in the routing phase.
    stats
        :class:`RunStats`.
    history
        ``(elapsed_s, iteration, best_distance)`` each time the best feasible solution improved.
    interrupted
        True when the run was ended early (Ctrl-C).
    vehicles
        On a fleet instance (``Instance.fleet``), the vehicle (0-based, counted through the
        vehicle types in order, as ``Route #k + 1`` of a vehicle-aligned ``.sol``) that drives
        each of ``routes``; empty on today's CVRPTW. ``distance`` is then the fleet objective
        (fixed + distance + duration costs, :func:`hqts.check.fleet.check_fleet_solution`).
    parallel
        :class:`ParallelStats` of a parallel search (``workers > 1``), else ``None``; then
        ``iterations`` and the times and counts of ``stats`` are sums over the workers.
    """

    instance: str
    routes: Routes
    distance: float
    feasible: bool
    runtime_s: float
    iterations: int
    seed: int
    router: str
    stats: RunStats = field(default_factory=RunStats)
    history: list[tuple[float, int, float]] = field(default_factory=list)
    interrupted: bool = False
    vehicles: tuple[int, ...] = ()
    parallel: ParallelStats | None = None

    @property
    def num_routes(self) -> int:
        return len(self.routes)


def result_to_dict(
    result: Result,
    bks: float | None,
    gap: float | None,
    extra: dict[str, object] | None = None,
    instance: Instance | None = None,
) -> dict[str, object]:
    """The JSON document written by ``hqts solve --json``.

    With the fleet ``instance`` a fleet result solves (``result.vehicles`` given), the
    document also says, per route, its vehicle, type, depots, shift use and cost parts, from
    the independent fleet checker (:func:`hqts.pipeline.result_fleet.fleet_fields`); on
    today's CVRPTW it is as it always was. ``extra`` is applied last.
    """
    doc: dict[str, object] = {
        "instance": result.instance,
        "distance": round(result.distance, 6),
        "num_routes": result.num_routes,
        "routes": [list(r) for r in result.routes],
        "feasible": result.feasible,
        "runtime_s": round(result.runtime_s, 3),
        "iterations": result.iterations,
        "seed": result.seed,
        "router": result.router,
        "bks": bks,
        # + 0.0 turns a rounded -0.0 into 0.0: a tie with the BKS is no negative gap.
        "gap_pct": None if gap is None else round(gap, 4) + 0.0,
        "interrupted": result.interrupted,
        "stats": result.stats.to_dict(),
        "history": [
            {"elapsed_s": round(t, 4), "iteration": it, "best_distance": round(d, 6)}
            for t, it, d in result.history
        ],
    }
    if result.parallel is not None:
        doc["parallel"] = result.parallel.to_dict()
    if result.vehicles:
        doc["vehicles"] = list(result.vehicles)
        if instance is not None and instance.fleet is not None:
            from hqts.pipeline.result_fleet import fleet_fields

            doc.update(fleet_fields(instance, result))
    if extra:
        doc.update(extra)
    return doc
