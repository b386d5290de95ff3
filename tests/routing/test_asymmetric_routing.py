"""The routing phase on asymmetric data where travel time is not distance, against brute force.

Six stops have 720 orders: every model, router and repair step is judged on all of them by
:func:`tests._asym.simulate`, which shares no code with hqts.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hqts.check.evaluation import check_solution, evaluate_route
from hqts.cqm.models import build_cvrptw_cqm, build_tsptw_cqm, cvrptw_sample, route_sample
from hqts.cqm.qubo import build_position_cqm, p_label
from hqts.model.instance import Instance
from hqts.routing.classical import ClassicalRouter
from hqts.routing.repair import (
    _swap_neighbours,
    _three_opt_neighbours,
    _two_opt_neighbours,
    fix_route,
    route_lateness,
)
from tests._asym import asymmetric_instance, objective, simulate

STOPS = (1, 2, 3, 4, 5, 6)
ORDERS = list(itertools.permutations(STOPS))


@pytest.fixture(scope="module", params=["distance", "duration"])
def inst(request: pytest.FixtureRequest) -> Instance:
    # One planned route of all six stops: some orders are feasible, most are not.
    out = asymmetric_instance(6, seed=11, objective=request.param, route_size=6)
    assert not np.array_equal(out.duration, out.duration.T)
    return out


def _lateness(inst: Instance, route: tuple[int, ...]) -> float:
    t, prev, late = float(inst.ready[0]), 0, 0.0
    for c in [*route, 0]:
        t = max(t + float(inst.duration[prev, c]), float(inst.ready[c]) if c else 0.0)
        late += max(0.0, t - float(inst.due[c]))
        t += float(inst.service[c])
        prev = c
    return late


def test_the_checker_simulates_every_order_by_the_directed_matrices(inst: Instance) -> None:
    feasible = 0
    for order in ORDERS:
        sim = simulate(inst, [order], whole=False)
        rep = evaluate_route(inst, order)
        assert rep.distance == pytest.approx(sim.distance)
        assert rep.duration == pytest.approx(sim.duration)
        assert rep.cost == pytest.approx(objective(inst, sim))
        assert rep.time_feasible == (not sim.late)
        feasible += not sim.late
    assert 0 < feasible < len(ORDERS) // 2
    plan = check_solution(inst, [ORDERS[0]])
    assert plan.cost == pytest.approx(objective(inst, simulate(inst, [ORDERS[0]])))


def test_the_exact_router_finds_the_brute_force_optimum(inst: Instance) -> None:
    best = min(
        objective(inst, sim)
        for order in ORDERS
        if not (sim := simulate(inst, [order], whole=False)).late
    )
    res = ClassicalRouter().route(inst, STOPS[::-1], np.random.default_rng(0))
    got = simulate(inst, [res.route], whole=False)
    assert not got.late
    assert objective(inst, got) == pytest.approx(best)


def test_the_local_search_router_returns_a_feasible_order_here(inst: Instance) -> None:
    res = ClassicalRouter(dp_max_stops=0).route(inst, STOPS[::-1], np.random.default_rng(0))
    assert sorted(res.route) == list(STOPS)
    assert not simulate(inst, [res.route], whole=False).late


def test_repair_measures_lateness_and_cost_in_the_direction_of_travel(inst: Instance) -> None:
    for order in ORDERS[::7]:
        late, cost = route_lateness(inst, order)
        assert late == pytest.approx(_lateness(inst, order))
        assert cost == pytest.approx(objective(inst, simulate(inst, [order], whole=False)))


def test_fix_route_repairs_whenever_one_move_of_a_step_would(inst: Instance) -> None:
    before = next(o for o in ORDERS if not simulate(inst, [o], whole=False).late)
    steps = {"swap": _swap_neighbours, "2-opt": _two_opt_neighbours, "3-opt": _three_opt_neighbours}
    seen = set()
    for order in ORDERS[::5]:
        if not simulate(inst, [order], whole=False).late:
            continue
        out = fix_route(inst, order, before)
        seen.add(out.step)
        if out.step == "none":
            assert out.route == before
            for moves in steps.values():
                assert all(simulate(inst, [n], whole=False).late for n in moves(list(order)))
        else:
            assert not simulate(inst, [out.route], whole=False).late
            # The first step whose single moves reach feasibility is the one reported.
            for name, moves in steps.items():
                if name == out.step:
                    break
                assert all(simulate(inst, [n], whole=False).late for n in moves(list(order)))
    assert "swap" in seen


@pytest.mark.parametrize("formulation", ["tsptw-corrected", "tsptw-arrival", "tsptw-paper"])
def test_the_tsptw_cqm_agrees_with_brute_force_on_every_order(
    inst: Instance, formulation: str
) -> None:
    cqm = build_tsptw_cqm(inst, STOPS, formulation)  # type: ignore[arg-type]
    for order in ORDERS:
        sim = simulate(inst, [order], whole=False)
        sample = route_sample(inst, STOPS, order, formulation)  # type: ignore[arg-type]
        assert cqm.objective.energy(sample) == pytest.approx(objective(inst, sim))
        if formulation != "tsptw-paper":  # eq. 6 as printed is not exact (README)
            assert cqm.check_feasible(sample) == (not sim.late), order


def test_the_cvrptw_cqm_agrees_with_brute_force_on_two_vehicle_splits(inst: Instance) -> None:
    cqm = build_cvrptw_cqm(inst, STOPS, num_vehicles=2)
    agree = 0
    for order in ORDERS[::11]:
        routes = [order[:3], order[3:]]
        sim = simulate(inst, routes)
        sample = cvrptw_sample(inst, STOPS, routes, 2)
        assert cqm.objective.energy(sample) == pytest.approx(objective(inst, sim))
        assert cqm.check_feasible(sample) == sim.feasible, routes
        agree += 1
    assert agree > 50


def test_the_position_qubo_objective_is_the_directed_cost(inst: Instance) -> None:
    cqm = build_position_cqm(inst, STOPS)
    for order in ORDERS[::13]:
        sample = {p_label(c, k): 0.0 for c in STOPS for k in range(1, 7)}
        sample.update({p_label(c, k): 1.0 for k, c in enumerate(order, start=1)})
        sim = simulate(inst, [order], whole=False)
        assert cqm.objective.energy(sample) == pytest.approx(objective(inst, sim))


def test_the_nl_models_agree_with_brute_force(inst: Instance) -> None:
    pytest.importorskip("dwave.optimization")
    from hqts.nl.cvrptw import build_cvrptw_nl
    from hqts.nl.models import build_tsptw_nl

    route_model = build_tsptw_nl(inst, STOPS)
    for order in ORDERS[::9]:
        sim = simulate(inst, [order], whole=False)
        verdict = route_model.evaluate(order)
        assert verdict.objective == pytest.approx(objective(inst, sim))
        assert verdict.feasible == (not sim.late), order
    fleet = build_cvrptw_nl(inst, STOPS, num_vehicles=2)
    for order in ORDERS[::37]:
        routes = [order[:2], order[2:]]
        sim = simulate(inst, routes)
        verdict = fleet.evaluate(routes)
        assert verdict.objective == pytest.approx(objective(inst, sim))
        assert verdict.feasible == sim.feasible, routes
