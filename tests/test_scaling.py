"""Construction and neighbour data without N x N work: sparse savings, top-k lists, slots.

No timings here: the scaling benchmark (``benchmarks/scaling.py``) measures those. These
tests pin down what the fast versions compute: the same lists a full stable sort gives,
savings that equal the all-pairs ones when every pair is a neighbour pair, and starts
that keep every customer once and the windows and capacity.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hqts.construction import (
    cheapest_insertion,
    clarke_wright,
    max_route_length,
    relaxed_cost,
    savings_pairs,
)
from hqts.evaluation import check_solution
from hqts.generator import generate_instance
from hqts.instance import Instance, distance_matrix
from hqts.search.perturb import closest_customers, closest_row
from hqts.search.state import SearchState, granular_neighbours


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


def _stable_topk(values: np.ndarray, k: int) -> np.ndarray:
    return np.argsort(values, axis=1, kind="stable")[:, :k]


def test_neighbour_structures_have_shape_n_by_k_and_match_a_full_sort() -> None:
    inst = _generated(300)
    n1 = inst.num_nodes
    g = granular_neighbours(inst, 20)
    assert g.shape == (n1, 20) and g.dtype == np.int64
    c = closest_customers(inst)
    assert c.shape == (n1, 64)
    # The reference: full N x N relatedness and a stable argsort.
    d, ready, due, service = inst.distance, inst.ready, inst.due, inst.service
    arr = ready[:, None] + service[:, None] + d
    wait = np.maximum(ready[None, :] - (due[:, None] + service[:, None] + d), 0.0)
    warp = np.maximum(arr - due[None, :], 0.0)
    cost = d + 0.2 * wait + 1.0 * warp
    rel = np.minimum(cost, cost.T)
    rel[:, 0] = np.inf
    np.fill_diagonal(rel, np.inf)
    assert np.array_equal(g[1:], _stable_topk(rel[1:], 20))
    dd = np.array(d)
    dd[:, 0] = np.inf
    np.fill_diagonal(dd, np.inf)
    assert np.array_equal(c, _stable_topk(dd, 64))
    for node in (0, 1, 150, 300):
        assert np.array_equal(closest_row(inst, node), _stable_topk(dd[node : node + 1], n1 - 2)[0])


def test_ties_go_to_the_lower_node() -> None:
    # Customers on a ring around the depot: many equal distances.
    angles = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    coords = np.r_[[[0.0, 0.0]], np.c_[10 * np.cos(angles), 10 * np.sin(angles)].round()]
    n = len(coords) - 1
    inst = Instance(
        name="ring", coords=coords, demand=np.r_[0, np.ones(n)], ready=np.zeros(n + 1),
        due=np.full(n + 1, 1000.0), service=np.zeros(n + 1), capacity=5, num_vehicles=n,
    )  # fmt: skip
    dd = np.array(inst.distance)
    dd[:, 0] = np.inf
    np.fill_diagonal(dd, np.inf)
    assert np.array_equal(closest_customers(inst, 7), _stable_topk(dd, 7))
    near = savings_pairs(inst, 3)
    assert len(near[0]) > 0


def test_distance_matrix_in_blocks_equals_the_direct_formula() -> None:
    rng = np.random.default_rng(3)
    coords = rng.integers(0, 100, size=(1500, 2)).astype(float)
    diff = coords[:, None, :] - coords[None, :, :]
    direct = np.sqrt((diff**2).sum(axis=-1))
    assert np.array_equal(distance_matrix(coords, "exact"), direct)
    assert np.array_equal(distance_matrix(coords, "dimacs"), np.floor(direct * 10.0 + 1e-7) / 10.0)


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
