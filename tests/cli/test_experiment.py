"""``hqts experiment`` as a user runs it: what it refuses, and its exit code (issue #30)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hqts.cli import main


@pytest.mark.parametrize(
    ("routers", "message"),
    [
        ("bogus", "bogus: unknown router 'bogus'; choose from classical, cqm, qubo, nl"),
        ("classical,cqm:nope", "cqm/nope: unknown formulation 'nope'; choose from tsptw-paper"),
        ("qubo:x", "a formulation is for the cqm router only"),
        ("cqm::anneal", "sampler 'anneal' does not go with the cqm router; choose from"),
    ],
)
def test_experiment_tsptw_names_the_unknown_router_and_the_valid_ones(
    routers: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["experiment", "tsptw", "--routers", routers, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("hqts: --routers: ") and message in err, err
    assert not (tmp_path / "o").exists()


def test_cvrptw_whose_runs_all_fail_exits_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Issue 30, item 10: every row an error, and the experiment said 0.
    instances = tmp_path / "instances"
    instances.mkdir()
    (instances / "R101.vrp").write_text("this is no instance\n")
    out = tmp_path / "out"
    argv = ["experiment", "cvrptw", "--out", str(out), "--instance-dir", str(instances),
            "--instances", "R101", "--solvers", "hqts", "--routers", "classical",
            "--seeds", "1", "--time-limit", "1", "--quiet"]  # fmt: skip
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert f"hqts: the one run failed; see the error column of {out / 'cvrptw_results.csv'}" in err
    assert "Traceback" not in err
