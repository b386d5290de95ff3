"""The HQTS pipeline: feasibility, reproducibility, warm starts, interruption, routers."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from hqts.check.evaluation import check_solution
from hqts.io import SolutionFile
from hqts.model.instance import Instance
from hqts.pipeline.solver import Progress, RoutingPhase, fit_to_fleet, solve
from hqts.pipeline.stop import MaxIterations, MaxRuntime, NoImprovement
from hqts.routing.classical import ClassicalRouter
from hqts.routing.protocol import RouteResult
from hqts.search.tabu import TabuParams
from tests._fleet import (
    ACROSS,
    CLIENTS,
    HOME,
    OPEN,
    TIGHT,
    best_route,
    feasible_order,
    fleet_instance,
    with_type,
)
from tests._fleet import cost as fleet_cost
from tests._fleet import report as fleet_report


def test_result_is_checked_and_complete(small: Instance) -> None:
    res = solve(small, MaxIterations(300), seed=1)
    rep = check_solution(small, res.routes)
    assert res.feasible and rep.feasible
    assert abs(res.distance - rep.distance) < 1e-9
    assert sorted(c for r in res.routes for c in r) == list(range(1, 41))
    assert res.iterations == 300


def test_same_seed_same_routes(small: Instance) -> None:
    a = solve(small, MaxIterations(400), seed=7)
    b = solve(small, MaxIterations(400), seed=7)
    assert a.routes == b.routes and a.distance == b.distance


def test_an_iteration_limited_run_is_reproducible_through_restarts(hundred: Instance) -> None:
    # 3000 iterations of the 100 customers cross several restarts (every 500 iterations
    # without a new best) and routing phases; the trajectory, not only the end, repeats.
    runs = [solve(hundred, MaxIterations(3000), seed=3) for _ in range(2)]
    assert runs[0].routes == runs[1].routes
    assert [h[1:] for h in runs[0].history] == [h[1:] for h in runs[1].history]
    assert runs[0].stats.router_calls == runs[1].stats.router_calls > 0


def test_an_iteration_limited_run_is_reproducible_with_challengers(hundred: Instance) -> None:
    # A stall of one short restart interval starts and replaces challengers often.
    params = TabuParams(stall_restarts=1, restart_after=150)
    runs = [solve(hundred, MaxIterations(4000), seed=2, params=params) for _ in range(2)]
    assert runs[0].routes == runs[1].routes
    assert [h[1:] for h in runs[0].history] == [h[1:] for h in runs[1].history]
    assert runs[0].feasible and runs[0].iterations == 4000
    assert runs[0].stats.trajectories == runs[1].stats.trajectories >= 3


def test_tabu_improves_on_construction(small: Instance) -> None:
    from hqts.search.construction import clarke_wright

    start = check_solution(small, clarke_wright(small))
    res = solve(small, MaxIterations(500), seed=0)
    assert res.distance < start.distance


def test_feasible_warm_start_is_never_made_worse(
    hundred: Instance, hundred_plan: SolutionFile
) -> None:
    res = solve(hundred, MaxIterations(200), seed=3, initial=hundred_plan.routes)
    assert res.feasible
    assert res.distance <= check_solution(hundred, hundred_plan.routes).distance + 1e-9


def test_infeasible_warm_start_is_repaired(hundred: Instance, hundred_plan: SolutionFile) -> None:
    bks = hundred_plan.routes
    # Drop customers, merge two routes into a late one, and exceed the fleet.
    broken = [list(bks[0]) + list(bks[1]), *[[c] for c in bks[2]], *map(list, bks[3:])]
    broken[-1] = broken[-1][1:]
    assert not check_solution(hundred, broken).feasible
    res = solve(hundred, MaxIterations(3000), seed=0, initial=broken)
    assert res.feasible, check_solution(hundred, res.routes).violations


def test_fit_to_fleet_respects_vehicle_limit(hundred: Instance) -> None:
    singles = [[c] for c in range(1, 101)]
    fitted = fit_to_fleet(hundred, singles)
    assert len(fitted) <= hundred.num_vehicles
    assert sorted(c for r in fitted for c in r) == list(range(1, 101))


def test_time_limit_is_held(hundred: Instance) -> None:
    solve(hundred, MaxIterations(5), seed=0)  # compile outside the timed run
    res = solve(hundred, MaxRuntime(1.0), seed=0)
    assert res.runtime_s < 1.5
    assert res.feasible


def test_interrupt_returns_best_so_far(small: Instance) -> None:
    calls = {"n": 0}

    def progress(p: Progress) -> None:
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt

    res = solve(small, NoImprovement(10**9), seed=0, progress=progress)
    assert res.interrupted
    assert res.feasible and len(res.routes) > 0


class ReversingRouter:
    """A deliberately bad router: returns the stops reversed, which often breaks windows."""

    name = "reverse"

    def route(
        self,
        instance: Instance,
        stops: Sequence[int],
        rng: np.random.Generator,
        time_limit_s: float | None = None,
    ) -> RouteResult:
        return RouteResult(tuple(reversed(stops)), self.name, 0.0, None, "reverse")


def test_router_is_a_strategy_and_repairs_are_counted(small: Instance) -> None:
    res = solve(small, MaxIterations(300), seed=0, router=ReversingRouter())
    st = res.stats
    assert res.router == "reverse"
    assert st.router_calls == len(st.calls) > 0
    assert sum(st.repairs.values()) == st.router_calls
    # Reversed routes of a tight-window instance break windows: Fix-Route must have run.
    assert st.repairs["feasible"] < st.router_calls
    assert all(c["router"] == "reverse" for c in st.calls)
    assert res.feasible


# --- asymmetric data, travel time != distance ------------------------------------------------


@pytest.mark.parametrize(
    ("n", "objective_name", "router"),
    [(50, "distance", "classical"), (50, "duration", "cqm"), (200, "distance", "classical")],
)
def test_every_solution_written_on_asymmetric_data_passes_a_re_simulation(
    tmp_path: Path, n: int, objective_name: str, router: str
) -> None:
    from hqts.io import read_solution, write_solution
    from hqts.pipeline.stop import MaxIterations
    from hqts.routing.registry import make_router
    from tests._asym import asymmetric_instance, objective, simulate

    inst = asymmetric_instance(n, seed=n, objective=objective_name)
    res = solve(inst, MaxIterations(1500), seed=3, router=make_router(router))
    path = tmp_path / "asym.sol"
    write_solution(path, res.routes, res.distance)
    written = read_solution(path)
    sim = simulate(inst, written.routes)
    assert sim.feasible
    assert len(written.routes) <= inst.num_vehicles
    assert objective(inst, sim) == pytest.approx(res.distance, abs=1e-6)
    assert written.cost == pytest.approx(res.distance, abs=1e-3)
    if router == "cqm":
        assert res.stats.router_calls > 0


class _SlowEngine:
    """A search engine whose every chunk takes 0.3 s and finds nothing: how a large
    instance's chunks look to the time limit."""

    iteration = 0
    best_distance = 1.0
    best_routes: list[tuple[int, ...]] = []
    trajectories = 1

    def run(self, iterations: int) -> int:
        import time

        time.sleep(0.3)
        self.iteration += iterations
        return 0


def test_a_timed_search_does_not_start_a_chunk_it_cannot_finish(small: Instance) -> None:
    import time

    from hqts.pipeline.solver import RoutingPhase, _search
    from hqts.routing.classical import ClassicalRouter

    stop = MaxRuntime(1.0)
    stop.start()
    t0 = time.perf_counter()
    engine = _SlowEngine()
    phase = RoutingPhase(small, ClassicalRouter(), np.random.default_rng(0))
    _search(engine, stop, phase, [], None, t0)  # type: ignore[arg-type]
    # Chunks end at 0.3, 0.6 and 0.9 s; a fourth would end at 1.2 s, past the limit.
    assert engine.iteration == 300
    assert time.perf_counter() - t0 < 1.15  # the fourth chunk did not run (+ slack)


def test_a_feasible_start_is_the_first_entry_of_the_history(small: Instance) -> None:
    # The start is the run's answer from the moment it exists (an interrupt returns it),
    # before the search is built; every later entry is a strictly shorter solution.
    from hqts.search.construction import clarke_wright

    start = check_solution(small, fit_to_fleet(small, clarke_wright(small)))
    assert start.feasible
    res = solve(small, MaxIterations(300), seed=1)
    assert res.history[0][1:] == (0, start.cost)
    times = [t for t, _, _ in res.history]
    dists = [d for _, _, d in res.history]
    assert times == sorted(times)
    assert all(b < a for a, b in zip(dists, dists[1:], strict=False))
    assert dists[-1] == pytest.approx(res.distance)


# --- the routing phase on a fleet: slot k is vehicle k -------------------------------------


class _FleetEngine:
    """The part of a search engine the routing phase uses: slot ``k`` is vehicle ``k``."""

    def __init__(self, routes: dict[int, tuple[int, ...]]) -> None:
        self.routes = dict(routes)
        self.replaced: list[int] = []

    def best_slots(self) -> list[tuple[int, tuple[int, ...]]]:
        return [(k, r) for k, r in sorted(self.routes.items()) if r]

    def replace_best_route(self, slot: int, customers: tuple[int, ...]) -> None:
        self.routes[slot] = tuple(customers)
        self.replaced.append(slot)


class _SpyRouter:
    """The classical router, recording the vehicle of each call; ``blind`` ignores it."""

    name = "spy"

    def __init__(self, blind: bool = False) -> None:
        self.vehicles: list[int | None] = []
        self.blind = blind

    def route(self, instance, stops, rng, time_limit_s=None, vehicle=None):  # type: ignore[no-untyped-def]
        self.vehicles.append(vehicle)
        if self.blind:  # today's call: the round trip from depot 0
            return ClassicalRouter().route(instance, stops, rng, time_limit_s)
        return ClassicalRouter().route(instance, stops, rng, time_limit_s, vehicle=vehicle)


def test_fleet_routing_phase_routes_each_slot_for_its_vehicle() -> None:
    inst = fleet_instance()
    sets = {ACROSS: (2, 3, 4), OPEN: (5, 6, 7)}
    engine = _FleetEngine({k: feasible_order(inst, k, s) for k, s in sets.items()})
    router = _SpyRouter()
    phase = RoutingPhase(inst, router, np.random.default_rng(0))
    assert phase.improve(engine, 60.0) == 2  # type: ignore[arg-type]
    assert sorted(router.vehicles) == [ACROSS, OPEN]
    for k, s in sets.items():
        best = best_route(inst, k, s)
        assert best is not None and fleet_cost(inst, k, engine.routes[k]) == pytest.approx(
            best.cost
        )
        assert phase.cache.has(s, k)  # one vehicle per type here: the type is k
    assert [c["vehicle"] for c in phase.stats.calls] == [ACROSS, OPEN]


def test_fleet_routing_phase_never_takes_a_route_its_vehicle_cannot_drive() -> None:
    """A router blind to the vehicle sends back the depot-0 round trip's best order, which
    breaks TIGHT's maximum duration: Fix-Route and the comparison judge by the vehicle, so
    the engine keeps a feasible route (today's judgement, by distance and depot 0's horizon,
    would take the shorter, infeasible one)."""
    inst = fleet_instance()
    start = feasible_order(inst, TIGHT, CLIENTS)
    engine = _FleetEngine({TIGHT: start})
    phase = RoutingPhase(inst, _SpyRouter(blind=True), np.random.default_rng(0))
    phase.improve(engine, 60.0)  # type: ignore[arg-type]
    assert fleet_report(inst, TIGHT, engine.routes[TIGHT]).feasible
    assert fleet_cost(inst, TIGHT, engine.routes[TIGHT]) <= fleet_cost(inst, TIGHT, start)


def test_fleet_routing_phase_shares_the_cache_within_a_type_only() -> None:
    inst = with_type(fleet_instance(), **{str(HOME): {"num_available": 2}})  # vehicles 0, 1
    stops = (2, 3, 4)
    order = feasible_order(inst, 0, stops)
    engine = _FleetEngine({0: order, 1: order, 2: order})  # vehicle 2 is of type ACROSS
    router = _SpyRouter()
    phase = RoutingPhase(inst, router, np.random.default_rng(0))
    phase.improve(engine, 60.0)  # type: ignore[arg-type]
    assert router.vehicles == [0, 2]  # vehicle 1 shares vehicle 0's entry
    assert phase.stats.cache_hits == 1 and len(phase.cache) == 2


def test_fleet_routing_phase_sends_each_vehicle_with_its_route_when_concurrent() -> None:
    """The remote path (the leap-sim latency double: HiGHS behind a delay, SIMULATED): the
    routes go at once, each with its vehicle, and each answer goes back to a slot of its
    vehicle's type.

    HiGHS gets the simulated latency as its time limit, so the latency here is 1 s, not
    the 0.05 s that left HiGHS short of TIGHT's optimum one run in six."""
    from hqts.routing.cqm_router import CQMRouter

    inst = fleet_instance()
    sets = {ACROSS: (2, 3, 4), OPEN: (5, 6, 7), TIGHT: CLIENTS}
    engine = _FleetEngine({k: feasible_order(inst, k, s) for k, s in sets.items()})
    router = CQMRouter(sampler="leap-sim", sim_latency_s=1.0, mode="concurrent", time_limit_s=20)
    phase = RoutingPhase(inst, router, np.random.default_rng(0))
    assert phase.dispatcher is not None
    phase.improve(engine, 60.0)  # type: ignore[arg-type]
    assert sorted(int(c["vehicle"]) for c in phase.stats.calls) == sorted(sets)  # type: ignore[call-overload]
    for k, s in sets.items():
        best = best_route(inst, k, s)
        assert best is not None
        assert fleet_cost(inst, k, engine.routes[k]) == pytest.approx(best.cost)
