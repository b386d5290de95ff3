"""The fleet search with optional visits: prize accounting, group rules, the O(1) moves."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hqts.check.evaluation import route_distance
from hqts.check.visits import check_visits_solution
from hqts.model.instance import Instance
from hqts.model.visits import ClientGroup, make_visits
from hqts.pipeline.solver import solve
from hqts.pipeline.solver_visits import search_instance, tiny_visits_instance
from hqts.pipeline.stop import MaxIterations
from hqts.search.optional_moves import best_feasible_insertion, removal_terms
from hqts.search.tabu import TabuParams
from hqts.search.visits_engine import VisitsEngine


def line_instance(prizes: list[float], groups: tuple[ClientGroup, ...] = ()) -> Instance:
    """Clients at 10, 20, ... on a line from the depot at 0; wide windows, capacity 10."""
    n = len(prizes)
    xy = np.c_[np.r_[0.0, 10.0 * np.arange(1, n + 1)], np.zeros(n + 1)]
    inst = Instance(
        name="line", coords=xy, demand=np.r_[0.0, np.ones(n)], ready=np.zeros(n + 1),
        due=np.full(n + 1, 1e4), service=np.zeros(n + 1), capacity=10, num_vehicles=2,
    )  # fmt: skip
    members = {c for g in groups for c in g.clients}
    required = [True] + [p == 0 and c not in members for c, p in enumerate(prizes, start=1)]
    visits = make_visits(n + 1, prize=np.r_[0.0, prizes], required=required, groups=groups)
    return dataclasses.replace(inst, visits=visits)


def test_a_client_is_served_only_when_its_prize_beats_its_detour() -> None:
    # The detour to client 3 at 30 (from 2 at 20) is 20; to client 4 at 40 another 20.
    inst = line_instance([0.0, 0.0, 25.0, 5.0])
    res = solve(inst, MaxIterations(300), seed=0)
    assert res.feasible
    served = {c for r in res.routes for c in r}
    assert served == {1, 2, 3}
    # distance 0-10-20-30-0 = 60, plus the prize of client 4 left out
    assert res.distance == pytest.approx(60.0 + 5.0)


def test_reported_cost_is_distance_plus_uncollected_prizes() -> None:
    inst = tiny_visits_instance()
    res = solve(inst, MaxIterations(2000), seed=1)
    assert res.feasible
    assert inst.visits is not None
    served = {c for r in res.routes for c in r}
    left = sum(float(inst.visits.prize[c]) for c in range(1, inst.num_nodes) if c not in served)
    dist = sum(route_distance(inst, r) for r in res.routes)
    assert res.distance == pytest.approx(dist + left)
    assert check_visits_solution(inst, res.routes).cost == pytest.approx(res.distance)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_group_rules_hold_exactly_one_of_required_at_most_one_of_optional(seed: int) -> None:
    # Required group {1, 2, 3}; optional group {4, 5} worth a lot: one of them is served.
    groups = (ClientGroup((1, 2, 3)), ClientGroup((4, 5), required=False))
    inst = line_instance([0.0, 0.0, 0.0, 500.0, 500.0, 0.0], groups)
    res = solve(inst, MaxIterations(500), seed=seed)
    assert res.feasible
    served = {c for r in res.routes for c in r}
    assert len(served & {1, 2, 3}) == 1 and len(served & {4, 5}) == 1
    assert 6 in served  # required on its own
    # The cheapest member of each group: 1 (at 10); 4 (at 40) before 5 (at 50). Route
    # 0-10-40-60-0 = 120, prize of 5 uncollected (500).
    assert served == {1, 4, 6}
    assert res.distance == pytest.approx(120.0 + 500.0)


def test_an_optional_group_worth_nothing_is_left_out() -> None:
    groups = (ClientGroup((2, 3), required=False),)
    inst = line_instance([0.0, 0.0, 0.0], groups)
    res = solve(inst, MaxIterations(300), seed=0)
    assert res.feasible
    assert {c for r in res.routes for c in r} == {1}


def _engine(inst: Instance) -> VisitsEngine:
    return VisitsEngine(search_instance(inst), TabuParams(), np.random.default_rng(0))


def test_removal_and_insertion_deltas_are_the_recomputed_distances() -> None:
    inst = line_instance([0.0, 7.0, 9.0, 0.0])
    eng = _engine(inst)
    sol, lay = eng.state.arrays(), eng.layout
    s = lay.to_search(2)
    if sol.route_of[s] < 0:  # make sure client 2 is on a route to take it out
        pytest.skip("client 2 left out by the construction")
    r = sol.route_of[s]
    route = [lay.to_instance(c) for c in sol.routes[r, 1 : sol.rlen[r] + 1]]
    without = [c for c in route if c != 2]
    dc, dx, dw = removal_terms(eng.problem, sol, eng.fleet, s)
    expect = (route_distance(inst, without) - route_distance(inst, route)) / eng.scale
    assert dc == pytest.approx(expect) and dx == 0 and dw == 0
    from hqts.search.optional_moves import remove_one

    remove_one(eng.problem, sol, eng.fleet, s)
    d, slot, _ = best_feasible_insertion(eng.problem, sol, eng.fleet, s, eng._group, eng._rank)
    assert slot >= 0 and d == pytest.approx(-expect)
