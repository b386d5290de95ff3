"""``hqts.solve`` on shared PCVRPTW and GVRP instances: PyVRP's evaluator agrees with hqts.

hqts's routes are handed to ``pyvrp.Solution`` on PyVRP's own reading of the file (with the
``round_func`` of the BKS's units); its distance cost plus uncollected prizes must equal
hqts's reported objective in PyVRP's units, and both must call the answer feasible.
"""

from __future__ import annotations

import warnings
from typing import Any

import pytest

from hqts.check.visits import pyvrp_units
from hqts.io.instance import read_instance
from hqts.model.instance import Instance
from hqts.pipeline.solver import solve
from hqts.pipeline.solver_visits import search_instance, visits_result
from hqts.pipeline.stop import MaxIterations
from tests._paths import shared_instance

CASES = [("pcvrptw", "C1_10_1", "dimacs"), ("gvrp", "M-n101-k10-C34-V4", "round")]


def _pyvrp_solution(path: str, rounding: str, routes: Any) -> Any:
    pyvrp = pytest.importorskip("pyvrp")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = pyvrp.read(path, round_func=rounding)
    return pyvrp.Solution(data, [pyvrp.Route(data, [c - 1 for c in r], 0) for r in routes if r])


@pytest.mark.parametrize(("folder", "name", "rounding"), CASES)
def test_pyvrp_cost_of_hqts_routes_is_hqts_objective(folder: str, name: str, rounding: str) -> None:
    path = shared_instance(folder, f"{name}.vrp")
    inst = read_instance(path, visits=True)
    res = solve(inst, MaxIterations(1500), seed=0)
    assert res.feasible
    sol = _pyvrp_solution(str(path), rounding, res.routes)
    assert sol.is_feasible() and sol.is_complete() and sol.num_missing_groups() == 0
    cost = sol.distance_cost() + sol.uncollected_prizes()
    assert pyvrp_units(inst, res.distance) == cost
    # Every client is optional on PCVRPTW: some are left out, and their prizes are counted.
    assert sol.uncollected_prizes() > 0 or folder == "gvrp"


def _tiny() -> Instance:
    from hqts.pipeline.solver_visits import tiny_visits_instance

    return tiny_visits_instance()


def test_search_instance_gives_a_homogeneous_instance_its_one_type_fleet() -> None:
    inst = _tiny()
    inner = search_instance(inst)
    assert inner.fleet is not None and inner.fleet.num_vehicles == inst.num_vehicles
    assert inner.fleet.vehicle_types[0].capacity == (inst.capacity,)
    assert search_instance(inner) is inner


def test_visits_result_is_judged_on_the_instance_as_given() -> None:
    inst = _tiny()
    res = solve(inst, MaxIterations(200), seed=0)
    again = visits_result(inst, res)
    assert again.distance == res.distance and again.feasible == res.feasible
    assert again.vehicles == ()
