"""The HQTS pipeline (paper §IV): construction → tabu search → routing phase → repair → cache.

:func:`solve` only wires the parts together. The router is a strategy passed in (classical
by default; the CQM routers of :mod:`hqts.routing.registry` plug in the same way).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hqts.base.tolerances import FEASIBILITY_TOL
from hqts.check.evaluation import check_solution, route_distance
from hqts.check.fleet import evaluate_fleet_route
from hqts.model.instance import Instance
from hqts.model.routes import Routes, normalize_routes
from hqts.pipeline.cache import CachedRoute, RouteCache
from hqts.pipeline.result import Result, RunStats
from hqts.pipeline.stop import StoppingCriterion, iteration_budget
from hqts.routing.classical import ClassicalRouter
from hqts.routing.protocol import Router, RouteResult
from hqts.routing.repair import fix_route, route_lateness
from hqts.search.construction import cheapest_insertion, clarke_wright, max_route_length
from hqts.search.multistart import MultiStart
from hqts.search.protocol import SearchEngine
from hqts.search.tabu import TabuParams

if TYPE_CHECKING:  # the dispatcher pulls in the cloud samplers (dimod): not for a classical run
    from hqts.routing.dispatch import RouteDispatcher
    from hqts.search.fleet_engine import FleetEngine

log = logging.getLogger(__name__)

#: Tabu iterations between two routing phases (paper §IV), which is also the chunk of
#: compiled iterations between time-limit and Ctrl-C checks: fixed, so that a run is a
#: function of its seed and iteration count, not of the machine's speed.
ROUTING_EVERY = 100

#: Wall-clock seconds between two progress callbacks.
PROGRESS_SECONDS = 0.1


@dataclass(frozen=True)
class Progress:
    """What a progress callback receives after each chunk of iterations."""

    iteration: int
    elapsed_s: float
    best_distance: float
    num_routes: int
    feasible: bool


ProgressCallback = Callable[[Progress], None]


def fit_to_fleet(instance: Instance, routes: Sequence[Sequence[int]]) -> list[list[int]]:
    """Make every customer appear once in at most ``num_vehicles`` routes.

    Customers missing from ``routes`` are inserted, repeated ones dropped after their first
    visit, and the smallest routes dissolved into the others while there are too many. Each
    customer goes where it adds least to the relaxed cost, or onto a route of its own while
    vehicles are left (:func:`hqts.search.construction.cheapest_insertion`); the result may be
    infeasible, which the penalized tabu search then repairs.
    """
    seen: set[int] = set()
    out: list[list[int]] = []
    room = max_route_length(instance)
    for r in routes:
        kept = [int(c) for c in r if 1 <= int(c) <= instance.num_customers and int(c) not in seen]
        kept = kept[:room]  # what a route slot holds (every customer up to 1,000)
        seen.update(kept)
        if kept:
            out.append(kept)
    pending = [c for c in range(1, instance.num_customers + 1) if c not in seen]
    while len(out) > instance.num_vehicles:
        smallest = min(range(len(out)), key=lambda k: (len(out[k]), k))
        pending.extend(out.pop(smallest))
    cheapest_insertion(instance, out, pending, max_routes=instance.num_vehicles)
    return out


class RoutingPhase:
    """Send routes of the best solution to the router, repair them, and cache them.

    Implements the routing phase of paper §IV with the Fix-Route heuristic (Algorithm 1) and
    the route cache: a set of customers is routed once; later look-ups are cache hits.

    On a fleet instance (``instance.fleet``) the engine's slot ``k`` is vehicle ``k``: its
    route goes to the router and to Fix-Route with ``vehicle=k`` (its depots, open end,
    shift and limits), is judged and compared by its vehicle's route cost
    (:func:`hqts.check.fleet.evaluate_fleet_route`), and is cached per vehicle type.

    A local router routes one route after another, and the run is a function of its seed
    and iteration count. A router on a remote sampler (Leap, or its latency double) may
    instead send the phase's routes concurrently (``mode="concurrent"``: the search waits
    for all of them) or asynchronously (``mode="async"``: the search runs on, and
    :meth:`poll` applies the answers as they come, to the routes of the best solution that
    still have the same customers); a route in flight is not sent again, and :meth:`finish`
    cancels what is still pending at the end (issue #33). That path depends on when answers
    arrive, so it is not repeatable by seed; it is never used for a local router.
    """

    def __init__(self, instance: Instance, router: Router, rng: np.random.Generator) -> None:
        self.instance = instance
        self.router = router
        self.rng = rng
        self.cache = RouteCache()
        self.stats = RunStats()
        self.mode = str(getattr(router, "mode", None) or "sequential")
        self.ledger = getattr(router, "ledger", None)
        self.remote = bool(getattr(router, "remote", False)) and self.ledger is not None
        self.dispatcher: RouteDispatcher | None = None
        if self.remote and self.ledger is not None and self.mode != "sequential":
            from hqts.routing.dispatch import RouteDispatcher

            concurrency = int(getattr(router, "concurrency", 1))
            self.dispatcher = RouteDispatcher(router, instance, concurrency, self.ledger)
        self._deadline = math.inf
        fleet = instance.fleet
        self._types = None if fleet is None else fleet.vehicle_types_per_vehicle()

    def _vehicle(self, slot: int) -> tuple[int | None, int | None]:
        """``(vehicle, vehicle type)`` of a slot on a fleet instance, else ``(None, None)``."""
        if self._types is None:
            return None, None
        return slot, self._types[slot]

    def improve(self, engine: SearchEngine, time_left_s: float) -> int:
        """Route every route of the engine's best solution; return how many got shorter.

        With a remote sampler in ``concurrent`` or ``async`` mode the routes that missed the
        cache are sent at once instead (see the class notes).
        """
        t_phase = time.perf_counter()
        deadline = t_phase + time_left_s
        self._deadline = deadline
        if self.dispatcher is not None:
            improved = self._improve_remote(engine, deadline)
        else:
            improved = 0
            for slot, before in engine.best_slots():
                if len(before) < 2:
                    continue
                if time.perf_counter() >= deadline:
                    break
                candidate = self._route(slot, before, deadline)
                if candidate is not None and self._better(candidate, before, slot):
                    engine.replace_best_route(slot, candidate.route)
                    improved += 1
        self.stats.routing_improvements += improved
        self.stats.phase_s += time.perf_counter() - t_phase
        return improved

    def poll(self, engine: SearchEngine, time_left_s: float) -> int:
        """``async`` mode, between two chunks of iterations: apply the answers that arrived,
        and send the best solution's routes that are neither cached nor in flight while
        there is room (answers free it). Nothing to do for the other modes."""
        if self.dispatcher is None or self.mode != "async":
            return 0
        if not self.dispatcher.answered():
            # Nothing new: the best solution's changes are routed by improve(), and a route
            # that found no room waits for an answer to free some.
            return 0
        t0 = time.perf_counter()
        self._deadline = t0 + time_left_s
        improved = self._improve_remote(engine, self._deadline)
        self.stats.routing_improvements += improved
        self.stats.phase_s += time.perf_counter() - t0
        return improved

    def finish(self) -> None:
        """The run is over: cancel the routes still in flight, and count them."""
        if self.dispatcher is not None:
            self.dispatcher.cancel_all()

    def _judge(self, route: Sequence[int], slot: int | None) -> tuple[float, bool]:
        """``(cost, feasible)`` of ``route``: its distance and time-window verdict, or on a
        fleet instance its vehicle's route cost and the checker's verdict."""
        vehicle, vtype = (None, None) if slot is None else self._vehicle(slot)
        if vehicle is None or vtype is None:
            late = route_lateness(self.instance, route)[0]
            return route_distance(self.instance, route), late <= FEASIBILITY_TOL
        rep = evaluate_fleet_route(self.instance, vehicle, vtype, route)
        return rep.cost, rep.feasible

    def _better(self, candidate: CachedRoute, before: Sequence[int], slot: int) -> bool:
        return candidate.feasible and candidate.distance < (
            self._judge(before, slot)[0] - FEASIBILITY_TOL
        )

    def _improve_remote(self, engine: SearchEngine, deadline: float) -> int:
        """Send the best solution's cache misses at once; in ``concurrent`` mode, wait for
        them (collecting as they arrive); in ``async`` mode, return at once."""
        assert self.dispatcher is not None and self.ledger is not None
        dispatcher = self.dispatcher
        improved = self._apply_answers(engine)
        for slot, before in engine.best_slots():
            if len(before) < 2 or time.perf_counter() >= deadline:
                continue
            vehicle, vtype = self._vehicle(slot)
            hit = self.cache.get(before, vtype)
            if hit is not None:
                self.stats.cache_hits += 1
                if self._better(hit, before, slot):
                    engine.replace_best_route(slot, hit.route)
                    improved += 1
                continue
            if dispatcher.pending(before, vtype) or self.ledger.exhausted:
                continue  # in flight already, or the Leap budget is spent
            while self.mode == "concurrent" and not dispatcher.capacity():
                dispatcher.wait(deadline)
                improved += self._apply_answers(engine)
                if time.perf_counter() >= deadline:
                    break
            if dispatcher.capacity():
                seed = int(self.rng.integers(2**31))
                if vehicle is None:
                    dispatcher.submit(before, seed, deadline)
                else:
                    dispatcher.submit(before, seed, deadline, vehicle, vtype)
        while self.mode == "concurrent" and dispatcher.in_flight:
            if time.perf_counter() >= deadline:
                break
            dispatcher.wait(deadline)
            improved += self._apply_answers(engine)
        return improved

    def _apply_answers(self, engine: SearchEngine) -> int:
        """Repair and cache every answer that came back; apply each to the best solution's
        route with the same customers (and vehicle type), if it still has one and the
        answer is cheaper."""
        assert self.dispatcher is not None
        improved = 0
        for job in self.dispatcher.collect():
            if job.error is not None:
                raise job.error  # what the sequential path would have raised
            assert job.result is not None
            record_usage = getattr(self.router, "record_usage", None)
            if callable(record_usage):
                record_usage(job.result)  # counted when collected, as the calls are
            took = job.ended_at - job.submitted
            candidate = self._record(job.before, job.result, took, job.vehicle)
            if candidate is None:
                continue
            for slot, route in engine.best_slots():
                if self._vehicle(slot)[1] != job.vehicle_type:
                    continue
                if tuple(sorted(route)) == job.key and self._better(candidate, route, slot):
                    engine.replace_best_route(slot, candidate.route)
                    improved += 1
                    break
        return improved

    def _route(self, slot: int, before: tuple[int, ...], deadline: float) -> CachedRoute | None:
        """The cached route of ``before``'s customers, routing and repairing it on a miss."""
        inst = self.instance
        vehicle, vtype = self._vehicle(slot)
        hit = self.cache.get(before, vtype)
        if hit is not None:
            self.stats.cache_hits += 1
            return hit
        if self.remote and self.ledger is not None and self.ledger.exhausted:
            return None  # the Leap budget is spent: no more problems are sent
        # Only a fleet route names its vehicle: a router of today's protocol still works.
        extra = {} if vehicle is None else {"vehicle": vehicle}
        t0 = time.perf_counter()
        if self.remote:
            # A remote problem asks for its own run time (the router's, else the solver's
            # minimum) and must answer by the run's end; the search waits for it.
            res = self.router.route(inst, before, self.rng, None, deadline=deadline, **extra)  # type: ignore[call-arg]
        else:
            limit = max(0.0, deadline - t0)
            res = self.router.route(inst, before, self.rng, time_limit_s=limit, **extra)  # type: ignore[arg-type]
        took = time.perf_counter() - t0
        if self.remote and self.ledger is not None:
            self.ledger.waited(took)
        self.stats.routing_s += took
        return self._record(before, res, took, vehicle)

    def _record(
        self, before: tuple[int, ...], res: RouteResult, took: float, vehicle: int | None = None
    ) -> CachedRoute | None:
        """Repair the router's answer (Fix-Route, within the run's deadline, for ``vehicle``
        on a fleet instance), count it and cache it; ``None`` when the router sent back
        other stops."""
        inst = self.instance
        if sorted(res.route) != sorted(before):
            log.warning("router %s returned a route with other stops; ignored", res.router)
            return None
        t1 = time.perf_counter()
        deadline = None if not math.isfinite(self._deadline) else self._deadline
        outcome = fix_route(inst, res.route, before, deadline=deadline, vehicle=vehicle)
        self.stats.router_calls += 1
        self.stats.repair_s += time.perf_counter() - t1
        self.stats.repairs[outcome.step] += 1
        call: dict[str, object] = {
            "router": res.router,
            "formulation": res.formulation,
            "sampler": res.sampler,
            "stops": len(before),
            "solve_time_s": round(res.solve_time_s, 6),
            "wall_s": round(took, 6),
            "feasible_before_repair": outcome.feasible_before,
            "repair_step": outcome.step,
        }
        if vehicle is not None:
            call["vehicle"] = vehicle
        self.stats.calls.append(call)
        cost, feasible = self._judge(outcome.route, vehicle)
        vtype = None if vehicle is None else self._vehicle(vehicle)[1]
        return self.cache.put(outcome.route, cost, feasible, vtype)


def _build_engine(
    instance: Instance,
    start_routes: list[list[int]],
    params: TabuParams,
    rng: np.random.Generator,
    stop: StoppingCriterion,
) -> SearchEngine | None:
    """The search from ``start_routes``, or ``None`` when no time is left for it.

    With no time left the search is not built (its neighbour lists and state take about a
    second at 5,000 customers): the start is the answer.
    """
    if stop.remaining_s() <= 0:
        return None
    slots = max(instance.num_vehicles, len(start_routes))
    return MultiStart(instance, [tuple(r) for r in start_routes], params, rng, slots, ROUTING_EVERY)


def solve(
    instance: Instance,
    stop: StoppingCriterion,
    seed: int = 0,
    router: Router | None = None,
    initial: Sequence[Sequence[int]] | None = None,
    progress: ProgressCallback | None = None,
    params: TabuParams | None = None,
) -> Result:
    """Solve a CVRPTW instance with Hybrid Quantum Tabu Search.

    Parameters
    ----------
    instance
        Problem data.
    stop
        Stopping criterion (built fresh for this run). A :class:`hqts.pipeline.stop.MaxRuntime`
        covers construction, tabu search, routing and repair.
    seed
        Seed of the run's single ``numpy.random.Generator``.
    router
        Routing-phase strategy; default :class:`hqts.routing.classical.ClassicalRouter`.
    initial
        Warm start. A feasible start is never returned worse; an infeasible one (missing
        customers, too many routes, late or overloaded routes) is repaired by the search.
    progress
        Called after every chunk of iterations with a :class:`Progress`.
    params
        Tabu-search parameters.

    Returns
    -------
    Result
        The best feasible solution found (checked by :func:`hqts.check.evaluation.check_solution`),
        or the least infeasible one if none was found. Ctrl-C ends the search early and still
        returns the best solution (``interrupted=True``).

    References
    ----------
    Paper §IV (assignment and routing phases, Algorithm 1).

    Notes
    -----
    On a fleet instance (``instance.fleet``, issue 28) the search is
    :class:`hqts.search.fleet_engine.FleetEngine`; ``initial`` is then vehicle-aligned
    (``initial[k]``: the clients of vehicle ``k``, empty for an unused one, as a vehicle-aligned
    ``.sol``), the result's ``distance`` is the fleet objective and ``vehicles`` names the
    vehicle of each route.
    """
    rng = np.random.default_rng(seed)
    router = router or ClassicalRouter()
    params = params or TabuParams()
    if instance.visits is not None and not instance.visits.is_trivial:
        # Prizes and groups (issue 29): the fleet search with the optional moves.
        from hqts.pipeline.solver_visits import search_instance, visits_result
        from hqts.search.visits_engine import VisitsEngine

        inner = search_instance(instance)
        done = _solve_fleet(inner, stop, rng, seed, router, initial, progress, params, VisitsEngine)
        return visits_result(instance, done)
    if instance.fleet is not None:
        return _solve_fleet(instance, stop, rng, seed, router, initial, progress, params)
    stop.start()
    t_run = time.perf_counter()
    phase = RoutingPhase(instance, router, rng)
    stats = phase.stats
    history: list[tuple[float, int, float]] = []
    interrupted = False
    engine: SearchEngine | None = None
    start_routes: list[list[int]] = []
    try:
        t0 = time.perf_counter()
        start_routes = _start_routes(instance, initial)
        # The start is the run's first answer (an interrupt from here on returns it), so
        # it enters the history before the search is built, which at 5,000 customers
        # takes longer than the construction.
        start = check_solution(instance, start_routes)
        if start.feasible:
            history.append((time.perf_counter() - t_run, 0, start.cost))
        engine = _build_engine(instance, start_routes, params, rng, stop)
        stats.construction_s = time.perf_counter() - t0
        if engine is not None:
            if engine.best_distance < (start.cost if start.feasible else math.inf):
                history.append((time.perf_counter() - t_run, 0, engine.best_distance))
            _search(engine, stop, phase, history, progress, t_run)
    except KeyboardInterrupt:
        interrupted = True
        log.warning("interrupted: returning the best solution found so far")
    finally:
        phase.finish()  # remote problems still pending are cancelled and counted
    if engine is not None:
        stats.trajectories = engine.trajectories
        stats.swap_star_moves = engine.swap_star_moves
        stats.crossovers = engine.crossovers
    routes = _final_routes(engine, start_routes)
    report = check_solution(instance, routes)  # the independent checker has the last word
    return Result(
        instance.name, routes, report.cost, report.feasible,
        runtime_s=time.perf_counter() - t_run,
        iterations=0 if engine is None else engine.iteration, seed=seed,
        router=getattr(router, "name", type(router).__name__), stats=stats, history=history,
        interrupted=interrupted,
    )  # fmt: skip


def _solve_fleet(
    instance: Instance,
    stop: StoppingCriterion,
    rng: np.random.Generator,
    seed: int,
    router: Router,
    initial: Sequence[Sequence[int]] | None,
    progress: ProgressCallback | None,
    params: TabuParams,
    engine_type: type[FleetEngine] | None = None,
) -> Result:
    """:func:`solve` on a fleet instance (see its notes); ``engine_type``: the search
    (default :class:`hqts.search.fleet_engine.FleetEngine`)."""
    from hqts.check.fleet import check_fleet_solution
    from hqts.search.fleet_engine import FleetEngine

    stop.start()
    t_run = time.perf_counter()
    phase = RoutingPhase(instance, router, rng)  # each route for its own vehicle
    history: list[tuple[float, int, float]] = []
    interrupted = False
    engine: FleetEngine | None = None
    try:
        t0 = time.perf_counter()
        engine = (engine_type or FleetEngine)(instance, params, rng, initial)
        phase.stats.construction_s = time.perf_counter() - t0
        if math.isfinite(engine.best_distance):
            history.append((time.perf_counter() - t_run, 0, engine.best_distance))
        _search(engine, stop, phase, history, progress, t_run)
    except KeyboardInterrupt:
        interrupted = True
        log.warning("interrupted: returning the best solution found so far")
    finally:
        phase.finish()
    slots: list[tuple[int, tuple[int, ...]]] = []
    if engine is not None:
        feasible = math.isfinite(engine.best_distance)
        slots = engine.best_slots() if feasible else engine.current_slots()
    aligned: list[tuple[int, ...]] = [() for _ in range(instance.fleet.num_vehicles)]  # type: ignore[union-attr]
    for vehicle, route in slots:
        aligned[vehicle] = route
    report = check_fleet_solution(instance, aligned)  # the independent checker decides
    return Result(
        instance.name, tuple(r for _, r in slots), report.cost, report.feasible,
        runtime_s=time.perf_counter() - t_run,
        iterations=0 if engine is None else engine.iteration, seed=seed,
        router=getattr(router, "name", type(router).__name__), stats=phase.stats,
        history=history, interrupted=interrupted, vehicles=tuple(v for v, _ in slots),
    )  # fmt: skip


def _start_routes(instance: Instance, initial: Sequence[Sequence[int]] | None) -> list[list[int]]:
    """The warm start or the Clarke-Wright savings solution, fitted to the fleet."""
    if initial is not None:
        return fit_to_fleet(instance, normalize_routes(initial))
    return fit_to_fleet(instance, clarke_wright(instance))


def _search(
    engine: SearchEngine,
    stop: StoppingCriterion,
    phase: RoutingPhase,
    history: list[tuple[float, int, float]],
    progress: ProgressCallback | None,
    t_run: float,
) -> None:
    """Alternate chunks of tabu iterations and routing phases until ``stop`` says so.

    Under a time limit, a chunk is not started when the time left is shorter than the last
    full chunk took: its iterations cannot be stopped midway, and at 5,000 customers a
    chunk takes about 0.15 s, more with a restart in it, which would otherwise come on top
    of the limit.
    """
    stats = phase.stats
    last_report = -math.inf
    chunk_s = 0.0  # how long the last full chunk of ROUTING_EVERY iterations took
    while True:
        budget = iteration_budget(stop, ROUTING_EVERY)
        left = stop.remaining_s()
        if budget <= 0 or left <= 0 or left < chunk_s:
            return
        # Chunks end at fixed iteration counts, where the routing phase runs: a run
        # with an iteration limit is the same whatever the machine's speed.
        n_it = min(ROUTING_EVERY - engine.iteration % ROUTING_EVERY, budget)
        t1 = time.perf_counter()
        improvements = engine.run(n_it)
        took = time.perf_counter() - t1
        stats.tabu_s += took
        if n_it == ROUTING_EVERY:
            chunk_s = took
        done = False
        for _ in range(n_it):
            if stop(engine.best_distance):
                done = True
        if improvements:
            phase.improve(engine, max(0.0, stop.remaining_s()))
            history.append((time.perf_counter() - t_run, engine.iteration, engine.best_distance))
        elif phase.poll(engine, max(0.0, stop.remaining_s())):  # remote answers, more routes
            history.append((time.perf_counter() - t_run, engine.iteration, engine.best_distance))
        now = time.perf_counter()
        if progress is not None and (done or now - last_report >= PROGRESS_SECONDS):
            last_report = now
            best = engine.best_distance
            n_routes = len(engine.best_routes)
            progress(Progress(engine.iteration, now - t_run, best, n_routes, math.isfinite(best)))
        if done:
            return


def _final_routes(engine: SearchEngine | None, start_routes: list[list[int]]) -> Routes:
    """The best feasible solution, else where the search is, else the start."""
    if engine is not None and math.isfinite(engine.best_distance):
        return normalize_routes(engine.best_routes)
    if engine is not None:
        return normalize_routes(engine.current_routes())
    return normalize_routes(start_routes)
