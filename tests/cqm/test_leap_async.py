"""Leap without waiting (issue #33): the Leap ledger's budget, the ``leap-sim`` latency
double, and the options a local sampler refuses.

The concurrent and asynchronous paths through a Leap client (the deadline with problems in
flight, the ledger from the sample sets' ``info``, cancellation at the deadline,
``--leap-budget``, no token in any output) are tested in ``tests/cqm/test_leap_client.py``
with the real dwave-system and dwave-cloud-client classes, mocked only where the client
would talk HTTP to SAPI. They were tested here too, one layer higher (the client class
itself replaced), until that file made these copies redundant.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from hqts.base.errors import InputError
from hqts.cqm.samplers.ledger import LeapBudgetSpent, LeapLedger
from tests.cqm._leap_cli import solve_cli


def test_the_budget_counts_pending_problems() -> None:
    ledger = LeapLedger(budget_s=3.0)
    ledger.reserve(2.0)  # pending: not charged yet, but it may be
    with pytest.raises(LeapBudgetSpent, match="could pass it"):
        ledger.reserve(1.5)
    ledger.settle(2.0, {"charge_time": 1_000_000})  # charged 1 s of the 2 s reserved
    ledger.reserve(1.5)
    assert ledger.problems == 2 and ledger.refused_budget == 1


# --- the latency double ---------------------------------------------------------------------


def test_leap_sim_is_marked_simulated_everywhere(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 12 s: the double's worker processes start cold and solve at nice 19, so on a busy
    # machine no answer came back within 4 s (sampler None: no call ran) in two runs.
    argv = [
        "--router",
        "cqm",
        "--sampler",
        "leap-sim",
        "--sim-latency",
        "0.5",
        "--time-limit",
        "12",
    ]
    code, elapsed, doc, text = solve_cli(argv, tmp_path / "r.json", capsys)
    assert code == 0 and elapsed < 13.0
    assert doc["stats"]["router_calls"] >= 1, "no routing problem was answered"
    assert doc["sampler"] == "leap-sim (SIMULATED)"
    assert doc["requested_sampler"] == "leap-sim (SIMULATED)"
    assert doc["leap"]["simulated"] is True and "SIMULATED" in doc["leap"]["note"]
    assert doc["leap"]["qpu_access_time_s"] == 0  # no QPU was touched
    assert "SIMULATED" in text  # the summary line


def test_leap_sim_latency_is_seeded_within_20_percent() -> None:
    from hqts.cqm.samplers import SimLeapSampler

    sim = SimLeapSampler(latency_s=5.0)
    draws = [sim.delay(s) for s in range(200)]
    assert all(4.0 <= d <= 6.0 for d in draws) and max(draws) - min(draws) > 1.0
    assert draws == [SimLeapSampler(latency_s=5.0).delay(s) for s in range(200)]


def test_leap_sim_answers_after_its_latency_with_leap_fields() -> None:
    from hqts.cqm.models import build_tsptw_cqm
    from hqts.cqm.samplers import SimLeapSampler
    from hqts.model.instance import Instance

    d = np.array([[0, 4, 6], [4, 0, 3], [6, 3, 0]], dtype=float)
    inst = Instance(
        name="s", coords=np.zeros((3, 2)), demand=np.zeros(3), ready=[0, 0, 0],
        due=[100, 100, 100], service=[0, 1, 1], capacity=1e9, num_vehicles=1,
        rounding="exact", distance=d,
    )  # fmt: skip
    ledger = LeapLedger(simulated=True)
    sim = SimLeapSampler(latency_s=0.4, ledger=ledger)
    t0 = time.perf_counter()
    ss = sim.sample(build_tsptw_cqm(inst, [1, 2], "tsptw-arrival"), seed=3)
    took = time.perf_counter() - t0
    assert sim.delay(3) <= took < sim.delay(3) + 0.5
    assert ss.info["simulated"] is True and ss.info["charge_time"] == round(sim.delay(3) * 1e6)
    assert ss.info["problem_id"].startswith("SIMULATED")
    assert ledger.answered == 1 and ledger.charge_time_s == pytest.approx(sim.delay(3), abs=1e-6)


def test_local_samplers_stay_sequential() -> None:
    from hqts.routing.registry import make_router

    for opts in ({"mode": "async"}, {"mode": "concurrent"}, {"concurrency": 8}, {"budget_s": 5.0}):
        with pytest.raises(InputError, match="remote sampler"):
            make_router("cqm", sampler="highs", **opts)  # type: ignore[arg-type]
    assert make_router("cqm", sampler="highs").mode == "sequential"  # type: ignore[attr-defined]
    assert make_router("cqm", sampler="leap-sim").mode == "async"  # type: ignore[attr-defined]
    with pytest.raises(InputError, match="for the cqm router"):
        make_router("classical", mode="async")


def test_solve_refuses_leap_options_it_would_ignore(capsys: pytest.CaptureFixture[str]) -> None:
    from hqts.cli import main

    assert main(["solve", "--leap-mode", "async", "--time-limit", "1"]) == 2
    assert main(["solve", "--router", "cqm", "--sim-latency", "1", "--time-limit", "1"]) == 2
    err = capsys.readouterr().err
    assert "leap" in err and "Traceback" not in err


@pytest.mark.parametrize("mode", ["concurrent", "async"])
def test_a_run_bounded_by_iterations_waits_without_a_deadline(
    mode: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # No time limit: the phase's deadline is infinite, which a timed wait cannot take.
    argv = ["--router", "cqm", "--sampler", "leap-sim", "--sim-latency", "0.1"]
    argv += ["--iterations", "300", "--leap-mode", mode]
    code, _, doc, _ = solve_cli(argv, tmp_path / "r.json", capsys)
    assert code == 0 and doc["iterations"] == 300
    if mode == "concurrent":  # the phase waits for its answers
        assert doc["leap"]["answered"] >= 1
    else:  # the search does not wait: 300 iterations may end before any answer is back
        assert doc["leap"]["problems"] >= 1
