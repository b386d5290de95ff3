"""``hqts tsptw`` and ``hqts cqm export`` through :func:`hqts.cli.main` (exit codes 0/1/2)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hqts.cli import main
from hqts.cli.common import demo_path

TSPTW = """\
5
0 5 8 6 9
5 0 3 9 4
7 3 0 2 6
6 9 2 0 3
9 4 6 3 0
0 200
0 40
10 60
5 90
0 200
"""


@pytest.fixture
def tsptw_file(tmp_path: Path) -> Path:
    p = tmp_path / "n4.txt"
    p.write_text(TSPTW)
    return p


@pytest.fixture
def no_token(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DWAVE_API_TOKEN", raising=False)
    conf = tmp_path / "dwave.conf"
    conf.write_text("")
    monkeypatch.setenv("DWAVE_CONFIG_FILE", str(conf))
    monkeypatch.setenv("HOME", str(tmp_path))


@pytest.mark.parametrize(
    "router", [[], ["--router", "cqm"], ["--router", "cqm", "--formulation", "tsptw-paper"],
               ["--router", "qubo"]],
)  # fmt: skip
def test_tsptw_file_all_customers(
    tsptw_file: Path, tmp_path: Path, router: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.json"
    code = main(["tsptw", str(tsptw_file), *router, "--seed", "3", "--json", str(out)])
    assert code == 0
    doc = json.loads(out.read_text())
    for key in ("route", "distance", "feasible", "runtime_s", "router", "formulation", "sampler",
                "feasible_before_repair", "repair_step"):  # fmt: skip
        assert key in doc
    assert sorted(doc["route"]) == [1, 2, 3, 4] and doc["feasible"] is True
    text = capsys.readouterr().out
    assert "distance" in text and "depot" in text


def test_cqm_arrival_is_optimal_on_tsptw_file(tsptw_file: Path, tmp_path: Path) -> None:
    import itertools

    from hqts.check.evaluation import evaluate_route
    from hqts.io import read_tsptw

    inst = read_tsptw(tsptw_file)
    best = min(
        evaluate_route(inst, p).distance
        for p in itertools.permutations([1, 2, 3, 4])
        if evaluate_route(inst, p).time_feasible
    )
    out = tmp_path / "r.json"
    assert main(["tsptw", str(tsptw_file), "--router", "cqm", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["distance"] == pytest.approx(best)
    assert doc["sampler"] == "highs" and doc["formulation"] == "tsptw-arrival"
    assert doc["feasible_before_repair"] is True and doc["repair_step"] == "feasible"


def test_solomon_route_from_sol(solomon_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    code = main([
        "tsptw", str(solomon_dir / "C102.vrp"), "--from-sol", str(solomon_dir / "C102.sol"),
        "--route", "2", "--router", "cqm", "--time-limit", "10", "--json", str(out),
    ])  # fmt: skip
    assert code == 0
    doc = json.loads(out.read_text())
    assert sorted(doc["route"]) == sorted([13, 17, 18, 19, 15, 16, 14, 12])
    assert doc["feasible"] is True


def test_solomon_customers(solomon_dir: Path) -> None:
    assert main(["tsptw", str(solomon_dir / "C101.vrp"), "--customers", "5,3,7,8"]) == 0


@pytest.mark.parametrize(
    "extra, message",
    [
        ([], "which stops"),
        (["--customers", "1,x"], "expected integers"),
        (["--customers", "1,999"], "not in 1..100"),
        (["--customers", "1,1"], "repeated"),
        (["--customers", "1,2", "--router", "classical", "--sampler", "highs"], "no sampler"),
        (["--customers", "1,2", "--router", "cqm", "--sampler", "anneal"], "highs, leap"),
    ],
)
def test_bad_input_exits_2(
    solomon_dir: Path, extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["tsptw", str(solomon_dir / "C101.vrp"), *extra]) == 2
    assert message in capsys.readouterr().err


def test_bad_route_number_exits_2(solomon_dir: Path) -> None:
    args = ["tsptw", str(solomon_dir / "C101.vrp"), "--from-sol", str(solomon_dir / "C101.sol")]
    assert main([*args, "--route", "99"]) == 2


def test_bad_tsptw_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "bad.txt"
    p.write_text("3\n0 1 2\n1 0\n")
    assert main(["tsptw", str(p)]) == 2
    assert "bad.txt:3" in capsys.readouterr().err


@pytest.mark.usefixtures("no_token")
@pytest.mark.parametrize(
    "router", [["--router", "cqm", "--sampler", "leap"], ["--router", "qubo", "--sampler", "qpu"]]
)
def test_no_token_exits_2_with_instructions(
    tsptw_file: Path, router: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["tsptw", str(tsptw_file), *router]) == 2
    assert "DWAVE_API_TOKEN" in capsys.readouterr().err


def test_infeasible_route_exits_1(tmp_path: Path) -> None:
    p = tmp_path / "inf.txt"
    p.write_text("3\n0 9 9\n9 0 10\n9 10 0\n0 100\n0 10\n0 10\n")
    out = tmp_path / "r.json"
    assert main(["tsptw", str(p), "--router", "cqm", "--json", str(out)]) == 1
    doc = json.loads(out.read_text())
    assert doc["feasible"] is False and doc["repair_step"] == "none"
    assert doc["info"]["feasible_sample"] is False


@pytest.mark.parametrize("formulation", ["tsptw-paper", "tsptw-corrected", "tsptw-arrival"])
def test_cqm_export_writes_lp(solomon_dir: Path, tmp_path: Path, formulation: str) -> None:
    import dimod

    lp = tmp_path / "model.lp"
    code = main(["cqm", "export", str(solomon_dir / "C101.vrp"), "--customers", "5,3,7",
                 "--formulation", formulation, "-o", str(lp)])  # fmt: skip
    assert code == 0
    cqm = dimod.lp.loads(lp.read_text())
    assert "x_0_5" in cqm.variables and "visit_once_3" in cqm.constraints


def test_cqm_export_cvrptw_first_customers(solomon_dir: Path, tmp_path: Path) -> None:
    lp = tmp_path / "vrp.lp"
    code = main(["cqm", "export", str(solomon_dir / "C101.vrp"), "--first", "5",
                 "--formulation", "cvrptw", "--num-vehicles", "2", "-o", str(lp)])  # fmt: skip
    assert code == 0 and "capacity_2" in lp.read_text()


def test_cqm_export_bad_output_exits_2(solomon_dir: Path, tmp_path: Path) -> None:
    code = main(["cqm", "export", str(solomon_dir / "C101.vrp"), "--customers", "1,2",
                 "-o", str(tmp_path / "no" / "such" / "dir.lp")])  # fmt: skip
    assert code == 2


def test_leap_fallback_via_cli_keeps_the_token_out(
    tsptw_file: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Offline: Leap is replaced by a fake that cannot connect (the one place mocks are allowed).

    The run falls back to highs, says so, and the token is in neither the logs, the output nor
    the JSON file.
    """
    import dwave.system
    import requests

    secret = "DEV-cli-secret-token-0000"

    class Down:
        def __init__(self, **config: object) -> None:
            raise requests.exceptions.ConnectionError(f"no route to host ({secret})")

    monkeypatch.setattr(dwave.system, "LeapHybridCQMSampler", Down)
    monkeypatch.setattr("hqts.cqm.samplers.cloud.time.sleep", lambda s: None)
    monkeypatch.setenv("DWAVE_API_TOKEN", secret)
    out = tmp_path / "r.json"
    code = main(["-v", "tsptw", str(tsptw_file), "--router", "cqm", "--sampler", "leap",
                 "--fallback", "highs", "--json", str(out)])  # fmt: skip
    assert code == 0
    text = out.read_text()
    doc = json.loads(text)
    assert doc["sampler"] == "highs" and doc["info"]["fallback_used"] is True
    printed = capsys.readouterr()
    assert "fell back from leap" in printed.out
    for where in (text, printed.out, printed.err, caplog.text):
        assert secret not in where


def test_route_k_is_the_route_labelled_k_not_the_kth_line(
    solomon_dir: Path, tmp_path: Path
) -> None:
    lines = (solomon_dir / "C101.sol").read_text().splitlines()
    routes = [ln for ln in lines if ln.startswith("Route")]
    shuffled = tmp_path / "shuffled.sol"
    shuffled.write_text("\n".join(routes[::-1]) + "\n")  # Route #10 first, Route #1 last
    want = sorted(int(c) for c in routes[2].split(":")[1].split())  # Route #3
    out = tmp_path / "r.json"
    assert main(["tsptw", str(solomon_dir / "C101.vrp"), "--from-sol", str(shuffled),
                 "--route", "3", "--json", str(out)]) == 0  # fmt: skip
    assert sorted(json.loads(out.read_text())["stops"]) == want


def test_route_k_without_such_a_label_exits_2(
    solomon_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sol = tmp_path / "two.sol"
    sol.write_text("Route #4: 1 2\nRoute #7: 3\n")
    assert main(["tsptw", str(solomon_dir / "C101.vrp"), "--from-sol", str(sol),
                 "--route", "1"]) == 2  # fmt: skip
    assert "no 'Route #1' line; the file has Route #4, 7" in capsys.readouterr().err


def test_json_has_null_not_infinity(solomon_dir: Path, tmp_path: Path) -> None:
    """HiGHS proves this route infeasible (exit 1) and reports a dual bound of -inf."""
    out = tmp_path / "r.json"
    assert main(["tsptw", str(solomon_dir / "R101.vrp"), "--customers", "5,3,7",
                 "--router", "cqm", "--json", str(out)]) == 1  # fmt: skip
    text = out.read_text()
    assert "Infinity" not in text and "NaN" not in text
    doc = json.loads(text)
    assert "dual_bound" in doc["info"] and doc["info"]["dual_bound"] is None


def test_tsptw_negative_seed_exits_2(tsptw_file: Path) -> None:
    with pytest.raises(SystemExit) as info:
        main(["tsptw", str(tsptw_file), "--seed", "-5"])
    assert info.value.code == 2


def test_tsptw_unwritable_json_exits_2_before_routing(
    tsptw_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The --json folder is a regular file, which root cannot create a file in either."""
    assert main(["tsptw", str(tsptw_file), "--json", str(tsptw_file / "r.json")]) == 2
    captured = capsys.readouterr()
    assert "--json: cannot write" in captured.err and "distance" not in captured.out


def test_cqm_export_that_fails_midway_keeps_the_previous_file(
    solomon_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    """A full disk is simulated by an LP writer that writes a fragment, then raises ENOSPC."""
    import errno

    import dimod

    lp = tmp_path / "model.lp"
    lp.write_text("old model\n")

    def full_disk(cqm: object, fh: object) -> None:
        fh.write("Minimize\n obj: ")  # type: ignore[attr-defined]
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(dimod.lp, "dump", full_disk)
    code = main(["cqm", "export", str(solomon_dir / "C101.vrp"), "--customers", "5,3,7",
                 "-o", str(lp)])  # fmt: skip
    assert code == 2 and "No space left on device" in capsys.readouterr().err
    assert lp.read_text() == "old model\n"
    assert [p.name for p in tmp_path.iterdir()] == ["model.lp"]


def test_route_1_of_a_sol_with_a_byte_order_mark_is_route_1(
    solomon_dir: Path, tmp_path: Path
) -> None:
    text = (solomon_dir / "R101.sol").read_text()
    bom = tmp_path / "bom.sol"
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    first = text.splitlines()[0]
    assert first.startswith("Route #1:")
    out = tmp_path / "r.json"
    main(["tsptw", str(solomon_dir / "R101.vrp"), "--from-sol", str(bom), "--route", "1",
          "--json", str(out)])  # fmt: skip
    assert json.loads(out.read_text())["stops"] == [int(c) for c in first.split(":")[1].split()]


@pytest.mark.parametrize("kind", ["close-tag", "link", "escapes"])
def test_tsptw_prints_a_hostile_name_as_text(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # issue #30, item 6: `NAME: [/bold]oops` raised MarkupError; escapes reached the terminal
    from tests.cli.test_text import HOSTILE_NAMES, assert_shown_as_text, hostile_instance

    name = HOSTILE_NAMES[kind]
    path = hostile_instance(tmp_path, name)
    out = tmp_path / "r.json"
    assert main(["tsptw", str(path), "--customers", "1,2,3", "--json", str(out)]) in (0, 1)
    assert_shown_as_text(capsys.readouterr().out, name)
    assert out.exists()


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
def test_a_full_stdout_loses_no_file(tmp_path: Path) -> None:
    js = tmp_path / "t.json"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "hqts", "tsptw", str(demo_path()), "--customers", "1,2,3",
             "--json", str(js)],
            stdout=full, stderr=subprocess.PIPE, env=env, timeout=300,
        )  # fmt: skip
    err = proc.stderr.decode()
    assert json.loads(js.read_text())["stops"] == [1, 2, 3]
    assert "Traceback" not in err and proc.returncode == 2
    assert err.strip().splitlines() == [
        "hqts: stdout: cannot write the summary (No space left on device); the files, if any, "
        "were written before it"
    ]


def test_tsptw_time_limit_bounds_fix_route_too(solomon_dir: Path, tmp_path: Path) -> None:
    # Issue #30, item 13: with --router cqm, HiGHS proves the 35-stop model infeasible at
    # once and Fix-Route then ran unbounded (8-19 s for --time-limit 2).
    out = tmp_path / "t.json"
    stops = ",".join(str(c) for c in range(1, 36))
    argv = ["tsptw", str(solomon_dir / "R101.vrp"), "--customers", stops, "--router", "cqm"]
    code = main([*argv, "--time-limit", "2", "--json", str(out)])
    doc = json.loads(out.read_text())
    assert code in (0, 1)
    assert doc["runtime_s"] < 3.0, doc["runtime_s"]  # router + Fix-Route within the limit
    assert doc["repair_timed_out"] is True
