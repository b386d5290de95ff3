"""Leap without waiting (issue #33): concurrent and asynchronous route problems, the Leap
ledger, ``--leap-budget``, the ``leap-sim`` latency double, and no token in any output.

MOCK AT THE CLOUD BOUNDARY ONLY: ``dwave.system.LeapHybridCQMSampler`` (the outermost client
class) is replaced by :class:`LazyLeap`, which does what the real client's ``sample_cqm``
does from the caller's side: it returns at once a :class:`dimod.SampleSet` made with
``SampleSet.from_future`` over a future that a timer resolves after the problem's time limit,
with Leap's timing fields (microseconds) in ``info``, and whose ``cancel()`` is the
cancellation hqts calls. Everything else is real: HiGHS solves the models, and the router,
the dispatcher, the solver and the CLI run as shipped.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from concurrent.futures import Future
from pathlib import Path

import dimod
import numpy as np
import pytest

from hqts.base.errors import InputError
from hqts.cqm.samplers import HighsSampler
from hqts.cqm.samplers.ledger import LeapBudgetSpent, LeapLedger
from tests.cqm._leap_cli import LEAP, solve_cli

SECRET = "DEV-0123456789abcdef-not-a-real-token"


class LazyLeap:
    """Stands in for LeapHybridCQMSampler. ``answer_s``: seconds until an answer (``None``:
    the problem's time limit, as the hybrid solver runs for it); ``min_limit``: its minimum
    time limit. Counts what was submitted, in flight at once, and cancelled."""

    min_limit = 1.0
    answer_s: float | None = None
    lock = threading.Lock()
    submitted: list[float] = []
    futures: list[Future] = []  # type: ignore[type-arg]
    in_flight = 0
    max_in_flight = 0

    def __init__(self, **config: object) -> None:
        assert config.get("token") == SECRET

    def min_time_limit(self, cqm: dimod.ConstrainedQuadraticModel) -> float:
        return LazyLeap.min_limit

    def sample_cqm(self, cqm: dimod.ConstrainedQuadraticModel, time_limit: float, **kw: object):  # type: ignore[no-untyped-def]
        future: Future = Future()  # type: ignore[type-arg]
        with LazyLeap.lock:
            LazyLeap.submitted.append(time_limit)
            LazyLeap.futures.append(future)
            LazyLeap.in_flight += 1
            LazyLeap.max_in_flight = max(LazyLeap.max_in_flight, LazyLeap.in_flight)

        def answer() -> None:
            ss = HighsSampler().sample(cqm)
            micro = int(time_limit * 1e6)
            ss.info.clear()
            ss.info.update(run_time=micro + 1000, charge_time=micro, qpu_access_time=40_000)
            if future.set_running_or_notify_cancel():
                future.set_result(ss)
            with LazyLeap.lock:
                LazyLeap.in_flight -= 1

        delay = time_limit if LazyLeap.answer_s is None else LazyLeap.answer_s
        timer = threading.Timer(delay, answer)
        timer.daemon = True
        timer.start()
        return dimod.SampleSet.from_future(future)


@pytest.fixture
def lazy_leap(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[type[LazyLeap]]:
    import dwave.system

    conf = tmp_path / "dwave.conf"
    conf.write_text("")
    monkeypatch.setenv("DWAVE_CONFIG_FILE", str(conf))
    monkeypatch.setenv("DWAVE_API_TOKEN", SECRET)
    LazyLeap.min_limit, LazyLeap.answer_s = 1.0, None
    LazyLeap.submitted, LazyLeap.futures = [], []
    LazyLeap.in_flight = LazyLeap.max_in_flight = 0
    monkeypatch.setattr(dwave.system, "LeapHybridCQMSampler", LazyLeap)
    yield LazyLeap


@pytest.mark.parametrize("mode", ["concurrent", "async"])
def test_the_deadline_holds_with_concurrent_problems(
    mode: str, lazy_leap: type[LazyLeap], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, elapsed, doc, text = solve_cli(
        [*LEAP, "6", "--leap-mode", mode], tmp_path / "r.json", capsys
    )
    assert code == 0 and doc["feasible"] is True
    assert elapsed < 7.0, elapsed  # limit 6 s (+ slack for a loaded machine)
    leap = doc["leap"]
    assert leap["mode"] == mode and leap["concurrency"] == 4
    assert lazy_leap.max_in_flight >= 2  # several problems at once, not one after another
    assert lazy_leap.max_in_flight <= 4  # never past --leap-concurrency
    assert leap["problems"] == len(lazy_leap.submitted) >= 2
    # Every problem asked for the solver's minimum, not the time left in the run.
    assert set(lazy_leap.submitted) == {1.0}
    assert doc["sampler"] == "leap" and doc["stats"]["router_calls"] >= leap["answered"]
    assert f"leap ({mode}):" in text


def test_the_ledger_is_written_from_the_sample_sets_info(
    lazy_leap: type[LazyLeap], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, doc, _ = solve_cli(
        [*LEAP, "5", "--leap-mode", "concurrent"], tmp_path / "r.json", capsys
    )
    leap = doc["leap"]
    n = leap["answered"]
    assert code == 0 and n >= 1
    assert leap["charge_time_s"] == pytest.approx(1.0 * n)  # 1,000,000 us each
    assert leap["run_time_s"] == pytest.approx(1.001 * n)
    assert leap["qpu_access_time_s"] == pytest.approx(0.04 * n)
    assert leap["wall_waiting_s"] > 0  # concurrent: the search waited for the answers
    assert leap["simulated"] is False and leap["pending_at_end"] == 0
    for key in ("problems", "pending_at_end", "budget_s", "cancelled", "refused_budget"):
        assert key in leap


def test_async_cancels_what_is_pending_at_the_deadline(
    lazy_leap: type[LazyLeap], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    lazy_leap.answer_s = 30.0  # Leap is slow today: no answer comes before the time limit
    code, elapsed, doc, _ = solve_cli(
        [*LEAP, "5", "--leap-mode", "async"], tmp_path / "r.json", capsys
    )
    assert code == 0 and doc["feasible"] is True
    assert elapsed < 6.0, elapsed  # the run did not wait for the pending answers
    leap = doc["leap"]
    assert leap["pending_at_end"] == len(lazy_leap.futures) >= 1
    assert leap["cancelled"] == leap["pending_at_end"]
    assert all(f.cancelled() for f in lazy_leap.futures)  # the client's cancel() was called
    assert leap["pending_limit_s"] == pytest.approx(1.0 * leap["pending_at_end"])
    assert leap["wall_waiting_s"] < 0.5  # async: the search never waited


def test_leap_budget_stops_submissions(
    lazy_leap: type[LazyLeap], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [*LEAP, "5", "--leap-mode", "concurrent", "--leap-budget", "2.5"]
    code, _, doc, _ = solve_cli(argv, tmp_path / "r.json", capsys)
    leap = doc["leap"]
    assert code == 0
    assert len(lazy_leap.submitted) == 2  # 1 s each: a third could pass 2.5 s
    assert leap["refused_budget"] >= 1 and leap["budget_s"] == 2.5
    assert leap["charge_time_s"] <= 2.5


def test_the_budget_counts_pending_problems() -> None:
    ledger = LeapLedger(budget_s=3.0)
    ledger.reserve(2.0)  # pending: not charged yet, but it may be
    with pytest.raises(LeapBudgetSpent, match="could pass it"):
        ledger.reserve(1.5)
    ledger.settle(2.0, {"charge_time": 1_000_000})  # charged 1 s of the 2 s reserved
    ledger.reserve(1.5)
    assert ledger.problems == 2 and ledger.refused_budget == 1


def test_no_token_in_any_output(
    lazy_leap: type[LazyLeap],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    caplog: pytest.LogCaptureFixture,
) -> None:
    import logging

    caplog.set_level(logging.DEBUG)
    out = tmp_path / "r.json"
    argv = [
        *LEAP,
        "5",
        "--leap-mode",
        "async",
        "--leap-budget",
        "3",
        "--sol",
        str(tmp_path / "r.sol"),
    ]
    code, _, doc, text = solve_cli(argv, out, capsys)
    assert code == 0 and doc["leap"]["problems"] >= 1
    assert SECRET not in text and SECRET not in caplog.text
    for f in tmp_path.rglob("*"):
        if f.is_file():
            assert SECRET.encode() not in f.read_bytes(), f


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
