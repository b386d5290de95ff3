"""The CQM builders (paper §III, eqs. 1–7), checked against enumeration and exact solvers."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import dimod
import numpy as np
import pytest

from hqts.base.errors import InputError
from hqts.check.evaluation import check_solution, evaluate_route, route_distance
from hqts.cqm.models import (
    TSPTW_FORMULATIONS,
    build_cvrptw_cqm,
    build_tsptw_cqm,
    cannot_precede,
    cvrptw_sample,
    decode_cvrptw,
    decode_tour,
    route_sample,
)
from hqts.cqm.qubo import build_position_cqm, decode_positions
from hqts.cqm.samplers import HighsSampler
from hqts.model.instance import Instance


def matrix_instance(
    dist: Sequence[Sequence[float]],
    ready: Sequence[float],
    due: Sequence[float],
    service: Sequence[float] | None = None,
    demand: Sequence[float] | None = None,
    capacity: float = 1e9,
    vehicles: int = 1,
) -> Instance:
    n1 = len(ready)
    return Instance(
        name="m",
        coords=np.zeros((n1, 2)),
        demand=np.zeros(n1) if demand is None else demand,
        ready=ready,
        due=due,
        service=np.zeros(n1) if service is None else service,
        capacity=capacity,
        num_vehicles=vehicles,
        rounding="exact",
        distance=np.asarray(dist, dtype=float),
    )


def random_instance(seed: int, n: int = 4, tight: float = 1.0) -> Instance:
    """Random asymmetric integer travel times and windows; some instances are infeasible."""
    rng = np.random.default_rng(seed)
    d = rng.integers(1, 20, size=(n + 1, n + 1)).astype(float)
    np.fill_diagonal(d, 0)
    ready = np.concatenate([[0], rng.integers(0, 40, n)]).astype(float)
    width = rng.integers(5, int(10 + 60 * tight), n)
    due = np.concatenate([[150], ready[1:] + width]).astype(float)
    service = np.concatenate([[0], rng.integers(0, 5, n)]).astype(float)
    return matrix_instance(d, ready, due, service)


def feasible_optimum(instance: Instance, stops: Sequence[int]) -> float | None:
    costs = [
        route_distance(instance, p)
        for p in itertools.permutations(stops)
        if evaluate_route(instance, p).time_feasible
    ]
    return min(costs) if costs else None


#: Paper vs corrected eq. 6: customer 1 must come first (due 15); every other order is late,
#: and eq. 6's condition ready_i + c(i, 1) >= due_1 holds for i = 2, 3 (ready 10).
PRECEDENCE = matrix_instance(
    dist=[[0, 10, 11, 12], [10, 0, 10, 10], [11, 10, 0, 9], [12, 10, 9, 0]],
    ready=[0, 0, 10, 10],
    due=[200, 15, 200, 200],
)


def test_labels_are_documented_names() -> None:
    cqm = build_tsptw_cqm(PRECEDENCE, [1, 2, 3], "tsptw-paper")
    assert {"x_0_1", "x_1_0", "z_2_3", "z_0_2"} <= set(cqm.variables)
    assert {"visit_once_0", "leave_once_3", "flow_1", "flow_cap_1_2"} <= set(cqm.constraints)
    assert "flow_0" not in cqm.constraints  # eq. 4 is for i != 0
    assert "flow_cap_0_1" not in cqm.constraints  # eq. 5 is for i != 0
    # eq. 6: ready_i + s_i + c(i, 1) >= due_1 = 15 holds for i = 2, 3 and not for i = 0.
    assert {"tw_order_2_1", "tw_order_3_1"} <= set(cqm.constraints)
    assert "tw_order_0_1" not in cqm.constraints
    arrival = build_tsptw_cqm(PRECEDENCE, [1, 2, 3], "tsptw-arrival")
    assert {"t_0", "t_1", "x_2_3"} <= set(arrival.variables)
    assert {"duration", "due_1", "ready_2", "time_2_1"} <= set(arrival.constraints)
    assert not any(str(v).startswith("z_") for v in arrival.variables)


def test_labels_use_instance_numbers(c101: Instance) -> None:
    cqm = build_tsptw_cqm(c101, [20, 5], "tsptw-arrival")
    assert "x_0_20" in cqm.variables and "x_20_5" in cqm.variables and "t_5" in cqm.variables


@pytest.mark.parametrize("stops", [[], [0], [1, 1], [4]])
def test_bad_stops_raise_input_error(stops: list[int]) -> None:
    with pytest.raises(InputError):
        build_tsptw_cqm(PRECEDENCE, stops)


def test_unknown_formulation_raises() -> None:
    with pytest.raises(InputError, match="tsptw-arrival"):
        build_tsptw_cqm(PRECEDENCE, [1, 2], "tsptw-magic")  # type: ignore[arg-type]


def test_paper_eq6_forbids_the_wrong_arc_and_corrected_fixes_it() -> None:
    """As printed, eq. 6 forbids 1 -> j when j -> 1 is impossible; the fix forbids j before 1."""
    stops = [1, 2, 3]
    paper = build_tsptw_cqm(PRECEDENCE, stops, "tsptw-paper")
    fixed = build_tsptw_cqm(PRECEDENCE, stops, "tsptw-corrected")
    good, late = (1, 2, 3), (2, 3, 1)
    assert evaluate_route(PRECEDENCE, good).time_feasible
    assert not evaluate_route(PRECEDENCE, late).time_feasible
    assert not paper.check_feasible(route_sample(PRECEDENCE, stops, good, "tsptw-paper"))
    assert paper.check_feasible(route_sample(PRECEDENCE, stops, late, "tsptw-paper"))
    assert fixed.check_feasible(route_sample(PRECEDENCE, stops, good, "tsptw-corrected"))
    assert not fixed.check_feasible(route_sample(PRECEDENCE, stops, late, "tsptw-corrected"))
    # And the solvers see it: the paper's optimum is late, the corrected one is not.
    highs = HighsSampler()
    r_paper = decode_tour(highs.sample(paper, seed=1).first.sample, stops)
    r_fixed = decode_tour(highs.sample(fixed, seed=1).first.sample, stops)
    assert r_paper is not None and r_fixed is not None
    assert r_paper[-1] == 1 and not evaluate_route(PRECEDENCE, r_paper).time_feasible
    assert evaluate_route(PRECEDENCE, r_fixed).time_feasible
    assert route_distance(PRECEDENCE, r_fixed) == pytest.approx(feasible_optimum(PRECEDENCE, stops))


@pytest.mark.parametrize("seed", range(12))
def test_arrival_admits_exactly_the_time_feasible_routes(seed: int) -> None:
    """``cqm.check_feasible`` agrees with the project's checker on every tour."""
    inst = random_instance(seed)
    stops = [1, 2, 3, 4]
    cqm = build_tsptw_cqm(inst, stops, "tsptw-arrival")
    for perm in itertools.permutations(stops):
        sample = route_sample(inst, stops, perm, "tsptw-arrival")
        assert cqm.check_feasible(sample) == evaluate_route(inst, perm).time_feasible, perm
        assert decode_tour(sample, stops) == perm


@pytest.mark.parametrize("seed", range(12))
def test_corrected_never_forbids_a_feasible_route(seed: int) -> None:
    inst = random_instance(seed, tight=0.3)
    stops = [1, 2, 3, 4]
    cqm = build_tsptw_cqm(inst, stops, "tsptw-corrected")
    for perm in itertools.permutations(stops):
        if evaluate_route(inst, perm).time_feasible:
            assert cqm.check_feasible(route_sample(inst, stops, perm, "tsptw-corrected"))


def test_cannot_precede_uses_shortest_chains() -> None:
    """1 -> 2 direct takes 50 (past due_2 = 10), but 1 -> 3 -> 2 takes 2: 1 may precede 2."""
    inst = matrix_instance(
        dist=[[0, 1, 50, 50], [1, 0, 50, 1], [1, 50, 0, 50], [1, 50, 1, 0]],
        ready=[0, 0, 0, 0],
        due=[100, 100, 10, 100],
    )
    assert evaluate_route(inst, (1, 3, 2)).time_feasible
    assert (1, 2) not in cannot_precede(inst, [0, 1, 2, 3])
    cqm = build_tsptw_cqm(inst, [1, 2, 3], "tsptw-corrected")
    assert cqm.check_feasible(route_sample(inst, [1, 2, 3], (1, 3, 2), "tsptw-corrected"))


@pytest.mark.parametrize("formulation", TSPTW_FORMULATIONS)
@pytest.mark.parametrize("seed", range(6))
def test_highs_optimum_equals_brute_force_over_admitted_tours(formulation: str, seed: int) -> None:
    """For each model: HiGHS's optimum = the cheapest tour the model admits (enumerated)."""
    inst = random_instance(seed, tight=0.5)
    stops = [1, 2, 3, 4]
    cqm = build_tsptw_cqm(inst, stops, formulation)  # type: ignore[arg-type]
    admitted = [
        route_distance(inst, p)
        for p in itertools.permutations(stops)
        if cqm.check_feasible(route_sample(inst, stops, p, formulation))  # type: ignore[arg-type]
    ]
    ss = HighsSampler().sample(cqm, time_limit_s=20, seed=0)
    if not admitted:
        assert len(ss) == 0 or not ss.record.is_feasible.any()
        return
    assert ss.info["status"] == "Optimal"
    best = ss.first
    assert bool(best.is_feasible)
    route = decode_tour(best.sample, stops)
    assert route is not None
    assert route_distance(inst, route) == pytest.approx(min(admitted))
    assert best.energy == pytest.approx(min(admitted))


@pytest.mark.parametrize("seed", range(8))
def test_highs_arrival_finds_the_enumerated_optimum(seed: int) -> None:
    inst = random_instance(100 + seed, n=5, tight=0.8)
    stops = [1, 2, 3, 4, 5]
    ss = HighsSampler().sample(build_tsptw_cqm(inst, stops, "tsptw-arrival"), time_limit_s=20)
    opt = feasible_optimum(inst, stops)
    if opt is None:
        assert ss.info["status"] == "Infeasible" and len(ss) == 0
        return
    route = decode_tour(ss.first.sample, stops)
    assert route is not None and evaluate_route(inst, route).time_feasible
    assert route_distance(inst, route) == pytest.approx(opt)


def test_arrival_on_an_infeasible_set_reports_no_feasible_sample() -> None:
    # Customers 1 and 2 both due at 10 but 10 apart, each 9 from the depot: no order works.
    inst = matrix_instance(
        dist=[[0, 9, 9], [9, 0, 10], [9, 10, 0]], ready=[0, 0, 0], due=[100, 10, 10]
    )
    assert feasible_optimum(inst, [1, 2]) is None
    ss = HighsSampler().sample(build_tsptw_cqm(inst, [1, 2], "tsptw-arrival"), time_limit_s=5)
    assert ss.info["status"] == "Infeasible"
    assert not ss.record.is_feasible.any()


def test_arrival_with_zero_time_arcs_adds_the_flow() -> None:
    # Two customers at the same place with no service: times alone cannot cut the 1-2 cycle.
    inst = matrix_instance(
        dist=[[0, 5, 5], [5, 0, 0], [5, 0, 0]], ready=[0, 0, 0], due=[100, 50, 50]
    )
    cqm = build_tsptw_cqm(inst, [1, 2], "tsptw-arrival")
    assert "flow_1" in cqm.constraints
    ss = HighsSampler().sample(cqm, time_limit_s=5)
    assert decode_tour(ss.first.sample, [1, 2]) in {(1, 2), (2, 1)}


def test_arrival_on_a_solomon_route(c101: Instance, c101_solution) -> None:  # type: ignore[no-untyped-def]
    stops = list(c101_solution.routes[0])
    ss = HighsSampler().sample(build_tsptw_cqm(c101, stops, "tsptw-arrival"), time_limit_s=30)
    route = decode_tour(ss.first.sample, stops)
    assert route is not None
    rep = evaluate_route(c101, route)
    assert rep.time_feasible
    assert rep.distance <= evaluate_route(c101, stops).distance + 1e-6


def test_lp_export_keeps_labels() -> None:
    text = dimod.lp.dumps(build_tsptw_cqm(PRECEDENCE, [1, 2, 3], "tsptw-arrival"))
    assert "visit_once_1" in text and "x_0_1" in text and "duration" in text


# --- CVRPTW -----------------------------------------------------------------------------------

CVRP = matrix_instance(
    dist=[
        [0, 10, 10, 15, 15],
        [10, 0, 5, 20, 20],
        [10, 5, 0, 20, 20],
        [15, 20, 20, 0, 6],
        [15, 20, 20, 6, 0],
    ],
    ready=[0, 0, 0, 0, 0],
    due=[100, 40, 40, 22, 60],
    service=[0, 2, 2, 2, 2],
    demand=[0, 4, 4, 4, 4],
    capacity=8,
    vehicles=3,
)


def partitions(items: list[int]):  # type: ignore[no-untyped-def]
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for part in partitions(rest):
        for k in range(len(part)):
            yield part[:k] + [[first, *part[k]]] + part[k + 1 :]
        yield [[first], *part]


def cvrptw_optimum(inst: Instance, customers: list[int], k_max: int) -> float:
    best = float("inf")
    for part in partitions(customers):
        if len(part) > k_max or any(sum(inst.demand[c] for c in b) > inst.capacity for b in part):
            continue
        costs = [feasible_optimum(inst, b) for b in part]
        if all(c is not None for c in costs):
            best = min(best, sum(c for c in costs if c is not None))
    return best


def test_cvrptw_labels() -> None:
    cqm = build_cvrptw_cqm(CVRP, num_vehicles=2)
    assert {"x_0_1_1", "x_3_4_2", "t_3"} <= set(cqm.variables)
    assert {"visit_once_1", "flow_0_1", "capacity_2", "leave_depot_1", "vehicle_order_1"} <= set(
        cqm.constraints
    )


def test_cvrptw_highs_matches_enumeration() -> None:
    cqm = build_cvrptw_cqm(CVRP, num_vehicles=3)
    ss = HighsSampler().sample(cqm, time_limit_s=30, seed=0)
    routes = decode_cvrptw(ss.first.sample, [1, 2, 3, 4], 3)
    assert routes is not None
    report = check_solution(CVRP, routes)
    assert report.feasible, report.violations
    assert report.distance == pytest.approx(cvrptw_optimum(CVRP, [1, 2, 3, 4], 3))


def test_cvrptw_sample_feasibility_agrees_with_checker() -> None:
    cqm = build_cvrptw_cqm(CVRP, num_vehicles=3)
    for routes in ([[1, 2], [3, 4]], [[1, 2, 3], [4]], [[4, 3], [1, 2]], [[2, 1], [3], [4]]):
        sample = cvrptw_sample(CVRP, [1, 2, 3, 4], routes, 3)
        assert cqm.check_feasible(sample) == check_solution(CVRP, routes).feasible, routes


def test_cvrptw_on_first_solomon_customers(c101: Instance) -> None:
    sub = c101.subset(list(range(1, 11)))
    cqm = build_cvrptw_cqm(sub, num_vehicles=3)
    ss = HighsSampler().sample(cqm, time_limit_s=30, seed=0)
    routes = decode_cvrptw(ss.first.sample, list(range(1, 11)), 3)
    assert routes is not None
    assert check_solution(sub, routes).feasible


# --- position QUBO ----------------------------------------------------------------------------


def test_position_model_against_exact_cqm_solver() -> None:
    """Binary only, so dimod's ExactCQMSolver enumerates it: its optimum is the TSP optimum."""
    stops = [1, 2, 3]
    cqm = build_position_cqm(PRECEDENCE, stops)
    ss = dimod.ExactCQMSolver().sample_cqm(cqm).filter(lambda d: d.is_feasible)
    assert len(ss) == 6  # the permutation matrices
    route, is_perm = decode_positions(ss.first.sample, stops)
    assert is_perm
    tsp = min(route_distance(PRECEDENCE, p) for p in itertools.permutations(stops))
    assert ss.first.energy == pytest.approx(tsp)
    assert route_distance(PRECEDENCE, route) == pytest.approx(tsp)


def test_decode_positions_always_a_permutation() -> None:
    rng = np.random.default_rng(3)
    stops = [7, 2, 9, 4]
    for _ in range(300):
        bits = rng.random((4, 4)) < rng.random()
        sample = {
            f"p_{c}_{k + 1}": float(bits[a, k]) for a, c in enumerate(stops) for k in range(4)
        }
        route, _ = decode_positions(sample, stops)
        assert sorted(route) == sorted(stops)
