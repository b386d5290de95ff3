"""Several windows per client and VROOM's optional jobs, in VRPLIB and VROOM JSON (issue 29).

A generated two-window instance is written both ways and read back equal; PyVRP reads the
VRPLIB one and agrees with hqts's checker; VROOM (pyvroom) solves the JSON one and its answer
passes ``hqts check``; on a problem where not every job fits, VROOM's ``unassigned`` list is
what the checker finds, and priorities are honoured.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hqts.base.errors import InstanceError
from hqts.check.visits import check_visits_solution
from hqts.cli import main
from hqts.io import read_instance, write_instance
from hqts.io.vroom import read_vroom, read_vroom_solution, vroom_solution, write_vroom
from hqts.io.vroom_fleet import read_vroom_problem
from hqts.io.vroom_visits import priority_prizes, route_cost_bound
from hqts.model.generator import GeneratedInstance
from hqts.model.generator_windows import generate_windowed_instance
from hqts.model.instance import Instance


def generated(n: int = 25, seed: int = 7) -> GeneratedInstance:
    # "round": integer distances, which VROOM itself needs.
    return generate_windowed_instance(n, 2, rng=np.random.default_rng(seed), rounding="round")


def same(a: Instance, b: Instance) -> bool:
    return (
        a.visits == b.visits and a.num_vehicles == b.num_vehicles and a.capacity == b.capacity
        and all(np.array_equal(getattr(a, k), getattr(b, k))
                for k in ("distance", "duration", "demand", "ready", "due", "service"))
    )  # fmt: skip


def test_a_two_window_instance_round_trips_through_vrplib_and_vroom_json(tmp_path: Path) -> None:
    inst = generated().instance
    v = inst.visits
    assert v is not None and v.copies is not None and len(v.groups) == 25
    write_instance(tmp_path / "w.vrp", inst)
    write_vroom(tmp_path / "w.json", inst)
    vrp = read_instance(tmp_path / "w.vrp", "round", visits=True)
    assert same(vrp, inst) and vrp.name == inst.name
    js = read_vroom_problem(tmp_path / "w.json", visits=None)
    assert same(js.instance, inst)
    assert js.job_ids == tuple(int(c) for c in v.copies.client[1:])
    jobs = json.loads((tmp_path / "w.json").read_text())["jobs"]
    assert len(jobs) == 25 and all(len(j["time_windows"]) == 2 for j in jobs)
    # The search serves every job: it refuses several windows, naming the first such job.
    with pytest.raises(InstanceError) as exc:
        read_vroom(tmp_path / "w.json")
    assert exc.value.field == "jobs[0].time_windows"


def _pyvrp_cost(path: Path, routes: Any) -> tuple[Any, float]:
    pyvrp = pytest.importorskip("pyvrp")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = pyvrp.read(str(path), round_func="round")
    sol = pyvrp.Solution(data, [pyvrp.Route(data, [c - 1 for c in r], 0) for r in routes if r])
    return sol, float(sol.distance_cost() + sol.uncollected_prizes())


def test_pyvrp_reads_the_groups_of_copies_and_agrees_with_the_checker(tmp_path: Path) -> None:
    g = generated()
    write_instance(tmp_path / "w.vrp", g.instance)
    inst = read_instance(tmp_path / "w.vrp", "round", visits=True)
    rep = check_visits_solution(inst, g.plan)
    assert rep.feasible, rep.violations
    sol, cost = _pyvrp_cost(tmp_path / "w.vrp", g.plan)
    assert sol.is_feasible() and sol.is_complete()
    assert sol.num_clients() == inst.num_customers // 2  # one copy of each client
    assert cost == rep.cost == rep.distance
    # The other copy of the first planned stop: the window PyVRP's evaluator and ours see.
    first = g.plan[0][0]
    other = first + 1 if first % 2 else first - 1
    moved = [[other, *g.plan[0][1:]], *g.plan[1:]]
    rep = check_visits_solution(inst, moved)
    sol, cost = _pyvrp_cost(tmp_path / "w.vrp", moved)
    assert cost == rep.cost and sol.is_complete()
    assert rep.feasible == sol.is_feasible()
    # Both copies of one client: PyVRP will not build it; hqts names the client.
    both = [[first, other, *g.plan[0][1:]], *g.plan[1:]]
    rep = check_visits_solution(inst, both)
    assert any(
        v.startswith(f"client {(first + 1) // 2}: served in windows 0, 1") for v in rep.violations
    )


def _vroom_answer(problem: Path, out: Path) -> dict[str, Any]:
    vroom = pytest.importorskip("vroom")
    sol = vroom.Input.from_json(str(problem)).solve(exploration_level=5, nb_threads=1)
    sol.to_json(str(out))
    doc: dict[str, Any] = json.loads(out.read_text())
    return doc


def test_vroom_solves_the_json_and_hqts_check_passes_its_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    inst = generated(40, 3).instance
    write_vroom(tmp_path / "w.json", inst)
    answer = _vroom_answer(tmp_path / "w.json", tmp_path / "a.json")
    assert answer["code"] == 0 and answer["summary"]["unassigned"] == 0
    rc = main(["check", str(tmp_path / "w.json"), str(tmp_path / "a.json"), "--json",
               str(tmp_path / "v.json")])  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0 and "FEASIBLE" in out and "clients served 40/40" in out
    doc = json.loads((tmp_path / "v.json").read_text())
    assert doc["feasible"] and doc["unserved_clients"] == []
    # Every stop named by job and window, and the service starts within that window.
    stops = [s for r in doc["routes"] for s in r["stops"]]
    assert sorted(s["client"] for s in stops) == list(range(1, 41))
    assert all(s["ready"] <= s["start"] <= s["due"] for s in stops)
    assert {s["window"] for s in stops} == {0, 1}
    # VROOM's own start times fall in the windows hqts says were used.
    problem = read_vroom_problem(tmp_path / "w.json", visits=None)
    sol = read_vroom_solution(tmp_path / "a.json", problem)
    starts = [s["arrival"] + s["waiting_time"] for r in answer["routes"] for s in r["steps"]
              if s["type"] == "job"]  # fmt: skip
    nodes = [m for r in sol.routes for m in r]
    inst2 = problem.instance
    assert all(inst2.ready[m] <= t <= inst2.due[m] for m, t in zip(nodes, starts, strict=True))
    assert doc["route_cost"] == answer["summary"]["cost"]


#: One vehicle of capacity 10, four jobs one unit apart; only 10 units fit.
DURATIONS = [[0, 10, 10, 10, 10], [10, 0, 5, 5, 5], [10, 5, 0, 5, 5], [10, 5, 5, 0, 5],
             [10, 5, 5, 5, 0]]  # fmt: skip


def tight_problem(jobs: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "vehicles": [{"id": 1, "start_index": 0, "end_index": 0, "capacity": [10]}],
        "jobs": jobs,
        "matrices": {"car": {"durations": DURATIONS}},
    }


PRIORITY_JOBS = [
    {"id": 11, "location_index": 1, "delivery": [6]},
    {"id": 12, "location_index": 2, "delivery": [6], "priority": 100},
    {"id": 13, "location_index": 3, "delivery": [4], "time_windows": [[0, 5], [40, 60]]},
    {"id": 14, "location_index": 4, "delivery": [4]},
]


def test_where_not_every_job_fits_unassigned_matches_the_checker_and_priority_wins(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "p.json"
    path.write_text(json.dumps(tight_problem(PRIORITY_JOBS)))
    answer = _vroom_answer(path, tmp_path / "a.json")
    left = sorted(u["id"] for u in answer["unassigned"])
    assert len(left) == 2 and 12 not in left  # the priority-100 job is served
    problem = read_vroom_problem(path, visits=True)
    sol = read_vroom_solution(tmp_path / "a.json", problem)
    assert sol.unassigned is not None and sorted(sol.unassigned) == left
    rep = check_visits_solution(problem.instance, sol.routes, unassigned=sol.unassigned)
    assert rep.feasible, rep.violations
    assert sorted(rep.unserved_clients) == left
    # The prizes rank answers as VROOM does: serving 11 + 13 instead (priority 0) costs more.
    served = {problem.job_ids[m - 1] for r in sol.routes for m in r}
    customer = problem.customer_of()
    low = check_visits_solution(problem.instance, [(customer[11], customer[14])])
    assert low.feasible and low.cost > rep.cost
    # The CLI reads the answer's unassigned list and says so.
    rc = main(["check", str(path), str(tmp_path / "a.json")])
    out = capsys.readouterr().out
    assert (
        rc == 0
        and f"Clients not served (2): {' '.join(map(str, sorted(rep.unserved_clients)))}" in out
    )
    assert served == {12, *(j for j in (13, 14) if j not in left)}


def test_priority_ranks_before_the_count_of_jobs_served(tmp_path: Path) -> None:
    jobs = [
        {"id": 1, "location_index": 1, "delivery": [10], "priority": 1},
        {"id": 2, "location_index": 2, "delivery": [5]},
        {"id": 3, "location_index": 3, "delivery": [5]},
    ]
    path = tmp_path / "p.json"
    path.write_text(json.dumps(tight_problem(jobs)))
    answer = _vroom_answer(path, tmp_path / "a.json")
    assert sorted(u["id"] for u in answer["unassigned"]) == [2, 3]  # VROOM: one job of priority 1
    problem = read_vroom_problem(path, visits=True)
    one = check_visits_solution(problem.instance, [(1,)])
    two = check_visits_solution(problem.instance, [(2, 3)])
    assert one.feasible and two.feasible and one.cost < two.cost
    inst = problem.instance
    bound = route_cost_bound(inst)
    assert bound > max(one.route_cost, two.route_cost)
    assert priority_prizes(inst, [1, 0, 0]) == [bound * 5, bound, bound]


def test_hqts_writes_unassigned_by_job(tmp_path: Path) -> None:
    path = tmp_path / "p.json"
    path.write_text(json.dumps(tight_problem(PRIORITY_JOBS)))
    problem = read_vroom_problem(path, visits=True)
    customer = problem.customer_of()
    # Job 13's second window (its copy after the first): served at 40..60.
    doc = vroom_solution(problem, [(customer[12], customer[13] + 1)])
    assert sorted(u["id"] for u in doc["unassigned"]) == [11, 14]
    assert doc["summary"]["unassigned"] == 2
    assert [s.get("id") for s in doc["routes"][0]["steps"]] == [None, 12, 13, None]
    (tmp_path / "a.json").write_text(json.dumps(doc))
    sol = read_vroom_solution(tmp_path / "a.json", problem)
    assert sol.routes == ((customer[12], customer[13] + 1),) and sol.unassigned == (11, 14)


@pytest.mark.parametrize(
    ("windows", "field", "words"),
    [
        ([], "jobs[2].time_windows", "is empty"),
        ([[0, 50], [40, 60]], "jobs[2].time_windows[1]", "starts inside time_windows[0]"),
        ([[40, 60], [0, 5]], "jobs[2].time_windows[1]", "starts before time_windows[0]"),
        ([[0, 5], [5, 60]], "jobs[2].time_windows[1]", "must not overlap"),
        ([[60, 40]], "jobs[2].time_windows[0]", "starts at 60 after it ends at 40"),
    ],
)
def test_bad_windows_are_one_line_naming_the_json_path(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], windows: Any, field: str, words: str
) -> None:
    jobs = [dict(j) for j in PRIORITY_JOBS]
    jobs[2]["time_windows"] = windows
    path = tmp_path / "p.json"
    path.write_text(json.dumps(tight_problem(jobs)))
    for visits in (False, None, True):
        with pytest.raises(InstanceError) as exc:
            read_vroom_problem(path, visits=visits)
        assert exc.value.field == field and words in exc.value.message
    (tmp_path / "a.json").write_text('{"routes": []}')
    assert main(["check", str(path), str(tmp_path / "a.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"hqts: {path}: {field}: ")


def test_a_negative_priority_is_refused_by_path(tmp_path: Path) -> None:
    jobs = [dict(j) for j in PRIORITY_JOBS]
    jobs[0]["priority"] = -1
    path = tmp_path / "p.json"
    path.write_text(json.dumps(tight_problem(jobs)))
    with pytest.raises(InstanceError) as exc:
        read_vroom_problem(path, visits=True)
    assert exc.value.field == "jobs[0].priority" and "must be >= 0" in exc.value.message


def test_solve_serves_every_job_and_says_so_when_they_do_not_fit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Several windows per job are solved now (issue 29), but `hqts solve` still reads every
    # job as required: it does not leave jobs unassigned by priority as VROOM does (only
    # `hqts check` reads them so). The answer is then judged INFEASIBLE, never passed off.
    path = tmp_path / "p.json"
    path.write_text(json.dumps(tight_problem(PRIORITY_JOBS)))
    assert main(["solve", str(path), "--iterations", "200"]) == 1
    captured = capsys.readouterr()
    assert "INFEASIBLE" in captured.out and "exceeds capacity" in captured.err


def test_a_fleet_refuses_an_empty_window_list_too(tmp_path: Path) -> None:
    doc = tight_problem([{"id": 1, "location_index": 1, "time_windows": []}])
    doc["vehicles"].append({"id": 2, "start_index": 0, "end_index": 0, "capacity": [20]})
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InstanceError) as exc:
        read_vroom_problem(path, fleet=True)
    assert exc.value.field == "jobs[0].time_windows" and "is empty" in exc.value.message
