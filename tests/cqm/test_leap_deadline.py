"""Leap under a time limit, what a result says ran, and the token out of every log
(issue #12, items 6, 7, 8).

The D-Wave Leap cloud is the one boundary these tests replace: `dwave.system.
LeapHybridCQMSampler` (the outermost client class) is patched with fakes that hang or refuse,
as in ``tests/test_cqm_samplers.py``. Everything else is real: HiGHS, the router, the solver,
the CLI. The redaction tests also run the real dwave-cloud-client, unpatched, in a child
process: this machine has no route to D-Wave, so it fails to connect, after logging its
configuration (token included) at DEBUG.
"""

from __future__ import annotations

import io
import json
import logging
import os
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import dimod
import numpy as np
import pytest
import requests

from hqts.cqm.models import build_tsptw_cqm
from hqts.cqm.samplers import HighsSampler, LeapSampler
from hqts.cqm.samplers.cloud import DeadlineReached, with_retries
from hqts.model.instance import Instance
from hqts.routing.cqm_router import CQMRouter
from tests.cqm._leap_cli import leap_config

SECRET = "DEV-fedcba9876543210-not-a-real-token"
ROOT = Path(__file__).resolve().parents[2]


def small_instance() -> Instance:
    d = np.array([[0, 4, 6, 5], [4, 0, 3, 7], [6, 3, 0, 2], [5, 7, 2, 0]], dtype=float)
    return Instance(
        name="s",
        coords=np.zeros((4, 2)),
        demand=np.zeros(4),
        ready=[0, 0, 0, 0],
        due=[100, 100, 100, 100],
        service=[0, 1, 1, 1],
        capacity=1e9,
        num_vehicles=1,
        rounding="exact",
        distance=d,
    )


def small_cqm() -> dimod.ConstrainedQuadraticModel:
    return build_tsptw_cqm(small_instance(), [1, 2, 3], "tsptw-arrival")


class FakeLeap:
    """Stands in for LeapHybridCQMSampler. ``mode``: ``hang`` (the constructor blocks, as
    a client with no network does for minutes), ``refuse`` (connection refused at once) or
    ``ok`` (solves with HiGHS, minimum run time ``min_limit``)."""

    mode = "ok"
    min_limit = 5.0
    release = threading.Event()
    made: list[float] = []
    submitted: list[float] = []

    def __init__(self, **config: object) -> None:
        FakeLeap.made.append(time.perf_counter())
        if FakeLeap.mode == "hang":
            FakeLeap.release.wait(30)  # released at teardown
            raise requests.exceptions.ConnectionError("gave up")
        if FakeLeap.mode == "refuse":
            raise requests.exceptions.ConnectionError(f"refused (token={SECRET})")

    def min_time_limit(self, cqm: dimod.ConstrainedQuadraticModel) -> float:
        return FakeLeap.min_limit

    def sample_cqm(self, cqm: dimod.ConstrainedQuadraticModel, time_limit: float, **kw: object):  # type: ignore[no-untyped-def]
        FakeLeap.submitted.append(time_limit)
        ss = HighsSampler().sample(cqm)
        ss.info.clear()
        return ss


@pytest.fixture
def fake_leap(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[type[FakeLeap]]:
    import dwave.system

    leap_config(monkeypatch, tmp_path, SECRET)
    FakeLeap.mode, FakeLeap.min_limit = "ok", 5.0
    FakeLeap.made, FakeLeap.submitted = [], []
    FakeLeap.release = threading.Event()
    monkeypatch.setattr(dwave.system, "LeapHybridCQMSampler", FakeLeap)
    yield FakeLeap
    FakeLeap.release.set()  # let abandoned calls end


# --- item 8: the deadline holds with the cloud ---------------------------------------------------


def test_a_hanging_client_is_abandoned_at_the_deadline(fake_leap: type[FakeLeap]) -> None:
    fake_leap.mode = "hang"
    t0 = time.perf_counter()
    with pytest.raises(DeadlineReached, match="did not answer"):
        LeapSampler().sample(small_cqm(), time_limit_s=1.0, deadline=t0 + 1.0)
    assert time.perf_counter() - t0 < 1.5  # a loaded machine: some slack
    assert len(fake_leap.made) == 1  # no retry after the deadline


def test_retries_and_back_off_stop_before_the_deadline(fake_leap: type[FakeLeap]) -> None:
    fake_leap.mode = "refuse"
    t0 = time.perf_counter()
    with pytest.raises(DeadlineReached, match="no time left to retry after 2 attempt") as err:
        LeapSampler(retries=5, backoff_s=0.5).sample(small_cqm(), deadline=t0 + 1.2)
    # attempt 1, 0.5 s back-off, attempt 2; a 1 s back-off would end past the deadline
    assert time.perf_counter() - t0 < 1.2
    assert len(fake_leap.made) == 2
    assert SECRET not in str(err.value)


def test_no_problem_is_submitted_that_cannot_end_in_time(fake_leap: type[FakeLeap]) -> None:
    fake_leap.min_limit = 5.0
    with pytest.raises(DeadlineReached, match="needs at least 5 s"):
        LeapSampler().sample(small_cqm(), time_limit_s=3.0, deadline=time.perf_counter() + 3.0)
    assert fake_leap.submitted == []
    # With room, the run time asked is cut to what fits before the deadline.
    LeapSampler(overhead_s=1.0).sample(
        small_cqm(), time_limit_s=60.0, deadline=time.perf_counter() + 10.0
    )
    assert len(fake_leap.submitted) == 1 and 5.0 <= fake_leap.submitted[0] <= 9.0


def test_without_a_deadline_retries_are_unchanged() -> None:
    calls: list[int] = []

    def flaky() -> str:
        calls.append(1)
        if len(calls) < 3:
            raise ConnectionResetError("reset")
        return "done"

    assert with_retries("svc", flaky, None, retries=3, backoff_s=0) == ("done", 3)


def test_router_falls_back_within_the_time_left(fake_leap: type[FakeLeap]) -> None:
    fake_leap.mode = "hang"
    router = CQMRouter(sampler="leap", fallback="highs")
    t0 = time.perf_counter()
    res = router.route(small_instance(), [3, 1, 2], np.random.default_rng(0), time_limit_s=2.0)
    assert time.perf_counter() - t0 < 2.5
    assert res.sampler == "highs" and res.info["fallback_used"] is True
    assert "time limit" in str(res.info["fallback_reason"])
    assert router.usage.fallback_calls == 1 and router.usage.ran == {"highs": 1}


def test_an_iteration_bounded_run_sends_leap_a_finite_time_limit(
    fake_leap: type[FakeLeap],
) -> None:
    # Without --time-limit the solver gives the router math.inf seconds.
    router = CQMRouter(sampler="leap", fallback="highs")
    res = router.route(small_instance(), [3, 1, 2], np.random.default_rng(0), time_limit_s=np.inf)
    assert res.sampler == "leap" and fake_leap.submitted == [5.0]  # the model's minimum


def test_router_without_fallback_keeps_the_route_at_the_deadline(
    fake_leap: type[FakeLeap],
) -> None:
    fake_leap.mode = "hang"
    router = CQMRouter(sampler="leap")
    t0 = time.perf_counter()
    res = router.route(small_instance(), [3, 1, 2], np.random.default_rng(0), time_limit_s=1.0)
    assert time.perf_counter() - t0 < 1.5  # a loaded machine: some slack
    assert res.route == (3, 1, 2) and res.sampler is None  # nothing ran, and it says so
    assert res.info["status"] == "not-solved" and res.info["fallback_used"] is False
    assert router.usage.kept_calls == 1 and router.usage.ran == {}


def test_qubo_router_on_a_hanging_qpu_keeps_the_route_at_the_deadline(
    fake_leap: type[FakeLeap], monkeypatch: pytest.MonkeyPatch
) -> None:
    import dwave.system

    from hqts.routing.cqm_router import QUBORouter

    fake_leap.mode = "hang"
    monkeypatch.setattr(dwave.system, "DWaveSampler", FakeLeap)  # the QPU client, same fake
    router = QUBORouter(sampler="qpu")
    t0 = time.perf_counter()
    res = router.route(small_instance(), [2, 3, 1], np.random.default_rng(0), time_limit_s=1.0)
    assert time.perf_counter() - t0 < 1.5  # a loaded machine: some slack
    assert res.route == (2, 3, 1) and res.sampler is None
    assert res.info["status"] == "not-solved" and router.usage.kept_calls == 1


def _solve_cli(argv: list[str], out: Path) -> tuple[int, float, dict[str, object]]:
    from hqts.cli import main

    t0 = time.perf_counter()
    code = main(["solve", *argv, "--quiet", "--json", str(out)])
    return code, time.perf_counter() - t0, json.loads(out.read_text())


@pytest.mark.parametrize("mode", ["hang", "refuse"])
def test_solve_with_fallback_holds_the_time_limit_and_says_what_ran(
    mode: str, fake_leap: type[FakeLeap], tmp_path: Path
) -> None:
    from hqts.pipeline.warmup import warmup

    warmup()  # compiled kernels: the time limit below is then the whole command's
    fake_leap.mode = mode
    argv = ["--router", "cqm", "--sampler", "leap", "--fallback", "highs", "--time-limit", "3"]
    argv += ["--leap-mode", "sequential"]  # the search waits for each call (async: see below)
    code, elapsed, doc = _solve_cli(argv, tmp_path / "r.json")
    assert code == 0
    assert elapsed < 4.0, elapsed  # limit 3 s (+ slack for a loaded machine)
    calls = doc["stats"]["calls"]  # type: ignore[index]
    # Leap never ran. A call that starts when the run's time limit is all but spent has no
    # time left for the fallback either: it keeps its route and says nothing ran (None).
    ran = [c for c in calls if c["sampler"] is not None]
    assert ran and all(c["sampler"] == "highs" for c in ran)
    assert calls[: len(ran)] == ran  # routes kept only once the time is spent, at the end
    assert doc["kept_calls"] == len(calls) - len(ran)
    assert doc["sampler"] == "highs" and doc["requested_sampler"] == "leap"
    assert doc["fallback_used"] is True and doc["fallback_calls"] == len(ran)
    assert doc["sampler_calls"] == {"highs": len(ran)}
    assert "time limit" in str(doc["fallback_reason"]) or "retry" in str(doc["fallback_reason"])


def test_solve_without_fallback_keeps_routes_and_holds_the_time_limit(
    fake_leap: type[FakeLeap], tmp_path: Path
) -> None:
    from hqts.pipeline.warmup import warmup

    warmup()
    fake_leap.mode = "hang"
    argv = [
        "--router",
        "cqm",
        "--sampler",
        "leap",
        "--time-limit",
        "3",
        "--leap-mode",
        "sequential",
    ]
    code, elapsed, doc = _solve_cli(argv, tmp_path / "r.json")
    assert elapsed < 4.0, elapsed  # limit 3 s (+ slack for a loaded machine)
    assert code == 0 and doc["feasible"] is True
    assert doc["sampler"] is None and doc["requested_sampler"] == "leap"  # Leap never ran
    assert doc["fallback_used"] is False and doc["kept_calls"] >= 1  # type: ignore[operator]


# --- item 7: the bench records formulation and sampler -------------------------------------------


@pytest.mark.solomon
def test_bench_cqm_rows_record_formulation_and_sampler(solomon_dir: Path) -> None:
    from hqts.experiments.runs import RunSpec, execute

    row = execute(RunSpec(str(solomon_dir / "C101.vrp"), "hqts", 1, 1.0, "cqm:tsptw-arrival"))
    assert row.ok, row.error
    info = json.loads(row.info)
    assert info["formulation"] == "tsptw-arrival"
    assert info["sampler"] == "highs" and info["requested_sampler"] == "highs"
    assert info["fallback_used"] is False and info["fallback_calls"] == 0


@pytest.mark.solomon
def test_a_bench_run_where_leap_never_ran_is_not_counted_as_leap(
    solomon_dir: Path, fake_leap: type[FakeLeap]
) -> None:
    from hqts.experiments.reports import summarize
    from hqts.experiments.runs import RunSpec, execute

    fake_leap.mode = "hang"
    spec = RunSpec(str(solomon_dir / "C101.vrp"), "hqts", 1, 1.5, "cqm:tsptw-arrival:leap")
    t0 = time.perf_counter()
    row = execute(spec)
    assert time.perf_counter() - t0 < 4.0
    assert "sampler leap never ran" in row.error  # a failed run, not a Leap result
    assert row.solution and row.distance is not None  # the answer is still on record
    info = json.loads(row.info)
    # Async (the default): calls unanswered at the end are pending, not kept.
    assert info["sampler"] is None
    assert info["kept_calls"] + info["leap"]["pending_at_end"] >= 1
    s = summarize([row])
    assert s.feasible[("all", "hqts/cqm:tsptw-arrival:leap")] == (0, 1)
    assert ("all", "hqts/cqm:tsptw-arrival:leap") not in s.mean_gap


# --- item 6: the token is in no log record -------------------------------------------------------


def test_every_logger_and_handler_is_redacted(monkeypatch: pytest.MonkeyPatch) -> None:
    from hqts.base.redact import install

    monkeypatch.setenv("DWAVE_API_TOKEN", SECRET)
    install()
    root_out, dwave_out = io.StringIO(), io.StringIO()
    root_h, dwave_h = logging.StreamHandler(root_out), logging.StreamHandler(dwave_out)
    dwave_logger = logging.getLogger("dwave.cloud.client.base")
    logging.getLogger().addHandler(root_h)
    # added after install(), as dwave-cloud-client does with DWAVE_LOG_LEVEL
    logging.getLogger("dwave.cloud").addHandler(dwave_h)
    old_level = dwave_logger.level
    dwave_logger.setLevel(logging.DEBUG)
    try:
        dwave_logger.debug("Config loaded: %r", {"token": SECRET, "client": "hybrid"})
        dwave_logger.debug("headers %s", {"X-Auth-Token": "other-secret-value-42"})
        try:
            raise RuntimeError(f"bad token {SECRET}")
        except RuntimeError:
            dwave_logger.exception("request failed")
    finally:
        logging.getLogger().removeHandler(root_h)
        logging.getLogger("dwave.cloud").removeHandler(dwave_h)
        dwave_logger.setLevel(old_level)
    for text in (root_out.getvalue(), dwave_out.getvalue()):
        assert "Config loaded: {'token': '***', 'client': 'hybrid'}" in text
        assert SECRET not in text and "other-secret-value-42" not in text
        assert "RuntimeError: bad token ***" in text


def test_vv_with_the_real_cloud_client_never_shows_the_token(tmp_path: Path) -> None:
    # No mock here: the real dwave-cloud-client runs and cannot reach Leap from this machine.
    # DWAVE_LOG_LEVEL=debug makes it add a stderr handler of its own to `dwave.cloud`; its
    # records also reach hqts's handler (-vv), so both outputs are checked. The limit leaves
    # the client time to start on a loaded machine (its import alone can take seconds).
    env = {k: v for k, v in os.environ.items() if not k.startswith("DWAVE")}
    conf = tmp_path / "dwave.conf"
    conf.write_text("")
    env.update(
        DWAVE_API_TOKEN=SECRET,
        DWAVE_CONFIG_FILE=str(conf),
        DWAVE_LOG_LEVEL="debug",
        HOME=str(tmp_path),
        XDG_CACHE_HOME=str(tmp_path / "cache"),
        XDG_CONFIG_HOME=str(tmp_path / "config"),
        PYTHONPATH=str(ROOT),
    )
    out = tmp_path / "r.json"
    argv = [sys.executable, "-m", "hqts", "-vv", "solve", "--router", "cqm", "--sampler"]
    argv += ["leap", "--fallback", "highs", "--time-limit", "8", "--json", str(out)]
    # Sequential: the search waits for the client, which then surely logs its configuration
    # before the run ends (async calls may still be importing it at the time limit).
    argv += ["--leap-mode", "sequential"]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    elapsed = time.perf_counter() - t0
    logs = proc.stdout + proc.stderr
    # The records that used to hold the token were emitted, through both handlers:
    assert "DEBUG dwave.cloud.client.base: Config loaded: {'token': '***'" in logs  # hqts's
    assert "dwave.cloud.client.base DEBUG" in logs  # dwave-cloud-client's own handler
    assert SECRET not in logs
    for f in tmp_path.rglob("*"):
        if f.is_file():
            assert SECRET.encode() not in f.read_bytes(), f
    assert elapsed < 30, elapsed  # 8 s limit; the old retries alone took 36 s


# --- issue #30, item 4: a token with whitespace around it leaks in no form ----------------------

#: What `export DWAVE_API_TOKEN="$(cat token.txt)"` gives for a CRLF file with a leading tab.
RAW_TOKEN = f"\t{SECRET}\r\n"


def token_forms(raw: str) -> set[str]:
    """Every form of a token that must not be shown: as given, stripped, their ``repr``,
    and every run of 8 of its characters."""
    clean = raw.strip()
    forms = {raw, clean, repr(raw), repr(clean)}
    return forms | {clean[i : i + 8] for i in range(len(clean) - 7)}


def assert_no_token(text: str, raw: str = RAW_TOKEN) -> None:
    shown = sorted(f for f in token_forms(raw) if f in text)
    assert not shown, shown


def test_the_token_is_stripped_of_whitespace(monkeypatch: pytest.MonkeyPatch) -> None:
    from hqts.cqm.samplers.cloud import require_token, resolve_token

    monkeypatch.setenv("DWAVE_API_TOKEN", RAW_TOKEN)
    assert resolve_token() == SECRET
    assert require_token() == SECRET
    assert require_token(f"  {SECRET}\n") == SECRET
    monkeypatch.setenv("DWAVE_API_TOKEN", " \r\n")  # only whitespace: no token
    monkeypatch.setenv("DWAVE_CONFIG_FILE", os.devnull)
    assert resolve_token() is None


def test_the_http_librarys_error_shows_no_form_of_the_token() -> None:
    # The real requests library refuses a header with CR/LF and quotes its repr; no network.
    def request() -> None:
        req = requests.Request("GET", "http://127.0.0.1:9/", headers={"X-Auth-Token": RAW_TOKEN})
        requests.Session().prepare_request(req)

    with pytest.raises(Exception) as err:
        with_retries("D-Wave Leap", request, RAW_TOKEN, retries=1)
    assert "InvalidHeader" in str(err.value)
    assert_no_token(str(err.value))


def test_a_fragment_of_the_token_is_redacted() -> None:
    from hqts.base.redact import add_secret, redact_text

    add_secret(RAW_TOKEN)
    text = redact_text(f"cut: {SECRET[2:13]}| split: {SECRET[:20]}\n{SECRET[20:]} ok")
    assert_no_token(text)
    assert text.startswith("cut: ***| split: ***") and text.endswith(" ok")
    assert redact_text("an ordinary line, 42 tokens") == "an ordinary line, 42 tokens"


def _real_client_env(tmp_path: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("DWAVE")}
    conf = tmp_path / "dwave.conf"
    conf.write_text("")
    env.update(
        DWAVE_API_TOKEN=RAW_TOKEN,
        DWAVE_CONFIG_FILE=str(conf),
        HOME=str(tmp_path),
        XDG_CACHE_HOME=str(tmp_path / "cache"),
        XDG_CONFIG_HOME=str(tmp_path / "config"),
        PYTHONPATH=str(ROOT),
    )
    return env


def test_a_crlf_token_with_the_real_cloud_client_leaks_nowhere(tmp_path: Path) -> None:
    # No mock: the real dwave-cloud-client and requests, with no route to D-Wave. Before,
    # requests refused the CRLF header and its message (the token's repr) reached
    # fallback_reason in --json and stderr.
    out = tmp_path / "t.json"
    argv = [sys.executable, "-m", "hqts", "tsptw", str(ROOT / "hqts" / "data" / "demo.vrp")]
    argv += ["--customers", "1,2,3,4", "--router", "cqm", "--sampler", "leap"]
    argv += ["--fallback", "highs", "--time-limit", "6", "--json", str(out)]
    env = _real_client_env(tmp_path)
    proc = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    doc = json.loads(out.read_text())
    assert doc["info"]["fallback_used"] is True and doc["sampler"] == "highs"  # Leap was tried
    assert_no_token(proc.stdout + proc.stderr + out.read_text())
    for f in tmp_path.rglob("*"):
        if f.is_file() and f.name != "dwave.conf":
            assert_no_token(f.read_bytes().decode("utf-8", "replace"))


@pytest.mark.parametrize("mode", ["sequential", "async"])
def test_a_crlf_token_reaches_no_result_json_nor_html(
    mode: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    from hqts.cli import main
    from hqts.pipeline.warmup import warmup

    warmup()
    for key, value in _real_client_env(tmp_path).items():
        if key.startswith("DWAVE") or key in ("HOME", "XDG_CACHE_HOME", "XDG_CONFIG_HOME"):
            monkeypatch.setenv(key, value)
    js, page = tmp_path / "r.json", tmp_path / "r.html"
    argv = ["solve", "--router", "cqm", "--sampler", "leap", "--fallback", "highs"]
    argv += ["--iterations", "3", "--time-limit", "6", "--json", str(js), "--html", str(page)]
    assert main([*argv, "--leap-mode", mode]) == 0
    captured = capsys.readouterr()
    doc = json.loads(js.read_text())
    assert doc["requested_sampler"] == "leap"
    if mode == "sequential":  # the one call fell back, with the client's error as its reason
        assert doc["fallback_reason"]
    assert_no_token(captured.out + captured.err + js.read_text() + page.read_text())


@pytest.mark.parametrize("fallback", [[], ["--fallback", "highs"]])
def test_async_solve_on_a_hanging_client_holds_the_time_limit(
    fallback: list[str], fake_leap: type[FakeLeap], tmp_path: Path
) -> None:
    from hqts.pipeline.warmup import warmup

    warmup()
    fake_leap.mode = "hang"
    argv = ["--router", "cqm", "--sampler", "leap", "--time-limit", "3", *fallback]
    code, elapsed, doc = _solve_cli(argv, tmp_path / "r.json")
    assert code == 0 and doc["feasible"] is True
    assert elapsed < 4.0, elapsed  # the search never waited for the hung client
    leap = doc["leap"]  # type: ignore[index]
    assert leap["mode"] == "async" and leap["wall_waiting_s"] < 0.5
    assert leap["answered"] == 0 and leap["charge_time_s"] == 0
    # What the JSON says ran is what was collected: the usage counts agree with the calls.
    calls = doc["stats"]["calls"]  # type: ignore[index]
    assert doc["fallback_calls"] == sum(1 for c in calls if c["sampler"] == "highs")
    assert doc["kept_calls"] == sum(1 for c in calls if c["sampler"] is None)
