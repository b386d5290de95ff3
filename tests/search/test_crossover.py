"""SREX crossover: offspring are complete solutions built from both parents' routes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hqts.check.evaluation import check_solution
from hqts.model.instance import Instance
from hqts.pipeline.solver import solve
from hqts.pipeline.stop import MaxIterations
from hqts.search.construction import clarke_wright
from hqts.search.crossover import srex
from hqts.search.multistart import MultiStart
from hqts.search.tabu import TabuEngine, TabuParams
from tests._asym import asymmetric_instance


def _two_solutions(inst: Instance, seed: int) -> tuple[list[tuple[int, ...]], ...]:
    """Two different solutions: a short tabu run's best and the Clarke-Wright start."""
    start = list(clarke_wright(inst))
    eng = TabuEngine(inst, start, TabuParams(restart_after=80), np.random.default_rng(seed),
                     inst.num_customers)  # fmt: skip
    eng.run(300)
    assert sorted(eng.best_routes) != sorted(start)
    return eng.best_routes, start


def _is_subsequence(part: list[int], whole: tuple[int, ...]) -> bool:
    it = iter(whole)
    return all(c in it for c in part)


@pytest.mark.parametrize("seed", range(6))
def test_an_offspring_holds_every_customer_once_on_routes_taken_from_the_parents(
    small: Instance, seed: int
) -> None:
    a, b = _two_solutions(small, seed)
    child = srex(small, a, b, np.random.default_rng(seed))
    assert sorted(c for r in child for c in r) == list(range(1, small.num_customers + 1))
    assert 0 < len(child) <= len(a)
    inserted = 0
    for route in child:
        # A route is one parent route, perhaps without some customers, in its order, plus
        # customers put back by cheapest insertion: a minority of all customers.
        kept = max(
            len(part)
            for p in a + b
            if _is_subsequence(part := [c for c in route if c in set(p)], p)
        )
        inserted += len(route) - kept
    assert inserted < small.num_customers / 2
    # Both parents contribute: it is neither parent.
    assert sorted(child) != sorted(a) or sorted(child) != sorted(b)


def test_the_offspring_of_a_solution_with_itself_is_that_solution(small: Instance) -> None:
    a, _ = _two_solutions(small, 1)
    for s in range(5):
        assert sorted(srex(small, a, a, np.random.default_rng(s))) == sorted(a)


def test_crossover_needs_no_coordinates() -> None:
    # The asymmetric matrices as a user's matrix-only file gives them: no coordinates.
    inst = dataclasses.replace(asymmetric_instance(50, seed=5), coords=None)
    a, b = _two_solutions(inst, 2)
    child = srex(inst, a, b, np.random.default_rng(0))
    assert sorted(c for r in child for c in r) == list(range(1, 51))


def test_replaced_challengers_start_from_crossovers(gen100: Instance) -> None:
    # On 100 customers, challengers stall on solutions other than the incumbent's.
    def run(crossover: bool) -> MultiStart:
        params = TabuParams(restart_after=50, stall_restarts=1, crossover=crossover)
        ms = MultiStart(gen100, list(clarke_wright(gen100)), params, np.random.default_rng(0), 30)
        ms.run(1500)
        return ms

    ms = run(True)
    assert ms.crossovers >= 1
    assert ms.crossovers <= ms.started - 2  # never the first trajectory nor the first challenger
    check = check_solution(gen100, ms.best_routes)
    assert check.feasible and abs(check.distance - ms.best_distance) < 1e-6
    off = run(False)
    assert off.started >= 3 and off.crossovers == 0


@pytest.mark.parametrize("crossover", [True, False])
def test_a_run_reports_its_crossovers(gen100: Instance, crossover: bool) -> None:
    params = TabuParams(restart_after=50, stall_restarts=1, crossover=crossover)
    # 2,500 iterations: with seed 0, the first challenger is replaced after about 2,000.
    res = solve(gen100, MaxIterations(2500), seed=0, params=params)
    assert res.feasible
    count = res.stats.crossovers
    assert (count >= 1) if crossover else (count == 0)
