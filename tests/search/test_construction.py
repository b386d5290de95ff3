"""Clarke–Wright on near pairs, compiled cheapest insertion, and the route slots' width.

No timings here (``benchmarks/scaling.py`` measures those): the sparse savings keep every
customer once and the windows and capacity, and equal the all-pairs savings when every pair
is a neighbour pair; the compiled insertion makes the choices of trying every position.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hqts.check.evaluation import check_solution
from hqts.model.generator import generate_instance
from hqts.model.instance import Instance
from hqts.search.construction import (
    cheapest_insertion,
    clarke_wright,
    max_route_length,
    relaxed_cost,
    savings_pairs,
)
from hqts.search.state import SearchState


def _generated(n: int, seed: int = 7) -> Instance:
    rng = np.random.default_rng(seed)
    return generate_instance(n, "mixed", "tight", rng=rng, name=f"G{n}").instance


def _customers_once(instance: Instance, routes: object) -> None:
    seen = sorted(c for r in routes for c in r)  # type: ignore[attr-defined]
    assert seen == list(range(1, instance.num_customers + 1))


@pytest.mark.parametrize("k", [1, 5, 40])
def test_sparse_savings_keep_every_customer_once_and_windows_and_capacity(
    hundred: Instance, k: int
) -> None:
    routes = clarke_wright(hundred, neighbours=k)
    _customers_once(hundred, routes)
    report = check_solution(hundred, routes)
    # Only the fleet size may be broken (the pipeline's fit_to_fleet handles that).
    assert all("vehicles" in v or "routes" in v for v in report.violations), report.violations


def test_savings_of_all_neighbours_equal_all_pairs(small: Instance) -> None:
    n = small.num_customers
    full = savings_pairs(small, None)
    for k in (n - 1, n, n + 5):
        for a, b in zip(full, savings_pairs(small, k), strict=True):
            assert np.array_equal(a, b)
    assert clarke_wright(small, neighbours=n) == clarke_wright(small, neighbours=None)
    # The default is all pairs at this size.
    assert clarke_wright(small) == clarke_wright(small, neighbours=None)


def test_savings_are_directed_and_sorted(small: Instance) -> None:
    i, j, s = savings_pairs(small, 10)
    d = small.distance
    assert np.array_equal(s, d[i, 0] + d[0, j] - d[i, j])
    assert (s > 0).all() and (np.diff(s) <= 0).all()
    assert (i != j).all() and (i >= 1).all() and (j >= 1).all()
    # Every unordered pair appears in both directions (positive savings are symmetric here).
    pairs = set(zip(i.tolist(), j.tolist(), strict=True))
    assert all((b, a) in pairs for a, b in pairs)


def test_sparse_savings_on_an_asymmetric_matrix_use_each_direction() -> None:
    inst = _generated(30)
    d = np.array(inst.distance)
    d[1:, 1:] += np.triu(np.full((30, 30), 0.5), k=1)  # i -> j dearer than j -> i for i < j
    asym = Instance(
        name="asym", coords=inst.coords, demand=inst.demand, ready=inst.ready, due=inst.due,
        service=inst.service, capacity=inst.capacity, num_vehicles=inst.num_vehicles,
        distance=d,
    )  # fmt: skip
    i, j, s = savings_pairs(asym, 29)
    assert np.array_equal(s, d[i, 0] + d[0, j] - d[i, j])
    routes = clarke_wright(asym, neighbours=8)
    _customers_once(asym, routes)


def test_compiled_cheapest_insertion_matches_trying_every_position(hundred: Instance) -> None:
    base = [list(r) for r in clarke_wright(hundred)]
    removed = [c for r in base[:3] for c in r]
    routes = [list(r) for r in base[3:]]
    expected = [list(r) for r in routes]
    for c in removed:  # the reference: relaxed_cost at every position, first minimum wins
        best = (math.inf, -1, -1)
        for k, seq in enumerate(expected):
            b = relaxed_cost(hundred, seq)
            for pos in range(len(seq) + 1):
                cost = relaxed_cost(hundred, seq[:pos] + [c] + seq[pos:]) - b
                if cost < best[0]:
                    best = (cost, k, pos)
        expected[best[1]].insert(best[2], c)
    cheapest_insertion(hundred, routes, removed)
    assert routes == expected


def test_route_slots_are_narrow_only_on_large_instances() -> None:
    small = _generated(200)
    assert max_route_length(small) == small.num_customers
    big = _generated(1200, seed=2)
    width = max_route_length(big)
    assert 64 <= width < big.num_customers
    routes = clarke_wright(big)
    assert max(len(r) for r in routes) <= width  # feasible routes always fit
    state = SearchState.from_routes(big, routes, max(big.num_vehicles, len(routes)))
    assert state.routes.shape[1] == width + 2
    with pytest.raises(ValueError):
        SearchState.from_routes(big, [list(range(1, width + 2))], 2)


def test_no_search_is_built_when_construction_used_up_the_limit(hundred: Instance) -> None:
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxRuntime

    res = solve(hundred, MaxRuntime(0.0), seed=1)
    assert res.iterations == 0
    _customers_once(hundred, res.routes)
    if res.feasible:
        assert res.history[0][1] == 0 and res.history[0][2] == res.distance
