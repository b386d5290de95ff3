"""``hqts solve`` and ``hqts check`` as a user runs them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hqts.cli import main
from hqts.cli.common import demo_path
from hqts.instance_io import read_instance
from hqts.solution import read_solution
from tests._paths import solomon


def test_demo_solve_writes_everything(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    js, sol, png = tmp_path / "o.json", tmp_path / "o.sol", tmp_path / "o.png"
    rc = main(
        ["solve", "--iterations", "300", "--seed", "2", "--quiet",
         "--json", str(js), "--sol", str(sol), "--plot", str(png)]
    )  # fmt: skip
    assert rc == 0
    doc = json.loads(js.read_text())
    for key in ("instance", "distance", "num_routes", "routes", "feasible", "runtime_s",
                "iterations", "seed", "router", "bks", "gap_pct", "stats"):  # fmt: skip
        assert key in doc
    assert doc["feasible"] and doc["iterations"] == 300 and doc["seed"] == 2
    assert doc["bks"] is None and doc["gap_pct"] is None  # generated instance: no BKS
    assert doc["num_routes"] == len(doc["routes"])
    for k in ("construction_s", "tabu_s", "routing_s", "router_calls", "cache_hits", "repairs"):
        assert k in doc["stats"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The .sol file passes the independent checker with the same distance.
    assert main(["check", str(demo_path()), str(sol), "--summary"]) == 0
    assert abs(read_solution(sol).cost - doc["distance"]) < 0.05
    assert "distance" in capsys.readouterr().out


def test_gap_is_reported_when_a_sol_lies_beside_the_instance(tmp_path: Path) -> None:
    js = tmp_path / "r.json"
    rc = main(["solve", str(solomon("R101.vrp")), "--iterations", "200", "--quiet",
               "--json", str(js)])  # fmt: skip
    assert rc == 0
    doc = json.loads(js.read_text())
    assert doc["bks"] == 1637.7
    assert doc["gap_pct"] == pytest.approx(100 * (doc["distance"] - 1637.7) / 1637.7, abs=1e-3)


def test_same_seed_and_iterations_give_the_same_routes(tmp_path: Path) -> None:
    docs = []
    for k in range(2):
        js = tmp_path / f"{k}.json"
        main(["solve", "--iterations", "250", "--seed", "5", "--quiet", "--json", str(js)])
        docs.append(json.loads(js.read_text()))
    assert docs[0]["routes"] == docs[1]["routes"]


def test_check_reports_violations_with_exit_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = read_instance(demo_path())
    bad = tmp_path / "bad.sol"
    # Everyone on one route: overloaded and late.
    bad.write_text("Route #1: " + " ".join(map(str, range(1, inst.num_customers + 1))) + "\n")
    assert main(["check", str(demo_path()), str(bad)]) == 1
    out = capsys.readouterr().out
    assert "exceeds capacity" in out and "after its due date" in out


def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["solve", str(tmp_path / "missing.vrp"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.vrp" in err[0]
    sol = tmp_path / "x.sol"
    sol.write_text("Route #1: 1 two 3\n")
    assert main(["check", str(demo_path()), str(sol)]) == 2
    err = capsys.readouterr().err.strip()
    assert f"{sol}:1:" in err and "two" in err


def test_warm_start_from_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    js = tmp_path / "w.json"
    bks = solomon("R101.sol")
    rc = main(["solve", str(solomon("R101.vrp")), "--initial", str(bks), "--iterations", "100",
               "--quiet", "--json", str(js)])  # fmt: skip
    assert rc == 0
    assert json.loads(js.read_text())["distance"] <= 1637.7 + 1e-6


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_still_writes_the_best_solution(tmp_path: Path) -> None:
    sol, js = tmp_path / "int.sol", tmp_path / "int.json"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "hqts", "solve", str(solomon("R101.vrp")), "--time-limit", "60",
         "--quiet", "--sol", str(sol), "--json", str(js)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
    )  # fmt: skip
    time.sleep(6.0)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err.decode()
    doc = json.loads(js.read_text())
    assert doc["interrupted"] and doc["feasible"] and doc["runtime_s"] < 30
    assert sol.exists()


def test_cloud_sampler_without_token_exits_2_before_searching(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DWAVE_API_TOKEN", raising=False)
    monkeypatch.setenv("DWAVE_CONFIG_FILE", str(tmp_path / "no-such-dwave.conf"))
    js = tmp_path / "never.json"
    rc = main(["solve", "--router", "cqm", "--sampler", "leap", "--iterations", "10",
               "--quiet", "--json", str(js)])  # fmt: skip
    assert rc == 2
    assert "DWAVE_API_TOKEN" in capsys.readouterr().err
    assert not js.exists()


def test_cqm_router_runs_in_the_pipeline_and_is_labelled(tmp_path: Path) -> None:
    js = tmp_path / "cqm.json"
    rc = main(["solve", "--router", "cqm", "--formulation", "tsptw-arrival", "--sampler", "highs",
               "--iterations", "300", "--quiet", "--json", str(js)])  # fmt: skip
    assert rc == 0
    doc = json.loads(js.read_text())
    assert doc["router"] == "cqm" and doc["sampler"] == "highs"
    assert doc["formulation"] == "tsptw-arrival"
    calls = doc["stats"]["calls"]
    assert calls and all(c["sampler"] == "highs" for c in calls)
    assert doc["stats"]["router_calls"] == len(calls)
