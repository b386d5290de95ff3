"""Route elimination (hqts.search.routemin): it removes routes that can go, keeps every
customer once, restores the solution when a route cannot go, and keeps runs reproducible."""

from __future__ import annotations

import numpy as np
import pytest

from hqts.check.evaluation import check_solution
from hqts.model.generator import generate_instance
from hqts.model.instance import Instance
from hqts.model.segments import problem_of
from hqts.pipeline.solver import solve
from hqts.pipeline.stop import MaxIterations
from hqts.search.routemin import RouteElimination, remove_route
from hqts.search.state import SearchState
from hqts.search.tabu import TabuEngine, TabuParams


def _used(st: SearchState) -> list[tuple[int, ...]]:
    return [r for r in st.route_list() if r]


def _all_once(inst: Instance, routes: list[tuple[int, ...]]) -> bool:
    return sorted(c for r in routes for c in r) == list(range(1, inst.num_customers + 1))


@pytest.fixture(scope="module")
def loose() -> Instance:
    """30 customers with loose windows and 30 vehicles: a route per customer is feasible, and
    far too many."""
    g = generate_instance(30, rng=np.random.default_rng(7), windows="loose").instance
    return Instance(
        name="loose30", coords=g.coords, demand=g.demand, ready=g.ready, due=g.due,
        service=g.service, capacity=g.capacity, num_vehicles=g.num_customers,
    )  # fmt: skip


def test_one_customer_per_route_loses_routes_and_keeps_every_customer(loose: Instance) -> None:
    singles = [[c] for c in range(1, loose.num_customers + 1)]
    st = SearchState.from_routes(loose, singles, len(singles))
    before = check_solution(loose, singles)
    assert before.feasible
    removed = RouteElimination()(st, loose, np.random.default_rng(0))
    after = _used(st)
    assert removed > 0 and len(after) == len(singles) - removed
    assert _all_once(loose, after)
    rep = check_solution(loose, after)
    assert rep.feasible and rep.distance <= before.distance + 1e-9
    # The segment data were kept up to date: the state's totals agree with the checker.
    assert abs(st.totals(loose.capacity)[0] - rep.distance) < 1e-6


def test_a_removal_that_is_refused_leaves_the_solution_as_it_was(small: Instance) -> None:
    # A tolerance of -1 asks for a shorter-by-100 % solution: every removal is undone, after
    # its customers were inserted elsewhere (or one of them found no feasible position).
    singles = [[c] for c in range(1, small.num_customers + 1)]
    st = SearchState.from_routes(small, singles, len(singles))
    ref = st.copy()
    problem, sol = problem_of(small), st.arrays()
    for r in range(len(singles)):
        assert not remove_route(problem, sol, r, -1.0, np.zeros((small.num_nodes, 0), np.int64))
        np.testing.assert_array_equal(st.routes, ref.routes)
        np.testing.assert_array_equal(st.rlen, ref.rlen)
        np.testing.assert_array_equal(st.route_of, ref.route_of)
        for q in range(len(singles)):
            m = int(st.rlen[q]) + 2
            np.testing.assert_allclose(st.fw[q, :m], ref.fw[q, :m])
            np.testing.assert_allclose(st.bw[q, :m], ref.bw[q, :m])


def test_the_engine_starts_from_fewer_routes_unless_switched_off(loose: Instance) -> None:
    singles = [tuple([c]) for c in range(1, loose.num_customers + 1)]
    slots = len(singles)
    on = TabuEngine(loose, singles, TabuParams(), np.random.default_rng(3), slots)
    off = TabuEngine(
        loose, singles, TabuParams(route_elimination=False), np.random.default_rng(3), slots
    )
    assert on.routes_eliminated > 0
    assert len(on.best_routes) == len(singles) - on.routes_eliminated
    assert _all_once(loose, on.best_routes)
    assert check_solution(loose, on.best_routes).distance < off.best_distance
    assert off.routes_eliminated == 0 and len(off.best_routes) == len(singles)
    # The routing phase hears of the new best at the first run() call.
    assert on.run(1) >= 1


def test_solve_with_route_elimination_is_reproducible(hundred: Instance) -> None:
    start = [[c] for c in range(1, hundred.num_customers + 1)][: hundred.num_vehicles]
    runs = [solve(hundred, MaxIterations(600), seed=11, initial=start) for _ in range(2)]
    assert runs[0].routes == runs[1].routes and runs[0].distance == runs[1].distance
    assert runs[0].feasible
    assert _all_once(hundred, [tuple(r) for r in runs[0].routes])


def test_with_neighbour_lists_a_customer_goes_only_into_a_neighbours_route(loose: Instance) -> None:
    from hqts.search.state import granular_neighbours

    singles = [[c] for c in range(1, loose.num_customers + 1)]
    nbrs = granular_neighbours(loose, 1)  # each customer's single most related one
    problem = problem_of(loose)
    moved = 0
    for c in range(1, loose.num_customers + 1):
        st = SearchState.from_routes(loose, singles, len(singles))
        sol = st.arrays()
        v = int(nbrs[c, 0])
        assert remove_route(problem, sol, c - 1, 0.0, nbrs) or st.rlen[c - 1] == 1
        if st.rlen[c - 1] == 0:  # removed: c is now on v's route, the only one it may join
            moved += 1
            assert st.route_of[c] == st.route_of[v] == v - 1
            assert _all_once(loose, _used(st))
    assert moved > 0
