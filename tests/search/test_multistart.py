"""Trajectories started on a stall: turns, challengers, the incumbent, reproducibility."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hqts.check.evaluation import check_solution
from hqts.io import read_instance
from hqts.model.instance import Instance
from hqts.search.construction import clarke_wright
from hqts.search.multistart import MultiStart
from hqts.search.tabu import TabuEngine, TabuParams


def _multistart(inst: Instance, params: TabuParams, seed: int) -> MultiStart:
    return MultiStart(inst, list(clarke_wright(inst)), params, np.random.default_rng(seed), 25)


def _assert_incumbent_holds_the_best(ms: MultiStart) -> None:
    costs = [e.best_distance for e in ms.engines]
    assert ms.best_distance == min(costs)


def test_one_trajectory_is_the_single_tabu_search(small: Instance) -> None:
    params = TabuParams(restart_after=120, trajectories=1)
    ms = _multistart(small, params, 4)
    eng = TabuEngine(small, list(clarke_wright(small)), params,
                     np.random.default_rng(4), 25)  # fmt: skip
    ms.run(900)
    eng.run(900)
    assert len(ms.engines) == 1 and ms.started == 1
    assert ms.best.route_list() == eng.best.route_list()
    assert ms.best_distance == eng.best_distance


def test_a_challenger_starts_only_after_the_stall(small: Instance) -> None:
    # stall = 3 * 60 = 180 iterations without a new best overall. Without the string
    # moves: with them, the challenger of this seed stalls within the 400 iterations below
    # and is replaced (a trajectory-specific fact).
    ms = _multistart(small, TabuParams(restart_after=60, stall_restarts=3, string_moves=False), 2)
    last_best = 0
    while len(ms.engines) == 1:
        assert ms.iteration < 20_000, "the search never stalled"
        if ms.run(100):
            last_best = ms.iteration
    # It started at the first turn end at least 180 iterations after the last new best.
    assert ms.iteration - last_best >= 180
    assert ms.iteration - last_best < 180 + ms.turn
    assert ms.started == 2
    # Turns alternate from then on: both trajectories advance, 100 iterations at a time.
    before = [e.iteration for e in ms.engines]
    ms.run(400)
    assert ms.started == 2
    assert [e.iteration - b for e, b in zip(ms.engines, before, strict=True)] == [200, 200]


def test_stalled_challengers_are_replaced_and_the_incumbent_holds_the_best(
    solomon_dir: Path,
) -> None:
    # On RC101's first 40 customers, with seed 0, without route elimination, SWAP* and the
    # string moves and with the fixed dissolution rule (a trajectory-specific fact), a
    # challenger takes the lead twice.
    inst = read_instance(solomon_dir / "RC101.vrp").subset(list(range(1, 41)))
    params = TabuParams(
        restart_after=50, stall_restarts=2, route_elimination=False, adaptive_dissolve=False,
        swap_star=False, string_moves=False,
    )  # fmt: skip
    ms = _multistart(inst, params, 0)
    incumbents = set()
    for _ in range(60):
        ms.run(100)
        _assert_incumbent_holds_the_best(ms)
        incumbents.add(id(ms.engines[ms.incumbent]))
        for e in ms.engines:
            routes = [r for r in e.state.route_list() if r]
            assert sorted(c for r in routes for c in r) == list(range(1, 41))
    assert ms.started >= 4  # challengers were replaced, not only started
    assert len(ms.engines) == 2
    assert check_solution(inst, ms.best_routes).feasible
    assert abs(check_solution(inst, ms.best_routes).distance - ms.best_distance) < 1e-6
    # A challenger took the lead at least once over these 6,000 iterations.
    assert len(incumbents) >= 2


def test_a_multistart_run_does_not_depend_on_how_it_is_chunked(small: Instance) -> None:
    params = TabuParams(restart_after=50, stall_restarts=2)
    whole = _multistart(small, params, 5)
    whole.run(2500)
    parts = _multistart(small, params, 5)
    for n in (1, 99, 250, 7, 1143, 1000):
        parts.run(n)
    assert whole.started >= 3
    assert parts.started == whole.started and parts.incumbent == whole.incumbent
    assert parts.iteration == whole.iteration == 2500
    assert parts.best.route_list() == whole.best.route_list()
    for a, b in zip(parts.engines, whole.engines, strict=True):
        assert a.state.route_list() == b.state.route_list()
        assert a.iteration == b.iteration


def test_the_routing_phase_writes_into_the_incumbent(small: Instance) -> None:
    ms = _multistart(small, TabuParams(restart_after=50, stall_restarts=1), 3)
    ms.run(1500)
    slot = next(s for s in range(25) if ms.best.rlen[s] >= 3)
    route = tuple(int(c) for c in ms.best.routes[slot, 1 : ms.best.rlen[slot] + 1])
    reordered = route[::-1]
    ms.replace_best_route(slot, reordered)
    inc = ms.engines[ms.incumbent]
    assert tuple(int(c) for c in inc.best.routes[slot, 1 : inc.best.rlen[slot] + 1]) == reordered
    dist = check_solution(small, [r for r in inc.best.route_list() if r]).distance
    assert abs(ms.best_distance - dist) < 1e-6
