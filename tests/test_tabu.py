"""The tabu engine on its own: moves keep the solution whole, restarts dissolve routes."""

from __future__ import annotations

import numpy as np

from hqts.construction import clarke_wright
from hqts.evaluation import check_solution
from hqts.instance import Instance
from hqts.search.state import granular_neighbours
from hqts.search.tabu import TabuEngine, TabuParams


def _all_once(inst: Instance, routes: list[tuple[int, ...]]) -> bool:
    return sorted(c for r in routes for c in r) == list(range(1, inst.num_customers + 1))


def test_iterations_keep_every_customer_once_and_state_consistent(tiny_instance: Instance) -> None:
    eng = TabuEngine(
        tiny_instance, list(clarke_wright(tiny_instance)), TabuParams(), np.random.default_rng(0),
        tiny_instance.num_vehicles,
    )  # fmt: skip
    for _ in range(20):
        eng.run(7)
        routes = [r for r in eng.state.route_list() if r]
        assert _all_once(tiny_instance, routes)
        # Segment totals agree with the independent checker.
        dist, _, _ = eng.state.totals(tiny_instance.capacity)
        assert abs(dist - check_solution(tiny_instance, routes).distance) < 1e-6
    assert check_solution(tiny_instance, eng.best_routes).feasible


def test_dissolving_a_route_removes_it_and_keeps_customers(r101_small: Instance) -> None:
    routes = list(clarke_wright(r101_small))
    eng = TabuEngine(r101_small, routes, TabuParams(), np.random.default_rng(1), 25)
    before = int((eng.state.rlen > 0).sum())
    eng._dissolve_route()
    after = [r for r in eng.state.route_list() if r]
    assert len(after) == before - 1
    assert _all_once(r101_small, after)


def test_granular_neighbours_are_customers_and_never_self(r101_small: Instance) -> None:
    nb = granular_neighbours(r101_small, 10)
    assert nb.shape == (r101_small.num_nodes, 10)
    for u in range(1, r101_small.num_nodes):
        assert u not in nb[u] and 0 not in nb[u]


def test_a_run_does_not_depend_on_how_it_is_chunked(r101_small: Instance) -> None:
    # Restarts every 120 iterations without a new best, so that the 900 iterations cross
    # several of them; before, restarts and tenure draws moved with the chunk boundaries.
    params = TabuParams(restart_after=120)
    routes = list(clarke_wright(r101_small))
    whole = TabuEngine(r101_small, routes, params, np.random.default_rng(4), 25)
    whole.run(900)
    parts = TabuEngine(r101_small, routes, params, np.random.default_rng(4), 25)
    for n in (1, 7, 100, 333, 13, 446):
        parts.run(n)
        # A restart is never left pending at the end of a chunk.
        assert parts.iteration - parts.last_improvement < parts.restart_after
    assert whole.restarts >= 3
    assert parts.iteration == whole.iteration == 900
    assert parts.restarts == whole.restarts
    assert parts.state.route_list() == whole.state.route_list()
    assert parts.best.route_list() == whole.best.route_list()
    assert np.array_equal(parts.best_cost, whole.best_cost)
    assert np.array_equal(parts.weights, whole.weights)
