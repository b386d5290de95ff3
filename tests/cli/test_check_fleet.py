"""``hqts check`` and ``hqts solve`` on fleet instances (PyVRP's VRPLIB dialect)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hqts.cli import main
from tests._paths import shared_instance
from tests.io.test_vrplib_fleet import CVRPTW, SMALL


def files(tmp_path: Path, sol: str) -> tuple[Path, Path]:
    vrp, s = tmp_path / "small.vrp", tmp_path / "small.sol"
    vrp.write_text(SMALL)
    s.write_text(sol)
    return vrp, s


def test_solve_refuses_a_fleet_instance_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, _ = files(tmp_path, "")
    assert main(["solve", str(vrp), "--time-limit", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert err.startswith(f"hqts: {vrp}:2: TYPE: ")
    assert "not handled by the search yet" in err and "hqts check" in err


def test_solve_refuses_a_cvrptw_with_a_route_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A VEHICLES_MAX_DISTANCE used to be dropped without a word (issue 30 item 7)."""
    vrp = tmp_path / "t.vrp"
    vrp.write_text(CVRPTW.format(extra="VEHICLES_MAX_DISTANCE : 5"))
    assert main(["solve", str(vrp), "--time-limit", "1"]) == 2
    err = capsys.readouterr().err
    assert f"{vrp}:6: VEHICLES_MAX_DISTANCE: " in err


def test_check_shows_vehicle_type_depot_and_cost_parts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, sol = files(tmp_path, "Route #1: 2 3\nRoute #2:\nRoute #3: 4 5\n")
    capsys.readouterr()
    rc = main(["check", str(vrp), str(sol), "--summary", "--json", str(tmp_path / "c.json")])
    out = capsys.readouterr().out
    assert rc == 0, out
    lines = out.splitlines()
    assert lines[0].startswith("Route #1: vehicle 1 type 1 depot 0  2 stops  distance 40000 ")
    assert "cost 47000 = fixed 7000 + distance 40000 + duration 0  ok" in lines[0]
    assert lines[1].startswith("Route #3: vehicle 3 type 2 depot 1  2 stops  distance 40000 ")
    assert "cost 89000 = fixed 9000 + distance 80000 + duration 0  ok" in lines[1]
    assert "Total cost 136000" in out and "vehicles 2/3 (type 1: 1/2  type 2: 1/1)" in out
    assert out.rstrip().endswith("FEASIBLE")
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc["feasible"] and doc["cost"] == 136000 and doc["scale"] == 1000
    r = doc["routes"][1]
    assert (r["vehicle"], r["vehicle_type"], r["start_depot"], r["clients"]) == (3, 2, 1, [4, 5])
    assert (r["fixed_cost"], r["distance_cost"], r["load"]) == (9000, 80000, [6, 3])


def test_check_says_which_constraint_a_route_breaks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Vehicle 3 may serve clients 4 and 5 only (VRPLIB nodes 5 and 6); client 2 is node 3.
    vrp, sol = files(tmp_path, "Route #1: 3\nRoute #3: 4 5 2\n")
    assert main(["check", str(vrp), str(sol), "--summary"]) == 1
    out = capsys.readouterr().out
    assert "Route #3 (vehicle 3, type 2): client 2 may not be served by its vehicle type" in out
    assert "INFEASIBLE" in out


def test_check_refuses_objective_on_a_fleet(tmp_path: Path) -> None:
    vrp, sol = files(tmp_path, "Route #1: 2 3 4 5\n")
    assert main(["check", str(vrp), str(sol), "--objective", "duration"]) == 2


def test_check_of_a_shared_bks_agrees_with_its_cost_line(
    capsys: pytest.CaptureFixture[str],
) -> None:
    vrp = shared_instance("hfvrp", "X110-HD.vrp")
    assert main(["check", str(vrp), str(vrp.with_suffix(".sol")), "--summary"]) == 0
    out = capsys.readouterr().out
    assert "the file's Cost line 15859.34 is this cost in the source paper's units" in out


def test_homogeneous_check_output_is_unchanged(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, sol = tmp_path / "t.vrp", tmp_path / "t.sol"
    vrp.write_text(CVRPTW.format(extra="COMMENT : plain"))
    sol.write_text("Route #1: 1 2\n")
    assert main(["check", str(vrp), str(sol), "--summary"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("Route #1: 2 stops  distance ")
    assert out[1].startswith("Total distance ") and out[-1] == "FEASIBLE"


def test_homogeneous_check_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    vrp, sol = tmp_path / "t.vrp", tmp_path / "t.sol"
    vrp.write_text(CVRPTW.format(extra="COMMENT : plain"))
    sol.write_text("Route #1: 1\nRoute #2: 2\nCost 34.1\n")
    assert main(["check", str(vrp), str(sol), "--summary", "--json", str(tmp_path / "c.json")]) == 0
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc["feasible"] and doc["cost"] == 20.0 + 20.0 and doc["cost_line"] == 34.1
    assert [r["customers"] for r in doc["routes"]] == [[1], [2]]
    # The output may not replace an input.
    assert main(["check", str(vrp), str(sol), "--json", str(sol)]) == 2


def test_check_refuses_a_vroom_answer_for_a_fleet(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, _ = files(tmp_path, "")
    answer = tmp_path / "a.json"
    answer.write_text('{"code": 0, "routes": []}')
    assert main(["check", str(vrp), str(answer)]) == 2
    assert "vehicle-aligned .sol" in capsys.readouterr().err
