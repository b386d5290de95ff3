"""The fleet checker: every constraint of a vehicle type, the cost parts, and PyVRP as judge."""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest

from hqts.check.evaluation import check_solution
from hqts.check.fleet import (
    FleetCheckReport,
    check_fleet_solution,
    cost_line_agrees,
    evaluate_fleet_route,
)
from hqts.io import read_instance, read_solution
from hqts.io.solution_fleet import vehicle_routes
from hqts.model.fleet import INF, Depot, VehicleType
from hqts.model.instance import Instance
from tests._paths import shared_instance

#: Two depots (nodes 0 at x=0, 1 at x=100) and clients 2 (x=10), 3 (x=20), 4 (x=90).
X = np.array([0.0, 100.0, 10.0, 20.0, 90.0])
DIST = np.abs(X[:, None] - X[None, :])


def make(types: Sequence[VehicleType], **kw: object) -> Instance:
    args: dict[str, object] = dict(
        distance=DIST, duration=None, demand=[[0, 0], [0, 0], [3, 1], [4, 0], [5, 2]],
        ready=[0, 0, 0, 0, 0], due=[500, 500, 400, 400, 400], service=[0, 0, 1, 1, 1],
        capacity=0, num_vehicles=0, num_depots=2, vehicle_types=list(types),
    )  # fmt: skip
    args.update(kw)
    return Instance.from_arrays(**args)  # type: ignore[arg-type]


VAN = VehicleType(2, (10, 3), 0, 0, fixed_cost=100, unit_distance_cost=2, unit_duration_cost=0.5)
TRUCK = VehicleType(1, (20, 5), 1, 1, allowed_clients=frozenset({3, 4}))


def test_cost_has_fixed_distance_and_duration_parts() -> None:
    inst = make([VAN, TRUCK])
    rep = check_fleet_solution(inst, [(2, 3), (), (4,)])
    assert rep.feasible, rep.violations
    van, truck = rep.fleet_routes
    # 0 -> 10 -> 20 -> 0: distance 40; duration 40 travel + 2 service.
    assert (van.distance, van.route_duration) == (40.0, 42.0)
    assert (van.fixed_cost, van.distance_cost, van.duration_cost) == (100.0, 80.0, 21.0)
    assert van.cost == 201.0
    assert (truck.vehicle, truck.vehicle_type, truck.start_depot, truck.distance) == (2, 1, 1, 20)
    assert truck.cost == 20.0
    assert rep.cost == 221.0 and rep.fixed_cost == 100.0 and rep.duration_cost == 21.0
    assert rep.vehicles_used == (1, 1)
    assert isinstance(check_solution(inst, [(2, 3), (), (4,)]), FleetCheckReport)


def test_overload_in_the_second_dimension_says_by_how_much() -> None:
    inst = make([VehicleType(1, (20, 2), 0, 0), TRUCK])
    rep = check_fleet_solution(inst, [(2, 4, 3)])
    assert not rep.feasible
    assert rep.violations == ("Route #1 (vehicle 1, type 1): load 3 in dimension 2 exceeds "
                              "capacity 2 by 1",)  # fmt: skip


def test_a_client_the_type_may_not_serve_is_a_violation() -> None:
    inst = make([VAN, TRUCK])
    rep = check_fleet_solution(inst, [(3,), (), (4, 2)])
    assert any("client 2 may not be served" in v and "vehicle 3" in v for v in rep.violations)


def test_shift_end_and_depot_close_bound_the_return() -> None:
    shift = VehicleType(1, (10, 3), 0, 0, tw_late=30)
    inst = make([shift, TRUCK])
    rep = check_fleet_solution(inst, [(2, 3), (4,)])
    assert rep.violations == ("Route #1 (vehicle 1, type 1): back at depot 0 at 42, after the "
                              "depot's and shift's close 30 (late by 12)",)  # fmt: skip
    depot_closes = make([VAN, TRUCK], depots=[Depot(0, 500), Depot(0, 15)])
    rep = check_fleet_solution(depot_closes, [(2, 3), (), (4,)])
    assert rep.violations == ("Route #3 (vehicle 3, type 2): back at depot 1 at 21, after the "
                              "depot's and shift's close 15 (late by 6)",)  # fmt: skip


def test_duration_lets_the_start_slide_within_the_shift() -> None:
    """Client 2 opens at 100: leaving at 90 instead of 0 saves 90 of waiting."""
    ready = [0, 0, 100, 0, 0]
    ok = make([VehicleType(1, (10, 3), 0, 0, max_duration=21), TRUCK], ready=ready)
    rep = evaluate_fleet_route(ok, 0, 0, (2,))
    assert (rep.route_duration, rep.start_time, rep.end_time) == (21.0, 90.0, 111.0)
    assert rep.feasible
    # Client 3 must start by 25, so the start slides to 5 at most and the wait at 2 counts.
    slid = make([VehicleType(1, (10, 3), 0, 0), TRUCK], ready=ready,
                due=[500, 500, 400, 25, 400])  # fmt: skip
    rep = evaluate_fleet_route(slid, 0, 0, (3, 2))
    assert (rep.route_duration, rep.start_time, rep.end_time) == (106.0, 5.0, 111.0)
    tight = make([VehicleType(1, (10, 3), 0, 0, max_duration=20), TRUCK], ready=ready)
    rep = check_fleet_solution(tight, [(2,), (3, 4)])
    assert rep.violations == ("Route #1 (vehicle 1, type 1): duration 21 exceeds the maximum 20 "
                              "by 1",)  # fmt: skip


def test_max_distance() -> None:
    inst = make([VehicleType(1, (10, 3), 0, 0, max_distance=35), TRUCK])
    rep = check_fleet_solution(inst, [(2, 3), (4,)])
    assert rep.violations == ("Route #1 (vehicle 1, type 1): distance 40 exceeds the maximum 35 "
                              "by 5",)  # fmt: skip


def test_open_route_and_other_end_depot() -> None:
    open_ = VehicleType(1, (20, 5), 0, None, fixed_cost=1)
    across = VehicleType(1, (20, 5), 0, 1)
    inst = make([open_, across])
    rep = check_fleet_solution(inst, [(2, 3), (4,)])
    assert rep.feasible, rep.violations
    a, b = rep.fleet_routes
    assert a.end_depot is None and a.distance == 20.0 and a.cost == 21.0  # no way back
    assert b.end_depot == 1 and b.distance == 100.0 and b.stops[-1].customer == 1


def test_more_routes_than_vehicles_of_a_type() -> None:
    inst = make([VAN, TRUCK])
    rep = check_fleet_solution(inst, [(2,), (3,), (4,)], vehicle_types=[0, 0, 0])
    assert "vehicle type 1: 3 routes, but only 2 available" in rep.violations
    rep = check_fleet_solution(inst, [(2,), (), (4,), (3,)])
    assert "Route #4: the instance has only 3 vehicles" in rep.violations


def test_missing_duplicated_and_depots_as_clients() -> None:
    inst = make([VAN, TRUCK])
    rep = check_fleet_solution(inst, [(2, 2), (1,)])
    assert "clients visited more than once: [2]" in rep.violations
    assert "not clients of this instance (2..4): [1]" in rep.violations
    assert "2 clients not visited: [3, 4]" in rep.violations


# --- every shared BKS, and PyVRP as a second judge -----------------------------------------

SAMPLES = [("mdvrptw", "PR11A"), ("hfvrp", "X101-FSMFD"), ("hfvrp", "X110-HD"),
           ("sdvrptw", "PR01")]  # fmt: skip


def bks(folder: str, name: str) -> tuple[Instance, tuple[tuple[int, ...], ...], float | None]:
    vrp = shared_instance(folder, f"{name}.vrp")
    inst = read_instance(vrp, fleet=True)
    sol = read_solution(vrp.with_suffix(".sol"), inst)
    return inst, vehicle_routes(sol, inst), sol.cost


@functools.cache
def pyvrp_data(folder: str, name: str) -> object:
    """PyVRP's own reading of the file (``round_func="exact"``, the BKS's convention)."""
    pyvrp = pytest.importorskip("pyvrp")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # PyVRP's ScalingWarning on large MAX_VALUE edges
        return pyvrp.read(str(shared_instance(folder, f"{name}.vrp")), round_func="exact")


def pyvrp_solution(folder: str, name: str, routes: Sequence[Sequence[int]]) -> object:
    """A ``pyvrp.Solution`` of hqts's routes: vehicle ``k`` -> PyVRP's type of vehicle ``k``."""
    pyvrp = pytest.importorskip("pyvrp")
    data: Any = pyvrp_data(folder, name)
    veh2type = {}
    for t, vt in enumerate(data.vehicle_types()):
        for v in map(int, vt.name.split(",")):
            veh2type[v] = t
    d = data.num_depots
    return pyvrp.Solution(
        data,
        [pyvrp.Route(data, [c - d for c in r], veh2type[k]) for k, r in enumerate(routes) if r],
    )


def pyvrp_cost(sol: object) -> float:
    s = sol  # a pyvrp.Solution
    return float(s.distance_cost() + s.duration_cost() + s.fixed_vehicle_cost())  # type: ignore[attr-defined]


@pytest.mark.parametrize(("folder", "name"), SAMPLES)
def test_bks_is_feasible_with_its_cost_and_pyvrp_agrees(folder: str, name: str) -> None:
    inst, routes, cost_line = bks(folder, name)
    rep = check_fleet_solution(inst, routes)
    assert rep.feasible, rep.violations[:3]
    assert cost_line is not None and cost_line_agrees(inst, rep, cost_line) is not None
    sol = pyvrp_solution(folder, name, routes)
    assert sol.is_feasible()  # type: ignore[attr-defined]
    assert rep.cost == pyvrp_cost(sol)
    # Route by route: distance, and the duration with the start slid as PyVRP slides it.
    ours = {r.vehicle: r for r in rep.fleet_routes}
    used = [k for k, r in enumerate(routes) if r]
    for k, theirs in zip(used, sol.routes(), strict=True):  # type: ignore[attr-defined]
        assert ours[k].distance == theirs.distance()
        assert ours[k].route_duration == theirs.duration()
        assert (ours[k].start_time, ours[k].end_time) == (theirs.start_time(), theirs.end_time())


def test_both_judges_find_a_client_on_a_type_that_may_not_serve_it() -> None:
    inst, routes, _ = bks("sdvrptw", "PR01")
    fleet = inst.fleet
    assert fleet is not None
    per = fleet.vehicle_types_per_vehicle()
    moved = [list(r) for r in routes]
    # A client that vehicle 1's type may not serve, taken from the route that has it.
    c = next(c for c in range(inst.num_depots, inst.num_nodes)
             if not fleet.vehicle_types[per[0]].may_serve(c))  # fmt: skip
    for r in moved:
        if c in r:
            r.remove(c)
    moved[0].append(c)
    rep = check_fleet_solution(inst, moved)
    assert any(f"client {c} may not be served" in v for v in rep.violations)
    assert not pyvrp_solution("sdvrptw", "PR01", moved).is_feasible()  # type: ignore[attr-defined]


def test_both_judges_find_an_overload() -> None:
    inst, routes, _ = bks("hfvrp", "X110-HD")
    merged = [list(r) for r in routes]
    first, second = [k for k, r in enumerate(merged) if r][:2]
    merged[first] += merged[second]
    merged[second] = []
    rep = check_fleet_solution(inst, merged)
    assert any("exceeds capacity" in v for v in rep.violations)
    sol = pyvrp_solution("hfvrp", "X110-HD", merged)
    assert sol.has_excess_load() and not sol.is_feasible()  # type: ignore[attr-defined]


def test_both_judges_find_a_route_over_its_maximum_duration() -> None:
    inst, routes, _ = bks("mdvrptw", "PR11A")
    fleet = inst.fleet
    assert fleet is not None
    # Two routes of vehicles at depot 0, driven as one by the first vehicle.
    used = [k for k, r in enumerate(routes) if r and fleet.vehicle_type_of(k) == 0][:2]
    merged = [list(r) for r in routes]
    merged[used[0]] += merged[used[1]]
    merged[used[1]] = []
    rep = check_fleet_solution(inst, merged)
    assert any("duration" in v and "exceeds the maximum 450000" in v for v in rep.violations)
    sol = pyvrp_solution("mdvrptw", "PR11A", merged)
    assert not sol.is_feasible()  # type: ignore[attr-defined]


def test_unlimited_values_stay_unlimited() -> None:
    inst = make([VehicleType(1, (INF, INF), 0, 0), TRUCK])
    rep = check_fleet_solution(inst, [(2, 3, 4)])
    assert rep.feasible and math.isinf(rep.fleet_routes[0].capacity[0])


@pytest.mark.parametrize(("folder", "name"), SAMPLES)
def test_both_judges_agree_on_random_moves_of_the_bks(folder: str, name: str) -> None:
    """60 solutions one move from the BKS (a client to a random vehicle and position): the
    verdicts agree, and so do the costs of the feasible ones."""
    inst, routes, _ = bks(folder, name)
    rng = np.random.default_rng(28)
    verdicts = []
    for _ in range(60):
        moved = [list(r) for r in routes]
        src = rng.choice([k for k, r in enumerate(moved) if r])
        c = moved[src].pop(int(rng.integers(len(moved[src]))))
        dst = int(rng.integers(len(moved)))
        moved[dst].insert(int(rng.integers(len(moved[dst]) + 1)), c)
        rep = check_fleet_solution(inst, moved)
        sol = pyvrp_solution(folder, name, moved)
        assert rep.feasible == sol.is_feasible(), rep.violations  # type: ignore[attr-defined]
        if rep.feasible:
            assert rep.cost == pyvrp_cost(sol)
        verdicts.append(rep.feasible)
    assert not all(verdicts)  # the moves do break constraints
