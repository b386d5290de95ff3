"""Tests of the independent checker, hqts.check.evaluation."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hqts.check.evaluation import check_solution, evaluate_route, round_cost, route_distance
from hqts.io import read_instance, read_solution
from hqts.model.generator import generate_instance
from hqts.model.instance import Instance
from tests._paths import SOLOMON as SOLOMON_DIR

SOLOMON_NAMES = sorted(p.stem for p in SOLOMON_DIR.glob("*.vrp"))

TINY_ROUTES = ((1, 2, 3), (4, 5))


@pytest.mark.solomon
@pytest.mark.parametrize("stem", SOLOMON_NAMES or ["C101"])
def test_best_known_solution_recomputes_exactly(solomon_dir: Path, stem: str) -> None:
    inst = read_instance(solomon_dir / f"{stem}.vrp")
    sol = read_solution(solomon_dir / f"{stem}.sol", inst)
    report = check_solution(inst, sol.routes)
    assert report.feasible, report.violations
    assert sol.cost is not None
    assert round_cost(inst, report.distance) == sol.cost


@pytest.mark.solomon
def test_c101_fixture_solution(c101: Instance, c101_solution) -> None:  # type: ignore[no-untyped-def]
    report = check_solution(c101, c101_solution.routes)
    assert report.num_routes == 10
    assert round_cost(c101, report.distance) == 827.3


def test_tiny_feasible(tiny_instance: Instance) -> None:
    report = check_solution(tiny_instance, TINY_ROUTES)
    assert report.feasible, report.violations
    assert round_cost(tiny_instance, report.distance) == 74.1
    # Customer 5 arrives at 25 and waits until it opens at 30.
    stop5 = report.routes[1].stops[1]
    assert (stop5.customer, stop5.arrival, stop5.wait, stop5.start) == (5, 25.0, 5.0, 30.0)


def test_late_customer_is_named_with_its_lateness(tiny_instance: Instance) -> None:
    report = check_solution(tiny_instance, [(1, 2, 3), (5, 4)])
    assert not report.feasible
    late = report.routes[1].late_stops
    assert [(s.customer, s.lateness) for s in late] == [(4, pytest.approx(5.0))]
    assert any(
        "customer 4" in v and "late by 5.0" in v and "route 2" in v for v in report.violations
    )


def test_late_return_to_depot(tiny_instance: Instance) -> None:
    early_close = dataclasses.replace(
        tiny_instance, due=np.r_[50.0, tiny_instance.due[1:]], distance=None
    )
    report = check_solution(early_close, TINY_ROUTES)
    assert not report.feasible
    assert any("depot (return)" in v and "late by 5.0" in v for v in report.violations)


def test_overload_is_reported_with_its_amount(tiny_instance: Instance) -> None:
    report = check_solution(tiny_instance, [(1, 2, 3, 4), (5,)])
    assert report.routes[0].overload == 5
    assert not report.routes[0].feasible
    assert any("route 1" in v and "by 5" in v for v in report.violations)


def test_missing_duplicate_unknown_and_too_many_routes(tiny_instance: Instance) -> None:
    missing = check_solution(tiny_instance, [(1, 2, 3)])
    assert missing.missing == (4, 5) and not missing.feasible
    dup = check_solution(tiny_instance, [(1, 2, 3), (4, 5, 1)])
    assert dup.duplicated == (1,) and not dup.feasible
    unknown = check_solution(tiny_instance, [(1, 2, 3), (4, 5, 9)])
    assert unknown.unknown == (9,) and not unknown.feasible
    many = check_solution(tiny_instance, [(1,), (2,), (3,), (4,), (5,)])
    assert many.too_many_routes == 2
    assert any("at most 3" in v for v in many.violations)


def test_empty_routes_are_ignored(tiny_instance: Instance) -> None:
    report = check_solution(tiny_instance, [(), (1, 2, 3), (), (4, 5)])
    assert report.feasible and report.num_routes == 2


def test_round_cost() -> None:
    gen = generate_instance(5, "random", "loose", rng=np.random.default_rng(0))
    assert round_cost(gen.instance, 1.26) == 1.3
    assert round_cost(gen.instance.with_rounding("exact"), 1.234567) == 1.2346


_PROPERTY_INSTANCE = generate_instance(30, "mixed", "loose", rng=np.random.default_rng(9)).instance


@settings(max_examples=200, deadline=None)
@given(
    route=st.lists(st.integers(1, 30), unique=True, max_size=30),
    exact=st.booleans(),
)
def test_route_distance_is_the_sum_of_matrix_entries(route: list[int], exact: bool) -> None:
    inst = _PROPERTY_INSTANCE.with_rounding("exact") if exact else _PROPERTY_INSTANCE
    path = [0, *route, 0]
    legs = [float(inst.distance[a, b]) for a, b in zip(path, path[1:], strict=False)]
    # Exactly summed (fsum); DIMACS legs are whole tenths, and so is their total.
    expected = math.fsum(legs) if exact else round(math.fsum(legs), 1)
    report = evaluate_route(inst, route)
    assert report.distance == expected == pytest.approx(sum(legs), abs=1e-9)
    assert route_distance(inst, route) == expected
    assert report.load == sum(float(inst.demand[c]) for c in route)
    for s in report.stops[:-1]:
        assert s.start >= s.arrival and s.start >= inst.ready[s.customer]
        assert s.departure == s.start + inst.service[s.customer]


@pytest.mark.solomon
@pytest.mark.parametrize("stem", SOLOMON_NAMES or ["C104"])
def test_dimacs_totals_are_exact_to_the_decimal(solomon_dir: Path, stem: str) -> None:
    """Not merely after round_cost: the float itself is the nearest one to the decimal.

    A running float sum gives 822.8999999999999 for C104 and 1637.7000000000003 for R101,
    which a gap to the best-known value turns into -0.00 %.
    """
    inst = read_instance(solomon_dir / f"{stem}.vrp")
    sol = read_solution(solomon_dir / f"{stem}.sol", inst)
    report = check_solution(inst, sol.routes)
    assert report.distance == sol.cost
    for route, rep in zip(sol.routes, report.routes, strict=True):
        assert rep.distance == round(rep.distance, 1) == route_distance(inst, route)


def test_exact_rounding_totals_are_fsum(tiny_instance: Instance) -> None:
    inst = tiny_instance.with_rounding("exact")
    report = check_solution(inst, TINY_ROUTES)
    legs = [float(inst.distance[a, b]) for r in TINY_ROUTES for a, b in
            zip((0, *r), (*r, 0), strict=True)]  # fmt: skip
    assert report.distance == math.fsum(legs)
