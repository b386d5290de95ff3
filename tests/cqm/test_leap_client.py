"""Leap without waiting (issue #33) through the real dwave-system and dwave-cloud-client code,
with no network.

MOCK AT THE CLOUD BOUNDARY ONLY, one layer below ``tests/cqm/test_leap_async.py``: here
``dwave.system.LeapHybridCQMSampler`` is the real class, and so are the dwave-cloud-client
``Client`` it makes (``Client.from_config`` with the token), the ``CQMSolver`` it picks
(built by the client from the solver description of ``dwave.cloud.testing.mocks``), the
client's ``Future``, its ``sampleset`` and ``cancel()``, and the client's handling of the
server's status messages (``Client._handle_problem_status``). What is replaced are the five
client methods that would talk to SAPI over HTTP (:class:`FakeSapi`): fetching the solver
list, uploading the model, submitting the problem, polling, and sending a cancel. The fake
server solves each uploaded CQM with HiGHS and answers after the problem's time limit (as
the hybrid solver runs for it), with Leap's timing fields in ``info``.
"""

from __future__ import annotations

import concurrent.futures
import json
import logging
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import dimod
import pytest

pytest.importorskip("dwave.system")
pytest.importorskip("dwave.cloud.testing.mocks")

from dwave.cloud.client import Client  # noqa: E402
from dwave.cloud.testing.mocks import hybrid_cqm_solver_data  # noqa: E402

from hqts.cqm.samplers import HighsSampler  # noqa: E402
from tests.cqm._leap_cli import LEAP, leap_config, solve_cli  # noqa: E402

SECRET = "DEV-a1b2c3d4e5f60718-not-a-real-token"


class FakeSapi:
    """The SAPI server, as the client's five network methods see it. Counts what was
    uploaded, submitted, in flight at once, answered and cancelled."""

    min_limit_s = 1.0
    answer_s: float | None = None  # None: after the problem's time limit
    lock = threading.Lock()
    models: dict[str, bytes] = {}
    submitted: list[float] = []
    cancelled: list[str] = []
    tokens: set[str] = set()
    in_flight = 0
    max_in_flight = 0

    @classmethod
    def reset(cls) -> None:
        cls.min_limit_s, cls.answer_s = 1.0, None
        cls.models, cls.submitted, cls.cancelled, cls.tokens = {}, [], [], set()
        cls.in_flight = cls.max_in_flight = 0

    # --- the patched Client methods (self: the real dwave.cloud Client) ---

    @staticmethod
    def fetch_solvers(self: Client, name: str | None = None, refresh_: bool = False) -> list:  # type: ignore[type-arg]
        from dwave.cloud.solver import CQMSolver

        FakeSapi.tokens.add(self.config.token)
        data = hybrid_cqm_solver_data(minimum_time_limit_s=FakeSapi.min_limit_s)
        return [CQMSolver(client=self, data=data)]

    @staticmethod
    def upload_problem_encoded(self: Client, problem: Any, **kw: Any) -> concurrent.futures.Future:  # type: ignore[type-arg]
        problem.seek(0)
        with FakeSapi.lock:
            pid = f"upload-{len(FakeSapi.models)}"
            FakeSapi.models[pid] = problem.read()
        done: concurrent.futures.Future = concurrent.futures.Future()  # type: ignore[type-arg]
        done.set_result(pid)
        return done

    @staticmethod
    def submit(self: Client, body: Any, future: Any) -> None:
        self._jobs.inc()  # as the real _submit does; _handle_problem_status decrements it
        threading.Thread(target=FakeSapi._serve, args=(self, body, future), daemon=True).start()

    @staticmethod
    def poll(self: Client, future: Any) -> None:
        """The fake server pushes the answer itself (see :meth:`_serve`): nothing to poll."""

    @staticmethod
    def cancel(self: Client, id_: str, future: Any) -> None:
        with FakeSapi.lock:
            FakeSapi.cancelled.append(id_)
        msg = {"id": id_, "type": "cqm", "status": "CANCELLED"}
        threading.Thread(target=self._handle_problem_status, args=(msg, future)).start()

    @staticmethod
    def _serve(client: Client, body: Any, future: Any) -> None:
        req = json.loads(body.result())
        limit = float(req["params"]["time_limit"])
        pid = f"problem-{req['data']['data']}"
        with FakeSapi.lock:
            FakeSapi.submitted.append(limit)
            FakeSapi.in_flight += 1
            FakeSapi.max_in_flight = max(FakeSapi.max_in_flight, FakeSapi.in_flight)
            model = FakeSapi.models[req["data"]["data"]]
        base = {"id": pid, "type": "cqm", "solver": {"name": "hybrid_cqm_solver"}}
        client._handle_problem_status({**base, "status": "PENDING"}, future)
        time.sleep(limit if FakeSapi.answer_s is None else FakeSapi.answer_s)
        try:
            if pid in FakeSapi.cancelled:
                return
            ss = HighsSampler().sample(dimod.ConstrainedQuadraticModel.from_file(model))
            micro = int(limit * 1e6)
            ss.info.clear()
            ss.info.update(run_time=micro + 1000, charge_time=micro, qpu_access_time=40_000)
            answer = {"format": "bq", "data": ss.to_serializable()}
            client._handle_problem_status({**base, "status": "COMPLETED", "answer": answer}, future)
        finally:
            with FakeSapi.lock:
                FakeSapi.in_flight -= 1


@pytest.fixture
def sapi(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[type[FakeSapi]]:
    leap_config(monkeypatch, tmp_path, SECRET)
    # Nothing may leave the machine: an endpoint that refuses at once, were a request made.
    monkeypatch.setenv("DWAVE_API_ENDPOINT", "http://127.0.0.1:9/sapi/v2/")
    FakeSapi.reset()
    for name, fake in [
        ("_fetch_solvers", FakeSapi.fetch_solvers),
        ("upload_problem_encoded", FakeSapi.upload_problem_encoded),
        ("_submit", FakeSapi.submit),
        ("_poll", FakeSapi.poll),
        ("_cancel", FakeSapi.cancel),
    ]:
        monkeypatch.setattr(Client, name, fake)
    yield FakeSapi


def test_the_real_client_samples_through_the_fake_server(sapi: type[FakeSapi]) -> None:
    """The boundary itself: the real LeapHybridCQMSampler, lazy sample set, real cancel."""
    from dwave.system import LeapHybridCQMSampler

    cqm = dimod.ConstrainedQuadraticModel()
    x = dimod.Binary("x")
    cqm.set_objective(-x)
    sampler = LeapHybridCQMSampler(token=SECRET)
    assert sampler.min_time_limit(cqm) == pytest.approx(1.0)
    ss = sampler.sample_cqm(cqm, time_limit=1.0)
    assert not ss.done()  # sample_cqm returned before the answer (dimod from_future)
    assert ss.first.sample == {"x": 1} and ss.info["charge_time"] == 1_000_000
    assert sapi.tokens == {SECRET} and sapi.submitted == [1.0]


@pytest.mark.parametrize("mode", ["concurrent", "async"])
def test_the_deadline_holds_with_concurrent_problems(
    mode: str, sapi: type[FakeSapi], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, elapsed, doc, text = solve_cli(
        [*LEAP, "6", "--leap-mode", mode], tmp_path / "r.json", capsys
    )
    assert code == 0 and doc["feasible"] is True
    assert elapsed < 7.0, elapsed  # limit 6 s (+ slack for a loaded machine)
    assert 2 <= sapi.max_in_flight <= 4  # several at once, never past --leap-concurrency
    assert doc["leap"]["problems"] == len(sapi.submitted) >= 2
    assert set(sapi.submitted) == {1.0}  # the solver's minimum, not the time left
    assert doc["sampler"] == "leap" and f"leap ({mode}):" in text


def test_the_ledger_is_written_from_the_sample_sets_info(
    sapi: type[FakeSapi], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, doc, _ = solve_cli(
        [*LEAP, "5", "--leap-mode", "concurrent"], tmp_path / "r.json", capsys
    )
    leap = doc["leap"]
    n = leap["answered"]
    assert code == 0 and n >= 1
    assert leap["charge_time_s"] == pytest.approx(1.0 * n)
    assert leap["run_time_s"] == pytest.approx(1.001 * n)
    assert leap["qpu_access_time_s"] == pytest.approx(0.04 * n)
    assert leap["wall_waiting_s"] > 0 and leap["simulated"] is False


def test_async_cancels_what_is_pending_at_the_deadline(
    sapi: type[FakeSapi], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sapi.answer_s = 30.0  # Leap is slow today: no answer comes before the time limit
    code, elapsed, doc, _ = solve_cli(
        [*LEAP, "5", "--leap-mode", "async"], tmp_path / "r.json", capsys
    )
    assert code == 0 and doc["feasible"] is True
    assert elapsed < 6.0, elapsed
    leap = doc["leap"]
    assert leap["pending_at_end"] == len(sapi.submitted) >= 1
    assert leap["cancelled"] == leap["pending_at_end"]
    # The client's Future.cancel() reached the server (Client._cancel) for each one.
    deadline = time.perf_counter() + 2.0
    while len(sapi.cancelled) < leap["pending_at_end"] and time.perf_counter() < deadline:
        time.sleep(0.05)
    assert len(sapi.cancelled) == leap["pending_at_end"]


def test_leap_budget_stops_submissions(
    sapi: type[FakeSapi], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [*LEAP, "5", "--leap-mode", "concurrent", "--leap-budget", "2.5"]
    code, _, doc, _ = solve_cli(argv, tmp_path / "r.json", capsys)
    leap = doc["leap"]
    assert code == 0
    assert len(sapi.submitted) == 2  # 1 s each: a third could pass 2.5 s
    assert leap["refused_budget"] >= 1 and leap["charge_time_s"] <= 2.5


def test_no_token_in_any_output(
    sapi: type[FakeSapi],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    caplog: pytest.LogCaptureFixture,
) -> None:
    # DEBUG everywhere: the real cloud client logs its configuration, token included.
    caplog.set_level(logging.DEBUG)
    argv = [*LEAP, "8", "--leap-mode", "async", "--sol", str(tmp_path / "r.sol")]
    code, _, doc, text = solve_cli(
        [*argv, "--html", str(tmp_path / "r.html")], tmp_path / "r.json", capsys
    )
    assert code == 0 and doc["leap"]["problems"] >= 1
    assert sapi.tokens == {SECRET}  # the token did reach the client
    assert SECRET not in text and SECRET not in caplog.text
    assert SECRET[4:20] not in caplog.text
    for f in tmp_path.rglob("*"):
        if f.is_file() and f.name != "dwave.conf":
            assert SECRET.encode() not in f.read_bytes(), f


def test_each_problems_client_is_closed(
    sapi: type[FakeSapi], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Each problem makes its own LeapHybridCQMSampler and so its own Client (17 threads).
    # Left open, 9 problems left 153 threads alive after the run.
    before = threading.active_count()
    code, _, doc, _ = solve_cli([*LEAP, "6", "--leap-mode", "async"], tmp_path / "r.json", capsys)
    assert code == 0 and doc["leap"]["problems"] >= 2
    deadline = time.perf_counter() + 5.0  # the clients close in the background
    while threading.active_count() > before + 4 and time.perf_counter() < deadline:
        time.sleep(0.1)
    assert threading.active_count() <= before + 4, threading.active_count()
