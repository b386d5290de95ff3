"""Every peer on an asymmetric instance whose travel times are not its distances.

A solver that was handed the wrong matrix (the distances as travel times, the transpose of
an asymmetric matrix, the distance where the objective is duration) reports an objective
that differs from the total the checker computes along its routes, or a schedule that is
late once it is re-simulated on the real travel times. The re-simulation here is the
test's own, on ``instance.duration``, and knows nothing of hqts's checker.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest
from numpy.typing import NDArray

from hqts.baselines import (
    MAX_SCALED,
    SCALE,
    choose_scale,
    get_baseline,
    integer_data,
    scaled,
)
from hqts.check.evaluation import check_solution
from hqts.model.instance import Instance

pytest.importorskip("ortools")
pytest.importorskip("pyvrp")
pytest.importorskip("vroom")

PEERS = ("ortools", "pyvrp", "vroom")


def _asymmetric(tenths: bool, objective: str = "distance", n: int = 9) -> Instance:
    """``n`` customers; distance ≠ duration ≠ their transposes.

    Durations are at least twice the distances, plus a detour: a peer that took the
    distances for travel times makes schedules that are late on the real durations (each
    of the three did, when made to).
    """
    rng = np.random.default_rng(15)
    xy = rng.uniform(0, 50, size=(n + 1, 2))
    base = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1))
    dist = base * rng.uniform(1.0, 1.6, size=base.shape)  # a detour per arc: asymmetric
    dur = 2.0 * dist + rng.uniform(0, 8, size=base.shape)
    if tenths:
        dist, dur = np.round(dist, 1), np.round(dur, 1)
    np.fill_diagonal(dist, 0.0)
    np.fill_diagonal(dur, 0.0)
    service = np.r_[0.0, np.full(n, 5.0)]
    ready = np.r_[0.0, rng.uniform(0, 150, n).round()]
    # Each window is wide enough to be served from the depot directly, tight enough to bind.
    due = np.maximum(ready + 60.0, dur[0] + 1.0)
    due[0] = float(np.max(due[1:] + service[1:] + dur[1:, 0])) + 1.0
    return Instance.from_arrays(
        distance=dist, duration=dur, demand=np.r_[0.0, rng.integers(1, 5, n)],
        ready=ready, due=due, service=service, capacity=12, num_vehicles=n,
        name=f"asym-{'tenths' if tenths else 'float'}-{objective}",
        objective=objective,  # type: ignore[arg-type]
    )  # fmt: skip


def _total(matrix: NDArray[np.float64], routes: Sequence[Sequence[int]]) -> float:
    return sum(float(matrix[a, b]) for r in routes for a, b in zip((0, *r), (*r, 0), strict=True))


def _late(instance: Instance, routes: Sequence[Sequence[int]]) -> float:
    """Total lateness of the routes, re-simulated on ``instance.duration``."""
    late = 0.0
    for route in routes:
        t, prev = float(instance.ready[0]), 0
        for c in (*route, 0):
            t += float(instance.duration[prev, c])
            late += max(0.0, t - float(instance.due[c]))
            t = max(t, float(instance.ready[c])) + float(instance.service[c])
            prev = c
    return late


def test_the_fixture_is_asymmetric_and_timed_apart() -> None:
    inst = _asymmetric(tenths=True)
    assert not np.allclose(inst.distance, inst.distance.T)
    assert not np.allclose(inst.duration, inst.duration.T)
    assert not inst.timed_by_distance
    assert np.all(inst.duration >= inst.distance)


@pytest.mark.parametrize("name", PEERS)
def test_peer_uses_the_right_matrices(name: str) -> None:
    inst = _asymmetric(tenths=True)
    res = get_baseline(name)(inst, 0.5, 1)
    assert res.routes, res.info
    assert _late(inst, res.routes) <= 1e-9
    assert res.feasible, res.info.get("violations")
    # Whole tenths: ×10 is exact, and the solver's objective is the checker's distance.
    assert res.info["scale_exact"] is True
    report = check_solution(inst, res.routes)
    assert res.info["objective"] == pytest.approx(report.distance)
    assert res.info["objective"] == pytest.approx(report.cost)
    assert res.info["objective"] == pytest.approx(_total(inst.distance, res.routes))


@pytest.mark.parametrize("name", PEERS)
def test_peer_minimises_duration_when_asked(name: str) -> None:
    inst = _asymmetric(tenths=True, objective="duration")
    res = get_baseline(name)(inst, 0.5, 1)
    assert _late(inst, res.routes) <= 1e-9
    assert res.feasible, res.info.get("violations")
    assert res.info["objective"] == pytest.approx(check_solution(inst, res.routes).cost)
    assert res.info["objective"] == pytest.approx(_total(inst.duration, res.routes))


@pytest.mark.parametrize("name", PEERS)
def test_peer_on_matrices_that_are_not_tenths(name: str) -> None:
    inst = _asymmetric(tenths=False)
    res = get_baseline(name)(inst, 0.5, 1)
    d = integer_data(inst)
    assert res.info["scale_exact"] is False and d.cost_scale == 10**6
    # Times were rounded the safe way, so the solver's schedule is on time for real.
    assert _late(inst, res.routes) <= 1e-9
    arcs = sum(len(r) + 1 for r in res.routes)
    assert abs(res.info["objective"] - _total(inst.distance, res.routes)) <= arcs * 0.5e-6


def test_choose_scale() -> None:
    assert choose_scale(np.array([14.1, 0.0, 3.0])) == (SCALE, True)
    assert choose_scale(np.array([0.25, 1.5])) == (100, True)
    assert choose_scale(np.array([1 / 3])) == (10**6, False)
    # Large values get a smaller factor, so that nothing overflows a solver's integers.
    big = np.array([50_000.0 + 1 / 3])
    scale, exact = choose_scale(big)
    assert not exact and scale == 10**4 and big[0] * scale <= MAX_SCALED
    assert choose_scale(np.array([3e8, 1.0])) == (1, True)


def test_scaled_rounds_the_safe_way_only_when_it_must() -> None:
    x = np.array([14.1, 2 / 3])
    assert scaled(x).tolist() == [141, 7]
    assert scaled(x, rounding="up").tolist() == [141, 7]
    assert scaled(x, rounding="down").tolist() == [141, 6]
    assert scaled(np.array([0.33]), 100, "up").tolist() == [33]
