"""VROOM in the harness: its rows, the exploration level in ``info``, its real runtime."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from hqts.experiments.results import runtime_table
from hqts.experiments.runs import SOLVERS, RunRow, RunSpec, execute
from hqts.model.generator import demo_instance_path

pytest.importorskip("vroom")


def test_vroom_is_a_bench_solver() -> None:
    assert "vroom" in SOLVERS


def test_exploration_level_lands_in_the_row_info() -> None:
    row = execute(RunSpec(str(demo_instance_path()), "vroom", 1, 0.1))
    assert row.ok, row.error
    assert row.feasible and row.solution
    info = json.loads(row.info)
    assert info["exploration_level"] == 5 and info["threads"] == 1
    # No time limit was applied: VROOM ran to its own end, and the row says how long.
    assert info["timeout_s"] is None
    assert row.runtime_s is not None and row.runtime_s > 0


def test_cli_bench_with_vroom_writes_rows_and_runtimes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hqts.cli import main

    out = tmp_path / "b" / "results.csv"
    argv = ["bench", str(demo_instance_path()), "--solvers", "vroom", "--time-limit", "0.1"]
    argv += ["--seeds", "1", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    with out.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["solver"] for r in rows] == ["vroom"]
    assert rows[0]["feasible"] == "true" and rows[0]["error"] == ""
    assert json.loads(rows[0]["info"])["exploration_level"] == 5
    md = (out.parent / "results.md").read_text()
    assert "## Runtime" in md and "| vroom | 0.1 | 1 |" in md
    run = json.loads((out.parent / "run.json").read_text())
    assert run["extra"]["solver_versions"]["pyvroom"]
    assert "Runtime per run" in capsys.readouterr().out


def test_runtime_table_shows_the_real_runtime() -> None:
    rows = [
        RunRow("C101", "vroom", "", 1, 10.0, runtime_s=3.0),
        RunRow("R101", "vroom", "", 1, 10.0, runtime_s=15.0),
        RunRow("R102", "vroom", "", 1, 10.0, runtime_s=99.0, error="timed out"),
        RunRow("C101", "pyvrp", "", 1, 10.0, runtime_s=10.01),
    ]
    table = {r["solver"]: r for r in runtime_table(rows)}
    assert table["vroom"]["runs"] == 2
    assert table["vroom"]["mean_runtime_s"] == pytest.approx(9.0)
    assert table["vroom"]["max_runtime_s"] == pytest.approx(15.0)
    assert table["pyvrp"]["time_limit"] == 10.0


def test_the_family_table_script() -> None:
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "vroom_table.py"
    spec = importlib.util.spec_from_file_location("vroom_table", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    info = json.dumps({"exploration_level": 5, "threads": 1, "timeout_s": None, "unassigned": []})
    rows = [
        RunRow("C101", "vroom", "", 1, 10.0, feasible=True, gap_pct=1.0, runtime_s=2.0, info=info),
        RunRow("R101", "vroom", "", 1, 10.0, feasible=False, runtime_s=6.0, info=info),
        RunRow("C101", "pyvrp", "", 1, 10.0, feasible=True, gap_pct=0.0, runtime_s=10.0),
    ]
    table = mod.family_table(rows)
    assert "| C1 | 0.00 (1/1) | 1.00 (1/1) | 2.0 / 2.0 |" in table
    assert "| R1 | - (0/0) | - (0/1) | 6.0 / 6.0 |" in table
    assert "exploration level [5]" in mod.vroom_settings(rows)
