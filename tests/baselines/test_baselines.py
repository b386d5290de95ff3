"""The classical baselines: one contract for OR-Tools and PyVRP."""

from __future__ import annotations

import numpy as np
import pytest

from hqts.base.errors import SolverUnavailableError
from hqts.baselines import (
    BASELINES,
    SCALE,
    BaselineResult,
    get_baseline,
    judged,
    scaled,
)
from hqts.check.evaluation import check_solution, round_cost
from hqts.model.instance import Instance

pytest.importorskip("ortools")
pytest.importorskip("pyvrp")


@pytest.fixture(scope="module")
def c101_25(c101: Instance) -> Instance:
    """The depot and the first 25 customers of C101."""
    return c101.subset(list(range(1, 26)))


def _contract(instance: Instance, res: BaselineResult) -> None:
    """Feasible per the checker, every customer once, distance = the checker's."""
    report = check_solution(instance, res.routes)
    assert res.feasible, report.violations
    assert report.feasible
    assert sorted(c for r in res.routes for c in r) == list(range(1, instance.num_customers + 1))
    assert res.num_routes <= instance.num_vehicles
    assert res.distance == round_cost(instance, report.distance)


@pytest.mark.solomon
@pytest.mark.parametrize("name", sorted(BASELINES))
def test_baseline_contract_on_c101_subset(name: str, c101_25: Instance) -> None:
    res = get_baseline(name)(c101_25, 1.0, 1)
    assert res.solver == name
    _contract(c101_25, res)
    # The solver's own objective (unscaled) agrees with the checker under DIMACS.
    assert res.info["objective"] == pytest.approx(res.distance, abs=1e-6)
    assert res.runtime_s < 10


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_baseline_contract_on_tiny(name: str, tiny_instance: Instance) -> None:
    res = get_baseline(name)(tiny_instance, 1.0, 0)
    _contract(tiny_instance, res)
    assert res.distance <= 74.1 + 1e-9  # the known feasible solution of the fixture


def test_ortools_records_the_strategy(tiny_instance: Instance) -> None:
    from hqts.baselines.ortools_solver import STRATEGIES

    res = get_baseline("ortools")(tiny_instance, 1.0, 0)
    assert res.info["strategy"] in STRATEGIES
    assert res.info["attempts"][0]["strategy"] == STRATEGIES[0]


@pytest.mark.solomon
def test_ortools_retries_when_path_cheapest_arc_fails(r101: Instance) -> None:
    # On R101, PATH_CHEAPEST_ARC builds no first solution (it fails even with 5 s).
    res = get_baseline("ortools")(r101, 2.0, 0)
    assert res.info["attempts"][0]["strategy"] == "PATH_CHEAPEST_ARC"
    assert res.info["attempts"][0]["found"] is False
    assert res.info["strategy"] == "PARALLEL_CHEAPEST_INSERTION"
    assert res.runtime_s < 4
    _contract(r101, res)


@pytest.mark.solomon
def test_scaling_is_exact_under_dimacs(c101: Instance) -> None:
    assert np.array_equal(scaled(c101.distance) / SCALE, c101.distance)


def test_unknown_baseline() -> None:
    with pytest.raises(SolverUnavailableError, match="unknown baseline"):
        get_baseline("gurobi")


def test_judged_uses_the_checker(tiny_instance: Instance) -> None:
    res = judged("x", tiny_instance, [[5, 4], [1, 2, 3]], 0.1, {})
    assert not res.feasible
    assert any("late" in v for v in res.info["violations"])
    none = judged("x", tiny_instance, None, 0.1, {})
    assert not none.feasible and none.routes == () and none.info["found"] is False


def test_lazy_reexports() -> None:
    import hqts.baselines as b

    assert callable(b.solve_ortools) and callable(b.solve_pyvrp)
    with pytest.raises(AttributeError):
        _ = b.solve_nothing
