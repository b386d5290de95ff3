"""Elites taken in by crossover: the own best is never lost, a leader goes on unchanged."""

from __future__ import annotations

import math

import numpy as np

from hqts.check.evaluation import check_solution
from hqts.model.instance import Instance
from hqts.search.construction import clarke_wright
from hqts.search.parallel import ExchangingMultiStart
from hqts.search.tabu import TabuParams


def _search(inst: Instance, seed: int, trajectories: int = 2) -> ExchangingMultiStart:
    params = TabuParams(trajectories=trajectories)
    start = [tuple(r) for r in clarke_wright(inst)]
    slots = max(inst.num_vehicles, len(start))
    return ExchangingMultiStart(inst, start, params, np.random.default_rng(seed), slots, 100)


def test_a_search_behind_the_elite_starts_a_challenger_and_keeps_its_best(gen100: Instance) -> None:
    leader, lagger = _search(gen100, 1), _search(gen100, 2)
    leader.run(2000)
    lagger.run(100)
    assert leader.best_distance < lagger.best_distance  # else the test shows nothing
    own_best, own_routes = lagger.best_distance, sorted(lagger.best_routes)
    before = len(lagger.engines)
    changed = lagger.receive(leader.best_routes, leader.best_distance)
    assert lagger.received == 1 and lagger.crossovers == 1
    assert len(lagger.engines) == min(2, before + 1)
    # The incumbent changes only to something shorter; the old best is still held.
    assert lagger.best_distance <= own_best
    if not changed:
        assert sorted(lagger.best_routes) == own_routes
    assert any(sorted(e.best_routes) == own_routes for e in lagger.engines)
    assert check_solution(gen100, lagger.best_routes).feasible


def test_the_leader_goes_on_unchanged(gen100: Instance) -> None:
    leader, lagger = _search(gen100, 1), _search(gen100, 2)
    leader.run(2000)
    lagger.run(100)
    engines = list(leader.engines)
    assert not leader.receive(lagger.best_routes, lagger.best_distance)
    assert leader.engines == engines and leader.received == 0
    assert not leader.receive([], math.inf)


def test_one_trajectory_ignores_elites(gen100: Instance) -> None:
    leader, lagger = _search(gen100, 1, 1), _search(gen100, 2, 1)
    leader.run(2000)
    lagger.run(100)
    assert not lagger.receive(leader.best_routes, leader.best_distance)
    assert len(lagger.engines) == 1 and lagger.received == 0
