"""The samplers behind the CQM/QUBO routers: highs (exact MIP), leap (offline), anneal, qpu."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import dimod
import numpy as np
import pytest
import requests

from hqts.base.errors import InputError, SolverUnavailableError
from hqts.cqm.models import build_tsptw_cqm, decode_tour
from hqts.cqm.qubo import build_position_cqm
from hqts.cqm.samplers import (
    AnnealSampler,
    HighsSampler,
    LeapSampler,
    NonLinearModelError,
    QPUSampler,
    SolverConnectionError,
    make_sampler,
)
from hqts.model.instance import Instance
from hqts.routing.cqm_router import CQMRouter

SECRET = "DEV-0123456789abcdef-not-a-real-token"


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


def linear_cqm() -> dimod.ConstrainedQuadraticModel:
    cqm = dimod.ConstrainedQuadraticModel()
    x, y = dimod.Binaries(["x", "y"])
    i = dimod.Integer("i", lower_bound=0, upper_bound=10)
    r = dimod.Real("r", lower_bound=0, upper_bound=5)
    cqm.set_objective(3 * x + 2 * y + i - r)
    cqm.add_constraint(x + y >= 1, label="one")
    cqm.add_constraint(i + r >= 7.5, label="sum")
    cqm.add_constraint(r - 4 * x <= 0.5, label="link")
    return cqm


# --- highs --------------------------------------------------------------------------------------


def test_highs_solves_a_mixed_model_exactly() -> None:
    ss = HighsSampler().sample(linear_cqm(), time_limit_s=5, seed=1)
    assert ss.info["status"] == "Optimal" and ss.info["sampler"] == "highs"
    assert ss.info["mip_gap"] == pytest.approx(0.0, abs=1e-6)
    best = ss.first
    assert bool(best.is_feasible)
    # A real variable, so no ExactCQMSolver: enumerate x, y, i with the best r for each.
    brute = min(
        3 * x + 2 * y + i - min(5.0, 0.5 + 4 * x)
        for x in (0, 1) for y in (0, 1) for i in range(11)
        if x + y >= 1 and i + min(5.0, 0.5 + 4 * x) >= 7.5
    )  # fmt: skip
    assert best.energy == pytest.approx(brute)


def test_highs_refuses_quadratic_models() -> None:
    cqm = dimod.ConstrainedQuadraticModel()
    x, y = dimod.Binaries(["x", "y"])
    cqm.set_objective(x * y)
    with pytest.raises(NonLinearModelError, match="quadratic"):
        HighsSampler().sample(cqm)
    cqm2 = dimod.ConstrainedQuadraticModel()
    cqm2.set_objective(x + y)
    cqm2.add_constraint(x * y <= 0, label="q")
    with pytest.raises(NonLinearModelError, match="'q'"):
        HighsSampler().sample(cqm2)


def test_highs_infeasible_gives_empty_set_with_is_feasible() -> None:
    cqm = dimod.ConstrainedQuadraticModel()
    x = dimod.Binary("x")
    cqm.set_objective(x)
    cqm.add_constraint(x >= 2, label="impossible")
    ss = HighsSampler().sample(cqm, time_limit_s=2)
    assert len(ss) == 0 and "is_feasible" in ss.record.dtype.names
    assert ss.info["status"] == "Infeasible"


def test_highs_respects_the_time_limit(c101: Instance, c101_solution) -> None:  # type: ignore[no-untyped-def]
    stops = [c for r in c101_solution.routes[:3] for c in r]  # 31 stops: not solved in 0.2 s
    cqm = build_tsptw_cqm(c101, stops, "tsptw-paper")
    ss = HighsSampler().sample(cqm, time_limit_s=0.2, seed=0)
    assert ss.info["runtime_s"] < 5.0
    assert ss.info["time_limit_s"] == 0.2


def test_highs_prints_nothing(capfd: pytest.CaptureFixture[str]) -> None:
    HighsSampler().sample(linear_cqm(), time_limit_s=2)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_make_sampler_names() -> None:
    assert make_sampler("highs").name == "highs"
    assert make_sampler("anneal", num_reads=3).name == "anneal"
    with pytest.raises(InputError, match="highs"):
        make_sampler("gurobi")


# --- leap, offline ------------------------------------------------------------------------------
#
# The ONE place where mocks are allowed: D-Wave Leap is a paid network service, so these tests
# replace `dwave.system.LeapHybridCQMSampler` by a local fake (monkeypatch) and never touch the
# network. The fake solves with HiGHS so that the rest of the pipeline sees real samples.


class FakeHybrid:
    """Stands in for LeapHybridCQMSampler; records what it was asked."""

    calls: list[dict[str, object]] = []
    failures: list[BaseException] = []
    min_limit = 5.0

    def __init__(self, **config: object) -> None:
        FakeHybrid.calls.append({"config": dict(config)})
        if FakeHybrid.failures:
            raise FakeHybrid.failures.pop(0)

    def min_time_limit(self, cqm: dimod.ConstrainedQuadraticModel) -> float:
        return self.min_limit

    def sample_cqm(self, cqm: dimod.ConstrainedQuadraticModel, time_limit: float, **kw: object):  # type: ignore[no-untyped-def]
        FakeHybrid.calls[-1].update(time_limit=time_limit, **kw)
        ss = HighsSampler().sample(cqm)
        ss.info.clear()
        ss.info.update(problem_id="fake-123", run_time=5_000_000, charge_time=5_000_000)
        return ss


@pytest.fixture
def no_dwave_config(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """No token anywhere: empty env, an empty config file, a fresh home."""
    monkeypatch.delenv("DWAVE_API_TOKEN", raising=False)
    conf = tmp_path / "dwave.conf"
    conf.write_text("")
    monkeypatch.setenv("DWAVE_CONFIG_FILE", str(conf))
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    return conf


@pytest.fixture
def fake_leap(monkeypatch: pytest.MonkeyPatch, no_dwave_config: Path) -> type[FakeHybrid]:
    import dwave.system

    FakeHybrid.calls = []
    FakeHybrid.failures = []
    monkeypatch.setattr(dwave.system, "LeapHybridCQMSampler", FakeHybrid)
    monkeypatch.setenv("DWAVE_API_TOKEN", SECRET)
    return FakeHybrid


def test_leap_request(fake_leap: type[FakeHybrid], caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.DEBUG)
    inst = small_instance()
    cqm = build_tsptw_cqm(inst, [1, 2, 3], "tsptw-arrival")
    ss = LeapSampler(backoff_s=0).sample(cqm, time_limit_s=1.0, seed=7)
    call = fake_leap.calls[-1]
    assert call["config"] == {"token": SECRET}
    assert call["time_limit"] == 5.0  # raised to min_time_limit(cqm)
    assert call["label"] == "hqts"
    assert ss.info["sampler"] == "leap" and ss.info["problem_id"] == "fake-123"
    assert ss.info["time_limit_s"] == 5.0 and ss.info["min_time_limit_s"] == 5.0
    assert bool(ss.first.is_feasible)
    assert decode_tour(ss.first.sample, [1, 2, 3]) is not None
    assert SECRET not in caplog.text and SECRET not in json.dumps(ss.info, default=str)


def test_leap_without_token_says_how_to_set_one(no_dwave_config: Path) -> None:
    with pytest.raises(SolverUnavailableError, match="DWAVE_API_TOKEN") as err:
        LeapSampler().sample(linear_cqm())
    assert "dwave config create" in str(err.value)


def test_qpu_without_token_raises_the_same(no_dwave_config: Path) -> None:
    with pytest.raises(SolverUnavailableError, match="DWAVE_API_TOKEN"):
        QPUSampler().sample(build_position_cqm(small_instance(), [1, 2]))


def test_leap_token_from_config_file(
    fake_leap: type[FakeHybrid], no_dwave_config: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DWAVE_API_TOKEN")
    no_dwave_config.write_text(f"[defaults]\ntoken = {SECRET}\n")
    LeapSampler().sample(linear_cqm())
    assert fake_leap.calls[-1]["config"] == {"token": SECRET}


def test_leap_retries_network_errors(
    fake_leap: type[FakeHybrid], caplog: pytest.LogCaptureFixture
) -> None:
    fake_leap.failures = [
        requests.exceptions.ConnectionError(f"cannot connect (token={SECRET})"),
        ConnectionResetError("reset"),
    ]
    ss = LeapSampler(retries=3, backoff_s=0).sample(linear_cqm())
    assert ss.info["attempts"] == 3
    assert "attempt 1/3 failed" in caplog.text
    assert SECRET not in caplog.text


def test_leap_gives_up_after_bounded_retries(fake_leap: type[FakeHybrid]) -> None:
    fake_leap.failures = [requests.exceptions.ConnectionError(f"down {SECRET}")] * 5
    with pytest.raises(SolverConnectionError, match="after 2 attempts") as err:
        LeapSampler(retries=2, backoff_s=0).sample(linear_cqm())
    assert SECRET not in str(err.value)
    assert len(fake_leap.calls) == 2


def test_leap_rejected_token_is_not_retried(fake_leap: type[FakeHybrid]) -> None:
    from dwave.cloud.exceptions import SolverAuthenticationError

    fake_leap.failures = [SolverAuthenticationError("invalid token")] * 3
    with pytest.raises(SolverUnavailableError, match="rejected"):
        LeapSampler(retries=3, backoff_s=0).sample(linear_cqm())
    assert len(fake_leap.calls) == 1


def test_leap_fallback_to_highs_is_recorded(fake_leap: type[FakeHybrid]) -> None:
    fake_leap.failures = [requests.exceptions.ConnectionError("down")] * 5
    router = CQMRouter(sampler=LeapSampler(retries=2, backoff_s=0), fallback="highs")
    res = router.route(small_instance(), [3, 1, 2], np.random.default_rng(0))
    assert res.sampler == "highs"  # what really ran
    assert res.info["fallback_used"] is True and res.info["requested_sampler"] == "leap"
    assert res.info["feasible_sample"] is True
    assert sorted(res.route) == [1, 2, 3]


def test_leap_failure_without_fallback_raises(fake_leap: type[FakeHybrid]) -> None:
    fake_leap.failures = [requests.exceptions.ConnectionError("down")] * 5
    router = CQMRouter(sampler=LeapSampler(retries=2, backoff_s=0))
    with pytest.raises(SolverConnectionError):
        router.route(small_instance(), [3, 1, 2], np.random.default_rng(0))


# --- anneal -------------------------------------------------------------------------------------


def test_anneal_same_seed_same_samples() -> None:
    cqm = build_position_cqm(small_instance(), [1, 2, 3])
    a = AnnealSampler(num_reads=10, num_sweeps=200).sample(cqm, seed=42)
    b = AnnealSampler(num_reads=10, num_sweeps=200).sample(cqm, seed=42)
    assert np.array_equal(a.record.sample, b.record.sample)
    assert "is_feasible" in a.record.dtype.names and "penalized_energy" in a.record.dtype.names
    assert a.info["sampler"] == "anneal" and a.info["penalty"] > 0


def test_anneal_finds_the_tsp_optimum_on_three_stops() -> None:
    inst = small_instance()
    cqm = build_position_cqm(inst, [1, 2, 3])
    ss = AnnealSampler(num_reads=50).sample(cqm, seed=1).filter(lambda d: d.is_feasible)
    exact = dimod.ExactCQMSolver().sample_cqm(cqm).filter(lambda d: d.is_feasible)
    assert ss.first.energy == pytest.approx(exact.first.energy)


def test_anneal_refuses_real_variables() -> None:
    with pytest.raises(SolverUnavailableError, match="binary"):
        AnnealSampler(num_reads=1).sample(linear_cqm())


def test_polish_repairs_continuous_values(c101: Instance, c101_solution) -> None:  # type: ignore[no-untyped-def]
    """With the binaries of a feasible route fixed, the LP re-solve finds feasible times."""
    from hqts.cqm.models import route_sample
    from hqts.cqm.samplers.highs import _polish, to_highs

    stops = list(c101_solution.routes[1])
    cqm = build_tsptw_cqm(c101, stops, "tsptw-arrival")
    model = to_highs(cqm)
    sample = route_sample(c101, stops, stops, "tsptw-arrival")
    values = np.array([sample.get(str(v), 0.0) for v in model.labels])
    values[~model.integer] = 0.0  # times wiped out: infeasible
    assert not cqm.check_feasible(dict(zip(model.labels, values, strict=True)))
    fixed = _polish(model, values)
    assert cqm.check_feasible(dict(zip(model.labels, fixed, strict=True)))
