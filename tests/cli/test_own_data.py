"""``hqts solve`` and ``hqts check`` on a user's own data: VRPLIB matrices and VROOM JSON.

Issue 15's bad-input list, each as the user sees it: one line on stderr, ``file[:line]:
field: what is wrong``, and exit code 2.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hqts.check.evaluation import evaluate_route
from hqts.cli import main
from hqts.io import read_instance, write_instance
from hqts.io.vroom import read_vroom
from tests.io.test_vroom import problem
from tests.io.test_vrplib_explicit import ASYMMETRIC, HEAD, TAIL

SOLVE = ["solve", "--iterations", "200", "--seed", "1", "--quiet"]


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _vrplib(tmp_path: Path, rows: list[list[object]], tail: str = TAIL) -> Path:
    body = "".join(" ".join(str(v) for v in row) + "\n" for row in rows)
    path = tmp_path / "m.vrp"
    path.write_text(HEAD.format(fmt="FULL_MATRIX") + body + tail)
    return path


def _json(tmp_path: Path, doc: object) -> Path:
    path = tmp_path / "problem.json"
    path.write_text(json.dumps(doc, indent=1))
    return path


# --------------------------------------------------------------------------- bad input

_ROWS = ASYMMETRIC.tolist()

#: VRPLIB matrices: rows, expected "file:line: field: phrase" parts.
VRPLIB_BAD = {
    "non_square": ([_ROWS[0], _ROWS[1][:3], *_ROWS[2:]], 11, "row 2 has 3 numbers, not 4"),
    "size_vs_dimension": (_ROWS[:3], 9, "has 3 rows of 4"),
    "negative": ([_ROWS[0], [4, 0, -2, 6], *_ROWS[2:]], 11, "travel costs must be >= 0"),
    "nan": ([_ROWS[0], _ROWS[1], ["nan", 2.5, 0, 1], _ROWS[3]], 12, "'nan' is not a number"),
    "inf": ([_ROWS[0], _ROWS[1], _ROWS[2], [8, "inf", 1.5, 0]], 13, "'inf' is not a number"),
    "diagonal": ([_ROWS[0], _ROWS[1], [5, 2.5, 7, 1], _ROWS[3]], 12, "the diagonal must be 0"),
}


@pytest.mark.parametrize("case", sorted(VRPLIB_BAD))
def test_bad_vrplib_matrix_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    rows, line, phrase = VRPLIB_BAD[case]
    path = _vrplib(tmp_path, rows)
    assert main([*SOLVE, str(path)]) == 2
    err = _one_line(capsys)
    assert err.startswith(f"hqts: {path}:{line}: EDGE_WEIGHT_SECTION: ") and phrase in err


def test_vrplib_window_outside_horizon_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _vrplib(tmp_path, _ROWS, TAIL.replace("3 0 500", "3 0 1200"))
    assert main([*SOLVE, str(path)]) == 2
    err = _one_line(capsys)
    assert err.startswith(f"hqts: {path}:22: TIME_WINDOW_SECTION: ")
    assert "outside the depot's horizon [0, 1000]" in err


#: VROOM JSON: (path in the problem, value; ``...`` deletes), field, phrase.
JSON_BAD: dict[str, tuple[list[tuple[str, object]], str, str]] = {
    "non_square": ([("matrices.car.durations[3]", [95, 45, 55])], "matrices.car.durations[3]",
                   "not square"),
    "size_vs_other_matrix": ([("matrices.car.distances", [r[:4] for r in problem()["matrices"]
                              ["car"]["distances"][:4]])], "matrices.car.distances",
                             "is 4 x 4 but durations is 5 x 5"),
    "negative": ([("matrices.car.distances[1][3]", -1)], "matrices.car.distances[1][3]",
                 "negative"),
    "nan": ([("matrices.car.durations[0][1]", float("nan"))], "matrices.car.durations[0][1]",
            "NaN is not a number"),
    "inf": ([("matrices.car.durations[0][1]", float("inf"))], "matrices.car.durations[0][1]",
            "Infinity is not a number"),
    "diagonal": ([("matrices.car.distances[3][3]", 9)], "matrices.car.distances[3][3]",
                 "itself must be 0"),
    "missing_durations": ([("matrices.car.durations", ...)], "matrices.car.durations",
                          "missing (distances given)"),
    "missing_distances": ([("matrices.car.distances", ...),
                           ("vehicles[0].costs", {"per_hour": 0, "per_km": 1}),
                           ("vehicles[1].costs", {"per_hour": 0, "per_km": 1})],
                          "matrices.car.distances", "needs distances"),
    "outside_horizon": ([("jobs[2].time_windows", [[3700, 4000]])], "jobs[2].time_windows[0]",
                        "outside the vehicles' time_window"),
    "location_index": ([("jobs[1].location_index", 9)], "jobs[1].location_index",
                       "9 is outside the matrices"),
    "duplicate_job": ([("jobs[1].id", 9)], "jobs[2].id", "duplicate job id 9 (first at jobs[1])"),
    "capacity": ([("vehicles[1].capacity", [11])], "vehicles[1].capacity",
                 "not handled by the search yet"),
    "shipments": ([("shipments", [{"amount": [1]}])], "shipments", "not supported"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(JSON_BAD))
def test_bad_vroom_problem_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, case: str
) -> None:
    from tests.io.test_vroom import _set

    # "capacity" (vehicles that differ) is a fleet: refused while the installed solve cannot
    # solve fleets (hqts.cli.solve_fleet.solver_accepts_fleet).
    monkeypatch.setattr("hqts.pipeline.solver.SOLVES_FLEETS", False, raising=False)

    changes, field, phrase = JSON_BAD[case]
    doc = problem()
    for where, value in changes:
        _set(doc, where, value)
    path = _json(tmp_path, doc)
    assert main([*SOLVE, str(path)]) == 2
    err = _one_line(capsys)
    assert err.startswith(f"hqts: {path}: {field}: ") and phrase in err


def test_solve_a_job_of_several_windows_and_check_its_vroom_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A job of two windows is a required group of copies (issue 29): solve picks one, and
    its VROOM answer passes ``hqts check``."""
    from tests.io.test_vroom import _set

    doc = problem()
    _set(doc, "jobs[0].time_windows", [[0, 10], [20, 3600]])
    path = _json(tmp_path, doc)
    answer = tmp_path / "answer.json"
    assert main([*SOLVE, str(path), "--vroom-json", str(answer)]) == 0
    assert "feasible" in capsys.readouterr().out
    assert json.loads(answer.read_text())["unassigned"] == []
    assert main(["check", str(path), str(answer)]) == 0


def test_json_syntax_error_one_line_with_its_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "broken.json"
    path.write_text('{"jobs": [\n  {"id": 1 "location_index": 0}\n]}\n')
    assert main([*SOLVE, str(path)]) == 2
    assert _one_line(capsys).startswith(f"hqts: {path}:2: not valid JSON")


def test_python_api_bad_arrays_name_the_field() -> None:
    from hqts.base.errors import InstanceError
    from hqts.model.instance import Instance

    base = dict(demand=[0, 1, 1, 1], ready=[0] * 4, due=[100] * 4, service=[0, 1, 1, 1],
                capacity=5, num_vehicles=2)  # fmt: skip
    with pytest.raises(InstanceError, match="square") as info:
        Instance.from_arrays(distance=ASYMMETRIC[:3], duration=None, **base)  # type: ignore[arg-type]
    assert info.value.field == "distance"
    with pytest.raises(InstanceError, match="4 nodes") as info:
        Instance.from_arrays(distance=ASYMMETRIC, duration=ASYMMETRIC[:3, :3], **base)  # type: ignore[arg-type]
    assert info.value.field == "duration"


# --------------------------------------------------------------------------- good runs


def test_solve_a_vroom_problem_and_check_its_vroom_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = problem()
    # Wide windows: a sound answer whether the checker times the routes by the durations
    # (issue 15) or, as before, by the distances.
    for v in doc["vehicles"]:
        v["time_window"] = [0, 36000]
    doc["jobs"][0]["time_windows"] = [[0, 20000]]
    path = _json(tmp_path, doc)
    out, js, png = tmp_path / "answer.json", tmp_path / "r.json", tmp_path / "r.png"
    rc = main([*SOLVE, str(path), "--vroom-json", str(out), "--json", str(js), "--plot", str(png)])
    assert rc == 0
    err = capsys.readouterr().err
    # No coordinates: the plot is skipped with one line, the other files are written.
    assert "--plot: skipped" in err and "no coordinates" in err and not png.exists()
    answer = json.loads(out.read_text())
    assert answer["code"] == 0 and answer["summary"]["unassigned"] == 0
    jobs = sorted(s["id"] for r in answer["routes"] for s in r["steps"] if s["type"] == "job")
    assert jobs == [4, 9, 17]
    doc = json.loads(js.read_text())
    assert sorted(j for r in doc["job_routes"] for j in r) == [4, 9, 17]
    # Arrivals are the checker's, on the duration matrix of the file.
    pr = read_vroom(path)
    customer = pr.customer_of()
    for route in answer["routes"]:
        stops = [customer[s["id"]] for s in route["steps"] if s["type"] == "job"]
        rep = evaluate_route(pr.instance, stops)
        assert [s["arrival"] for s in route["steps"][1:]] == pytest.approx(
            [s.arrival for s in rep.stops]
        )
    assert main(["check", str(path), str(out)]) == 0
    printed = capsys.readouterr().out
    assert "FEASIBLE" in printed and " 17 " in printed  # stops named by job id


def test_check_reads_a_vroom_answer_against_a_vrplib_instance(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], demo: object
) -> None:
    from hqts.cli.common import demo_path

    out = tmp_path / "answer.json"
    assert main([*SOLVE, "--vroom-json", str(out)]) == 0
    assert main(["check", str(demo_path()), str(out), "--summary"]) == 0
    assert "FEASIBLE" in capsys.readouterr().out
    answer = json.loads(out.read_text())
    answer["routes"][0]["steps"].pop(1)  # a job left out
    out.write_text(json.dumps(answer))
    assert main(["check", str(demo_path()), str(out), "--summary"]) == 1


def test_solve_a_full_matrix_vrplib_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], demo: object
) -> None:
    from hqts.cli.common import demo_path
    from hqts.model.instance import Instance

    inst = read_instance(demo_path())
    matrix = Instance(
        name="demo-matrix", coords=None, demand=inst.demand, ready=inst.ready, due=inst.due,
        service=inst.service, capacity=inst.capacity, num_vehicles=inst.num_vehicles,
        distance=inst.distance,
    )  # fmt: skip
    path, sol, png = tmp_path / "m.vrp", tmp_path / "m.sol", tmp_path / "m.png"
    write_instance(path, matrix)
    assert main([*SOLVE, str(path), "--sol", str(sol), "--plot", str(png)]) == 0
    assert "--plot: skipped" in capsys.readouterr().err and not png.exists()
    assert main(["check", str(path), str(sol), "--summary"]) == 0
    # The same search on the coordinate file gives the same routes.
    sol2 = tmp_path / "c.sol"
    assert main([*SOLVE, str(demo_path()), "--sol", str(sol2)]) == 0
    assert sol.read_text() == sol2.read_text()


def test_rounding_auto_picks_round_for_cvrp(tmp_path: Path) -> None:
    from tests.io.test_vrplib_explicit import CVRP

    path, js = tmp_path / "x.vrp", tmp_path / "x.json"
    path.write_text(CVRP)
    assert main([*SOLVE, str(path), "--json", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert doc["rounding"] == "round" and float(doc["distance"]).is_integer()
    assert main([*SOLVE, str(path), "--json", str(js), "--rounding", "dimacs"]) == 0
    assert json.loads(js.read_text())["rounding"] == "dimacs"
    assert np.isfinite(doc["distance"])


def test_html_report_without_coordinates_lists_routes_and_schedules(tmp_path: Path) -> None:
    pytest.importorskip("plotly")
    doc = problem()
    for v in doc["vehicles"]:
        v["time_window"] = [0, 36000]
    doc["jobs"][0]["time_windows"] = [[0, 20000]]
    path, html = _json(tmp_path, doc), tmp_path / "r.html"
    assert main([*SOLVE, str(path), "--html", str(html)]) == 0
    page = html.read_text()
    assert "The instance has no coordinates: the routes as lists." in page
    assert "timeline" in page.lower()  # the schedules are drawn all the same


def test_objective_duration_is_minimised_reported_and_checked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hqts.io.vroom import write_vroom
    from hqts.model.generator import generate_road_instance

    gen = generate_road_instance(30, rng=np.random.default_rng(5))
    path = tmp_path / "road.json"
    write_vroom(path, gen.instance)
    runs = {}
    for objective in ("distance", "duration"):
        out, sol = tmp_path / f"{objective}.json", tmp_path / f"{objective}.sol"
        code = main([*SOLVE, str(path), "--objective", objective, "--json", str(out),
                     "--sol", str(sol)])  # fmt: skip
        assert code == 0
        summary = capsys.readouterr().out
        assert f"road: {objective} " in summary
        doc = json.loads(out.read_text())
        assert doc["objective"] == objective
        assert doc["cost"] == pytest.approx(doc[objective])
        runs[objective] = doc
        # hqts check compares the .sol's Cost line with the same objective: no note.
        assert main(["check", str(path), str(sol), "--summary", "--objective", objective]) == 0
        checked = capsys.readouterr().out
        assert "note:" not in checked and "duration " in checked
    # Each run is at least as good as the other on its own objective.
    assert runs["duration"]["duration"] <= runs["distance"]["duration"] + 1e-6
    assert runs["distance"]["distance"] <= runs["duration"]["distance"] + 1e-6


#: Issue 30, item 16: once a traceback (ValueError, OverflowError, RecursionError) in solve.
JSON_TRACEBACKS = {
    "nan_id": ('"id": 17', '"id": NaN', "jobs[0].id", "NaN is not a number"),
    "inf_id": ('"id": 4', '"id": Infinity', "jobs[1].id", "Infinity is not a number"),
    "nan_location": ('"location_index": 1', '"location_index": NaN', "jobs[1].location_index",
                     "NaN is not a number"),
    "inf_start": ('"start_index": 2', '"start_index": Infinity', "vehicles[0].start_index",
                  "Infinity is not a number"),
    "huge_duration": ("[0, 60,", "[0, 1" + "0" * 400 + ",", "matrices.car.durations[0][1]",
                      "an integer of 401 digits is too large"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(JSON_TRACEBACKS))
def test_vroom_values_once_a_traceback_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    old, new, field, phrase = JSON_TRACEBACKS[case]
    text = json.dumps(problem())
    assert old in text
    path = tmp_path / "problem.json"
    path.write_text(text.replace(old, new, 1))
    assert main([*SOLVE, str(path)]) == 2
    err = _one_line(capsys)
    assert err.startswith(f"hqts: {path}: {field}: ") and phrase in err


def test_vroom_1e308_without_a_time_window_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = problem()
    for v in doc["vehicles"]:
        del v["time_window"]
    doc["matrices"]["car"]["durations"][0][1] = 1e308  # math.ceil(inf) on the horizon
    path = _json(tmp_path, doc)
    assert main([*SOLVE, str(path)]) == 2
    err = _one_line(capsys)
    assert err.startswith(f"hqts: {path}: vehicles[0].time_window: missing, and the times")


def test_solve_deep_nesting_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "deep.json"
    path.write_text('{"jobs": ' + "[" * 200_000)
    assert main([*SOLVE, str(path)]) == 2
    assert _one_line(capsys).startswith(f"hqts: {path}:1: not valid JSON here: nested deeper")
