"""The VROOM baseline: the shared contract, its fleet, and what it records."""

from __future__ import annotations

import dataclasses

import pytest

from hqts.baselines import get_baseline
from hqts.baselines.vroom_solver import EXPLORATION_LEVEL, build_input, solve_vroom
from hqts.check.evaluation import check_solution, round_cost
from hqts.model.instance import Instance

pytest.importorskip("vroom")


def test_vroom_is_feasible_on_small(small: Instance) -> None:
    res = get_baseline("vroom")(small, 10.0, 1)
    report = check_solution(small, res.routes)
    assert res.solver == "vroom"
    assert res.feasible and report.feasible, report.violations
    assert sorted(c for r in res.routes for c in r) == list(range(1, small.num_customers + 1))
    assert res.num_routes <= small.num_vehicles
    assert res.distance == round_cost(small, report.distance)
    # Integers ×10 are exact under DIMACS: VROOM's own cost is the checker's distance.
    assert res.info["objective"] == pytest.approx(res.distance, abs=1e-6)
    assert res.info["unassigned"] == []


def test_vroom_records_its_settings(tiny_instance: Instance) -> None:
    res = solve_vroom(tiny_instance, 7.0, seed=3, exploration_level=2)
    assert res.info["exploration_level"] == 2
    assert res.info["threads"] == 1
    assert res.info["timeout_s"] is None  # the limit is only recorded by default
    assert res.info["seed_used"] is False
    assert res.info["scale"] == {"time": 10, "cost": 10, "load": 10}
    assert solve_vroom(tiny_instance, 7.0).info["exploration_level"] == EXPLORATION_LEVEL
    assert solve_vroom(tiny_instance, 7.0, apply_limit=True).info["timeout_s"] == 7.0


def test_vroom_gets_one_vehicle_per_allowed_route(tiny_instance: Instance) -> None:
    problem = build_input(tiny_instance)
    assert len(problem.vehicles) == tiny_instance.num_vehicles
    assert len(problem.jobs) == tiny_instance.num_customers


def test_vroom_unserved_customers_make_the_answer_infeasible(tiny_instance: Instance) -> None:
    # One vehicle of capacity 10 cannot carry the 17 units of demand: VROOM leaves jobs
    # unassigned instead of failing, and the checker says who is missing.
    one = dataclasses.replace(tiny_instance, num_vehicles=1)
    res = solve_vroom(one, 1.0)
    assert res.info["unassigned"]
    assert not res.feasible
    assert res.num_routes == 1
    assert any("not visited" in v for v in res.info["violations"])
    missing = check_solution(one, res.routes).missing
    assert list(missing) == res.info["unassigned"]


def test_vroom_rejects_a_bad_exploration_level(tiny_instance: Instance) -> None:
    with pytest.raises(ValueError, match="exploration_level"):
        solve_vroom(tiny_instance, 1.0, exploration_level=6)
