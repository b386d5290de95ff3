"""``hqts check`` and ``hqts solve`` on instances with optional visits (PCVRPTW, GVRP)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hqts.cli import main
from tests._paths import shared_instance
from tests.io.test_vrplib_visits import GV, PC


def files(tmp_path: Path, text: str, sol: str) -> tuple[Path, Path]:
    vrp, s = tmp_path / "x.vrp", tmp_path / "x.sol"
    vrp.write_text(text)
    s.write_text(sol)
    return vrp, s


@pytest.mark.parametrize("text", [PC, GV])
def test_solve_serves_prizes_and_groups_and_check_passes_its_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str
) -> None:
    vrp, _ = files(tmp_path, text, "")
    sol, doc = tmp_path / "a.sol", tmp_path / "a.json"
    rc = main(["solve", str(vrp), "--iterations", "300", "--quiet", "--sol", str(sol),
               "--json", str(doc)])  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "= distance" in out and "uncollected prizes" in out and "feasible" in out
    assert "Unserved:" in sol.read_text()
    d = json.loads(doc.read_text())
    assert d["cost"] == pytest.approx(d["distance"] + d["uncollected_prizes"])
    assert main(["check", str(vrp), str(sol)]) == 0
    assert capsys.readouterr().out.rstrip().endswith("FEASIBLE")


def test_solve_pc_leaves_out_the_client_not_worth_its_detour(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # PC: clients on a line at 10, 20, 30, 40; 1 (prize 15) and 3 (prize 25) optional, 2 and
    # 4 required. Serving all: 0-40-0 = 80, nothing uncollected: cheaper than leaving any out.
    vrp, _ = files(tmp_path, PC, "")
    doc = tmp_path / "a.json"
    assert main(["solve", str(vrp), "--iterations", "300", "--quiet", "--json", str(doc)]) == 0
    d = json.loads(doc.read_text())
    assert d["cost"] == pytest.approx(80.0) and d["unserved"] == []


def test_check_judges_a_pcvrptw_bks_with_its_cost_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp = shared_instance("pcvrptw", "C1_10_1.vrp")
    rc = main(["check", str(vrp), str(vrp.with_suffix(".sol")), "--summary", "--json",
               str(tmp_path / "c.json")])  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "Cost 24539.1 = routes 2717.1 + uncollected prizes 21822  (PyVRP's units: 245391)" in out
    assert "note:" not in out and out.rstrip().endswith("FEASIBLE")
    doc = json.loads((tmp_path / "c.json").read_text())
    assert doc["cost_pyvrp_units"] == doc["cost_line"] == 245391
    assert doc["cost_line_agrees"] == "pyvrp" and len(doc["unserved"]) == 855


def test_check_says_which_rule_breaks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Group 1 = nodes 1, 2 (VRPLIB 2, 3): both served; group 2 (3, 4) none; client 5 required.
    vrp, sol = files(tmp_path, GV, "Route #1: 1 2\nCost: 22\n")
    assert main(["check", str(vrp), str(sol)]) == 1
    out = capsys.readouterr().out
    assert "  - 1 required clients not served: 5" in out
    assert "  - group 1 (1, 2): clients 1, 2 are all served; exactly one may be" in out
    assert "  - group 2 (3, 4): no client served; exactly one must be" in out
    assert "Unserved (3): 3 4 5" in out


def test_check_reads_back_what_hqts_writes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, sol = files(tmp_path, PC, "Route #1: 1 2\nRoute #2: 4\nUnserved: 3\nCost: 1050\n")
    assert main(["check", str(vrp), str(sol), "--summary"]) == 0
    out = capsys.readouterr().out
    # 0-10-20-0 (40) + 0-40-0 (80) + prize of client 3 (25): 145 = 1450 in PyVRP's units.
    assert "Cost 145 = routes 120 + uncollected prizes 25  (PyVRP's units: 1450)" in out
    assert "note: the file's Cost line says 1050" in out


def test_check_refuses_bad_input_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = PC.replace("4 25\n", "4 -25\n")
    vrp, sol = files(tmp_path, text, "Route #1: 1\n")
    assert main(["check", str(vrp), str(sol)]) == 2
    err = capsys.readouterr().err.strip()
    at = text.splitlines().index("4 -25") + 1
    assert (
        err == f"hqts: {vrp}:{at}: PRIZE_SECTION: node 4's prize -25 is negative; it must be >= 0"
    )


def test_check_of_a_two_window_plan_names_client_and_window_and_its_windows_lines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, sol = tmp_path / "w.vrp", tmp_path / "w.sol"
    assert main(["generate", "--customers", "5", "--windows", "2", "--seed", "1", "-o",
                 str(vrp), "--plan", str(sol)]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["check", str(vrp), str(sol), "--json", str(tmp_path / "v.json")]) == 0
    out = capsys.readouterr().out
    assert "Clients not served (0): (none)" in out and "clients served 5/5" in out
    doc = json.loads((tmp_path / "v.json").read_text())
    assert sorted(s["client"] for r in doc["routes"] for s in r["stops"]) == [1, 2, 3, 4, 5]
    # A Windows line that names another window than the route's copy is a violation.
    lines = sol.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("Windows #1:"))
    head, stops = lines[k].split(":", 1)
    first = stops.split()[0]
    client, window = first.split("/")
    lines[k] = f"{head}: {client}/{1 - int(window)} {' '.join(stops.split()[1:])}".rstrip()
    sol.write_text("\n".join(lines) + "\n")
    assert main(["check", str(vrp), str(sol)]) == 1
    assert f"the Windows #1 line (line {k + 1}) says {client}/{1 - int(window)}" in (
        capsys.readouterr().out
    )


def test_windows_lines_for_an_instance_of_one_window_per_client_are_refused_as_a_violation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, sol = files(tmp_path, PC, "Route #1: 1 2 3 4\nWindows #1: 1/0 2/0 3/0 4/0\nCost 80\n")
    assert main(["check", str(vrp), str(sol)]) == 1
    assert "the Windows #1 line (line 2) names clients' windows, but every client" in (
        capsys.readouterr().out
    )


@pytest.mark.parametrize(
    ("text", "old", "new", "words"),
    [
        (PC, "4 25\n", "4 -25\n", "prize -25 is negative"),
        (GV, "1 2 3\n", "1 1 2 3\n", "node 1 is a depot"),
        (GV, "2 4 5\n", "2 4 5 3\n", "client 3 is also in the group on line"),
    ],
)
def test_solve_refuses_bad_visits_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, old: str, new: str, words: str
) -> None:
    vrp, _ = files(tmp_path, text.replace(old, new, 1), "")
    assert main(["solve", str(vrp), "--iterations", "10", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"hqts: {vrp}:") and words in err


@pytest.mark.parametrize(
    ("windows", "field", "words"),
    [
        ([], "jobs[2].time_windows", "is empty"),
        ([[0, 50], [40, 60]], "jobs[2].time_windows[1]", "starts inside time_windows[0]"),
        ([[40, 60], [0, 5]], "jobs[2].time_windows[1]", "starts before time_windows[0]"),
    ],
)
def test_solve_refuses_bad_windows_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], windows: object, field: str, words: str
) -> None:
    from tests.io.test_vroom_visits import PRIORITY_JOBS, tight_problem

    jobs = [dict(j) for j in PRIORITY_JOBS]
    jobs[2]["time_windows"] = windows
    path = tmp_path / "p.json"
    path.write_text(json.dumps(tight_problem(jobs)))
    assert main(["solve", str(path), "--iterations", "10", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"hqts: {path}: {field}: ") and words in err
