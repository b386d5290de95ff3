"""SWAP* descent (hqts.search.swapstar): exact where windows do not bind, feasible-only and
never longer where they do, and run by the tabu search's restarts."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from hqts.check.evaluation import check_solution, route_distance
from hqts.model.generator import generate_instance
from hqts.model.instance import Instance
from hqts.model.segments import problem_of
from hqts.pipeline.solver import solve
from hqts.pipeline.stop import MaxIterations
from hqts.search.construction import clarke_wright
from hqts.search.state import SearchState, granular_neighbours
from hqts.search.swapstar import swap_star_descent
from hqts.search.tabu import TabuEngine, TabuParams


def _used(st: SearchState) -> list[tuple[int, ...]]:
    return [r for r in st.route_list() if r]


def _descend(inst: Instance, routes: list[list[int]], k: int) -> tuple[SearchState, int, float]:
    st = SearchState.from_routes(inst, routes, len(routes))
    nbrs = granular_neighbours(inst, k)
    moves, gain = swap_star_descent(problem_of(inst), nbrs, st.arrays(), 100)
    return st, int(moves), float(gain)


def _generated(windows: str) -> Instance:
    """60 customers with a fleet large enough for the Clarke–Wright start."""
    rng = np.random.default_rng(12)
    g = generate_instance(60, "clustered", windows, rng=rng).instance  # type: ignore[arg-type]
    return dataclasses.replace(g, num_vehicles=g.num_customers)


@pytest.fixture(scope="module")
def open_windows() -> Instance:
    """20 customers, no binding window, capacity for 6 of them: capacity is the only limit."""
    g = generate_instance(20, rng=np.random.default_rng(3)).instance
    n = g.num_customers
    return Instance(
        name="open20", coords=g.coords, demand=np.r_[0.0, np.ones(n)],
        ready=np.zeros(n + 1), due=np.full(n + 1, 1e7), service=g.service, capacity=6,
        num_vehicles=n,
    )  # fmt: skip


def _improving_exchange(inst: Instance, routes: list[tuple[int, ...]]) -> float:
    """Best distance saved by any exchange, by brute force over every pair and position."""
    best = 0.0
    for a, b in itertools.combinations(range(len(routes)), 2):
        ra, rb = list(routes[a]), list(routes[b])
        old = route_distance(inst, ra) + route_distance(inst, rb)
        for (i, u), (j, v) in itertools.product(enumerate(ra), enumerate(rb)):
            a_wo, b_wo = ra[:i] + ra[i + 1 :], rb[:j] + rb[j + 1 :]
            into_a = min(
                route_distance(inst, a_wo[:p] + [v] + a_wo[p:]) for p in range(len(a_wo) + 1)
            )
            into_b = min(
                route_distance(inst, b_wo[:p] + [u] + b_wo[p:]) for p in range(len(b_wo) + 1)
            )
            best = max(best, old - into_a - into_b)
    return best


def test_without_binding_windows_no_exchange_is_left_that_shortens(open_windows: Instance) -> None:
    inst = open_windows
    # Four routes of five, cut from a random order: far from any local optimum.
    order = np.random.default_rng(5).permutation(np.arange(1, 21)).tolist()
    start = [order[k : k + 5] for k in range(0, 20, 5)]
    assert _improving_exchange(inst, [tuple(r) for r in start]) > 1.0
    st, moves, gain = _descend(inst, start, k=19)  # every customer a neighbour: all pairs
    after = _used(st)
    assert moves > 0
    assert _improving_exchange(inst, after) < 1e-6
    rep = check_solution(inst, after)
    assert rep.feasible
    before = sum(route_distance(inst, r) for r in start)
    assert gain == pytest.approx(before - rep.distance, abs=1e-6)
    # Every route kept its size: an exchange moves one customer each way.
    assert sorted(len(r) for r in after) == [5, 5, 5, 5]


@pytest.mark.parametrize("windows", ["tight", "loose"])
def test_with_windows_the_descent_stays_feasible_and_never_lengthens(windows: str) -> None:
    inst = _generated(windows)
    start = [list(r) for r in clarke_wright(inst)]
    before = check_solution(inst, start)
    assert before.feasible
    st, moves, gain = _descend(inst, start, k=20)
    after = _used(st)
    rep = check_solution(inst, after)
    assert rep.feasible
    assert sorted(c for r in after for c in r) == list(range(1, inst.num_customers + 1))
    assert gain == pytest.approx(before.distance - rep.distance, abs=1e-6)
    assert gain >= 0.0 and (moves == 0) == (gain == 0.0)
    # The segment data were kept up to date: the state's totals agree with the checker.
    assert st.totals(inst.capacity)[0] == pytest.approx(rep.distance, abs=1e-6)


def test_a_clarke_wright_start_is_not_a_swap_star_optimum() -> None:
    # Guards the test above against a descent that never moves.
    inst = _generated("loose")
    _, moves, gain = _descend(inst, [list(r) for r in clarke_wright(inst)], k=20)
    assert moves > 0 and gain > 0.0


@pytest.mark.parametrize("swap_star", [True, False])
def test_a_restart_keeps_the_descent_result_as_the_best(swap_star: bool) -> None:
    inst = _generated("loose")
    start = [list(r) for r in clarke_wright(inst)]
    params = TabuParams(
        swap_star=swap_star, ruin=0.0, eliminate_routes=False, route_elimination=False
    )
    engine = TabuEngine(inst, [tuple(r) for r in start], params, np.random.default_rng(0), 30)
    begin = engine.best_distance
    engine.restart()
    _, moves, gain = _descend(inst, start, k=params.neighbours)
    if swap_star:
        assert engine.swap_star_moves == moves > 0
        assert engine.best_distance == pytest.approx(begin - gain, abs=1e-6)
        assert check_solution(inst, engine.best_routes).distance == pytest.approx(
            engine.best_distance, abs=1e-6
        )
    else:
        assert engine.swap_star_moves == 0 and engine.best_distance == begin


@pytest.mark.parametrize("swap_star", [True, False])
def test_a_run_reports_the_exchanges_its_restarts_applied(swap_star: bool) -> None:
    inst = _generated("loose")
    params = TabuParams(swap_star=swap_star, restart_after=50)
    res = solve(inst, MaxIterations(3000), seed=0, params=params)
    assert res.feasible
    moves = res.stats.to_dict()["swap_star_moves"]
    assert (moves > 0) if swap_star else (moves == 0)
