"""PyVRP's anytime trace, read from its ``Result.stats`` (``collect_stats=True``)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from hqts.baselines.pyvrp_solver import feasible_trace


def _datum(cost: int, feas: bool) -> SimpleNamespace:
    return SimpleNamespace(best_cost=cost, best_feas=feas)


def test_trace_keeps_feasible_improvements_only() -> None:
    stats = SimpleNamespace(
        runtimes=[0.5, 0.5, 1.0, 1.0, 2.0],
        data=[
            _datum(900, False),
            _datum(1200, True),
            _datum(1200, True),
            _datum(1100, True),
            _datum(1050, False),
        ],  # fmt: skip
    )
    # Integer costs at factor 10, after 0.25 s of set-up; the infeasible best (a penalised
    # cost below the feasible one) is no answer a user could take.
    assert feasible_trace(stats, 10, 0.25) == [[1.25, 120.0], [3.25, 110.0]]
    assert feasible_trace(SimpleNamespace(runtimes=[], data=[]), 10) == []


def test_a_real_pyvrp_run_gives_a_decreasing_trace_ending_at_its_answer() -> None:
    pytest.importorskip("pyvrp")
    from hqts.baselines.pyvrp_solver import solve_pyvrp
    from hqts.experiments.anytime import best_at_fractions
    from hqts.io import read_instance
    from hqts.model.generator import demo_instance_path

    inst = read_instance(demo_instance_path(), "auto")
    out = solve_pyvrp(inst, 1.5, seed=1)
    trace = out.info["anytime_trace"]
    assert out.feasible and trace
    times = [t for t, _ in trace]
    costs = [c for _, c in trace]
    assert times == sorted(times) and 0 < times[0] and times[-1] <= out.runtime_s + 1e-3
    assert all(a > b for a, b in zip(costs, costs[1:], strict=False))
    # The last improvement is the answer, as the project's checker measured it.
    assert costs[-1] == pytest.approx(out.distance, abs=1e-6)
    values = best_at_fractions(trace, 1.5)
    assert all(a >= b for a, b in zip(values, values[1:], strict=False))
    assert values[-1] == pytest.approx(out.distance, abs=1e-6)
