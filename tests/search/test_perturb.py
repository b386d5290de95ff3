"""Ruin and recreate: string removal takes consecutive customers, reinsertion is cheapest."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hqts.check.evaluation import check_solution
from hqts.io import SolutionFile
from hqts.model.instance import Instance
from hqts.search.construction import clarke_wright
from hqts.search.perturb import AdaptiveChoice, closest_customers, recreate, string_removal
from hqts.search.state import SearchState
from hqts.search.tabu import TabuEngine, TabuParams


def _customers(state: SearchState) -> list[int]:
    return sorted(c for r in state.route_list() for c in r)


def _consistent(state: SearchState) -> None:
    for r, route in enumerate(state.route_list()):
        for p, c in enumerate(route, start=1):
            assert state.route_of[c] == r and state.pos_of[c] == p


@pytest.mark.parametrize("seed", range(5))
def test_string_removal_takes_consecutive_customers_near_one_seed(
    hundred: Instance, hundred_plan: SolutionFile, seed: int
) -> None:
    state = SearchState.from_routes(hundred, hundred_plan.routes, hundred.num_vehicles)
    before = state.route_list()
    close = closest_customers(hundred)
    removed = string_removal(state, hundred, np.random.default_rng(seed), close, 10)
    assert removed and len(set(removed)) == len(removed)
    assert sorted(removed + _customers(state)) == list(range(1, hundred.num_nodes))
    _consistent(state)
    # Every route lost at most one string: what it lost is a contiguous piece of it.
    for old, new in zip(before, state.route_list(), strict=True):
        lost = [c for c in old if c in set(removed)]
        if lost:
            k = old.index(lost[0])
            assert list(old[k : k + len(lost)]) == lost
            assert list(new) == list(old[:k]) + list(old[k + len(lost) :])


def test_recreate_puts_every_customer_back_and_keeps_segments_exact(hundred: Instance) -> None:
    routes = list(clarke_wright(hundred))
    state = SearchState.from_routes(hundred, routes, len(routes) + 2)
    rng = np.random.default_rng(3)
    close = closest_customers(hundred)
    for _ in range(10):
        removed = string_removal(state, hundred, rng, close, 20)
        recreate(state, hundred, rng, removed)
        assert _customers(state) == list(range(1, hundred.num_nodes))
        _consistent(state)
        live = [r for r in state.route_list() if r]
        dist, _, _ = state.totals(hundred.capacity)
        assert math.isclose(dist, check_solution(hundred, live).distance, abs_tol=1e-6)


def test_reinsertion_goes_to_the_cheapest_feasible_position(
    hundred: Instance, hundred_plan: SolutionFile
) -> None:
    """Brute force: every customer of the BKS, taken out and put back without blinks."""
    base = [list(r) for r in hundred_plan.routes]
    for c in (1, 12, 27, 50, 63, 99):
        rest = [[x for x in r if x != c] for r in base]
        rest = [r for r in rest if r]
        best = math.inf
        for k, p in itertools.chain.from_iterable(
            ((k, p) for p in range(len(r) + 1)) for k, r in enumerate(rest)
        ):
            cand = [list(r) for r in rest]
            cand[k].insert(p, c)
            rep = check_solution(hundred, cand)
            if rep.feasible:
                best = min(best, rep.distance)
        state = SearchState.from_routes(hundred, rest, hundred.num_vehicles)
        recreate(state, hundred, np.random.default_rng(0), [c], blink=0.0)
        rep = check_solution(hundred, [r for r in state.route_list() if r])
        assert rep.feasible
        # An empty route slot is also allowed; it can only be the answer if it is cheaper.
        alone = check_solution(hundred, [*rest, [c]]).distance
        assert math.isclose(rep.distance, min(best, alone), abs_tol=1e-6)


def test_restart_perturbs_the_best_and_ruin_zero_does_not(small: Instance) -> None:
    routes = list(clarke_wright(small))
    for ruin, changed in ((0.0, False), (15.0, True)):
        eng = TabuEngine(
            # Without the string moves: with them, this seed's walk on the demo stays at 6
            # routes for a 5-vehicle fleet, so there is no feasible best to go back to
            # after 200 iterations (a trajectory-specific fact).
            small, routes,
            TabuParams(ruin=ruin, eliminate_routes=False, route_elimination=False,
                       string_moves=False),
            np.random.default_rng(5), 25,
        )  # fmt: skip
        eng.run(200)
        eng.restart()
        assert _customers(eng.state) == list(range(1, small.num_nodes))
        assert (eng.state.route_list() != eng.best.route_list()) is changed


def test_restart_continues_from_the_walk_when_it_is_within_the_threshold(
    small: Instance,
) -> None:
    routes = list(clarke_wright(small))
    # Without SWAP*, whose descent would change the state after the choice this test checks
    # (tests/search/test_swapstar.py checks the descent at a restart); without the string
    # moves and with the earlier walk within routes, with either of which these 8 restarts
    # never find the walk within the threshold (a trajectory-specific fact).
    params = TabuParams(
        ruin=0.0,
        eliminate_routes=False,
        accept=0.05,
        route_elimination=False,
        swap_star=False,
        string_moves=False,
        intra_descent=False,
    )
    eng = TabuEngine(small, routes, params, np.random.default_rng(2), 25)
    eng.run(300)
    continued = 0
    for _ in range(8):
        eng.restart()
        assert eng._walk_cost[0] == math.inf  # a new walk starts at each restart
        eng.run(60)
        best, walk = eng.best_distance, float(eng._walk_cost[0])
        walk_routes = [r for r in eng.walk.route_list() if r]
        if math.isfinite(walk):
            # The walk is the best feasible solution since the restart, never better
            # than the best one.
            rep = check_solution(small, walk_routes)
            assert rep.feasible and math.isclose(rep.distance, walk, abs_tol=1e-6)
            assert walk >= best - 1e-9
        eng.restart()
        live = [r for r in eng.state.route_list() if r]
        if math.isfinite(walk) and best < walk <= best * 1.05:
            assert live == walk_routes
            continued += 1
        elif math.isfinite(best):
            assert live == [r for r in eng.best.route_list() if r]
        # With no feasible best yet, a restart stays where the search is.
        eng.run(60)
    assert continued > 0


def _dissolve_share(choice: AdaptiveChoice, dissolve_pays: bool, rounds: int, seed: int) -> float:
    rng = np.random.default_rng(seed)
    dissolved = 0
    for _ in range(rounds):
        kind = choice.choose(rng)
        dissolved += kind == AdaptiveChoice.DISSOLVE
        choice.credit((kind == AdaptiveChoice.DISSOLVE) == dissolve_pays)
    return dissolved / rounds


def test_the_restart_dissolves_while_it_pays_and_never_stops_for_good() -> None:
    # Dissolving pays for 300 restarts (a construction with too many routes), then stops
    # paying: the share falls from the cap to the floor, and stays there.
    choice = AdaptiveChoice()
    assert 0.42 < _dissolve_share(choice, True, 300, 1) < 0.58  # the cap is 0.5
    _dissolve_share(choice, False, 300, 2)
    late = _dissolve_share(choice, False, 3000, 3)
    assert 0.035 < late < 0.065  # the floor is 0.05
    assert choice.success < 0.01


def test_a_restart_credits_the_perturbation_it_chose_last(small: Instance) -> None:
    eng = TabuEngine(
        small,
        list(clarke_wright(small)),
        TabuParams(restart_after=50),
        np.random.default_rng(2),
        25,
    )
    kinds = []
    for _ in range(12):
        eng.run(50)
        kinds.append(eng.choice.last)
    assert eng.restarts >= 5
    assert set(kinds[-6:]) <= {AdaptiveChoice.DISSOLVE, AdaptiveChoice.RUIN}
    # A dissolution was credited with its outcome: the rate moved off its start.
    assert AdaptiveChoice.DISSOLVE in kinds and eng.choice.success != 0.5


def test_without_adaptive_dissolution_every_second_restart_dissolves(small: Instance) -> None:
    params = TabuParams(restart_after=50, adaptive_dissolve=False)
    eng = TabuEngine(small, list(clarke_wright(small)), params, np.random.default_rng(2), 25)
    for _ in range(6):
        eng.run(50)
    assert eng.choice.last == -1  # never drawn


@pytest.mark.parametrize(
    "bad", [{"ruin": -1.0}, {"dissolve_every": 0}, {"accept": -0.1}, {"accept": 1.0}]
)
def test_bad_perturbation_parameters_are_refused(bad: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        TabuParams(**bad)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- 1 to 3 customers

_ROUTERS = [
    ("classical", None, None),
    ("cqm", "tsptw-paper", "highs"),
    ("cqm", "tsptw-corrected", "highs"),
    ("cqm", "tsptw-arrival", "highs"),
    ("qubo", None, "anneal"),
]


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize(("router", "formulation", "sampler"), _ROUTERS)
def test_tiny_instances_solve_with_every_router(
    n: int, router: str, formulation: str | None, sampler: str | None
) -> None:
    """Restarts (ruin and recreate, route dissolving) on 1-3 customers, from a bad start.

    Every customer starts on a route of its own, so the search merges routes and the
    routing phase calls the router on the merged ones.
    """
    from hqts.model.generator import generate_instance
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxIterations
    from hqts.routing.registry import make_router

    inst = generate_instance(n, rng=np.random.default_rng(n), windows="loose").instance
    start = [[c] for c in range(1, n + 1)][: inst.num_vehicles]
    res = solve(inst, MaxIterations(400), seed=n, router=make_router(router, formulation, sampler),
                initial=start)  # fmt: skip
    assert res.iterations == 400 and res.feasible
    assert sorted(c for r in res.routes for c in r) == list(range(1, n + 1))
    report = check_solution(inst, res.routes)
    assert report.feasible and report.distance == res.distance
    if n >= 2 and res.num_routes < n:  # routes were merged: the router saw them
        assert res.stats.router_calls + res.stats.cache_hits >= 1


def test_a_lone_customer_has_no_neighbours_and_the_state_stays_consistent() -> None:
    """The depot must not pose as a lone customer's neighbour (route_of[0] is -1)."""
    from hqts.model.generator import generate_instance
    from hqts.search.state import granular_neighbours

    inst = generate_instance(1, rng=np.random.default_rng(0)).instance
    assert granular_neighbours(inst, 20).shape == (2, 0)
    engine = TabuEngine(inst, [(1,)], TabuParams(), np.random.default_rng(0), 2)
    for _ in range(5):
        engine.run(50)
        _consistent(engine.state)
        _consistent(engine.best)
        assert _customers(engine.state) == [1]
