"""The classical router: exact DP against brute force, and the Router protocol."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hqts.check.evaluation import evaluate_route
from hqts.model.instance import Instance
from hqts.routing import Router
from hqts.routing.classical import ClassicalRouter


def _random_instance(seed: int, n: int) -> Instance:
    rng = np.random.default_rng(seed)
    ready = rng.integers(0, 120, n + 1).astype(float)
    ready[0] = 0
    due = ready + rng.integers(20, 90, n + 1)
    due[0] = 400
    return Instance(
        name=f"r{seed}",
        coords=rng.integers(0, 40, (n + 1, 2)),
        demand=np.r_[0, np.ones(n)],
        ready=ready,
        due=due,
        service=np.r_[0, rng.integers(0, 10, n)],
        capacity=100,
        num_vehicles=1,
    )


def _brute_force(inst: Instance, stops: list[int]) -> float | None:
    best = None
    for perm in itertools.permutations(stops):
        rep = evaluate_route(inst, perm)
        if rep.time_feasible and (best is None or rep.distance < best):
            best = rep.distance
    return best


@pytest.mark.parametrize("seed", range(25))
def test_dp_finds_the_brute_force_optimum(seed: int) -> None:
    n = 3 + seed % 5
    inst = _random_instance(seed, n)
    stops = list(range(1, n + 1))
    res = ClassicalRouter().route(inst, stops, np.random.default_rng(seed))
    assert sorted(res.route) == stops
    opt = _brute_force(inst, stops)
    rep = evaluate_route(inst, res.route)
    if opt is None:
        assert not rep.time_feasible  # nothing feasible exists: a permutation comes back
    else:
        assert rep.time_feasible and rep.distance == pytest.approx(opt, abs=1e-9)
        assert res.sampler == "dp" and res.info["exact"]


def test_long_routes_use_local_search_and_return_a_permutation() -> None:
    inst = _random_instance(99, 14)
    stops = list(range(14, 0, -1))
    res = ClassicalRouter().route(inst, stops, np.random.default_rng(0))
    assert res.sampler == "local-search" and sorted(res.route) == sorted(stops)


def test_is_a_router() -> None:
    assert isinstance(ClassicalRouter(), Router)
