"""PyVRP's PRIZE_SECTION and MUTUALLY_EXCLUSIVE_GROUP_SECTION: reading, refusing, writing back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hqts.base.errors import InstanceError, SolutionFileError
from hqts.io import read_instance, read_solution, write_instance, write_solution
from hqts.io.instance import VISITS_REFUSAL
from hqts.io.vrplib import HONOURED_FIELDS
from hqts.model.instance import Instance
from hqts.model.visits import ClientGroup, make_visits
from tests._paths import shared_instance

#: Depot (node 1) and four clients on a line; prizes on 2 and 4, 3 and 5 required.
PC = """\
NAME: PC
TYPE: PCVRPTW
DIMENSION: 5
VEHICLES: 2
CAPACITY: 10
EDGE_WEIGHT_TYPE: EUC_2D
NODE_COORD_SECTION
1 0 0
2 10 0
3 20 0
4 30 0
5 40 0
DEMAND_SECTION
1 0
2 1
3 1
4 1
5 1
TIME_WINDOW_SECTION
1 0 1000
2 0 1000
3 0 1000
4 0 1000
5 0 1000
PRIZE_SECTION
1 0
2 15
3 0
4 25
5 0
DEPOT_SECTION
1
-1
EOF
"""

#: Depot and five clients; group 1 = {2, 3}, group 2 = {4, 5}, group 3 = {6} (a single client).
GV = """\
NAME: GV
TYPE: GVRP
DIMENSION: 6
EDGE_WEIGHT_TYPE: EUC_2D
VEHICLES: 2
CAPACITY: 10
NODE_COORD_SECTION
1 0 0
2 10 0
3 11 0
4 0 20
5 0 21
6 5 5
DEMAND_SECTION
1 0
2 1
3 1
4 2
5 2
6 1
MUTUALLY_EXCLUSIVE_GROUP_SECTION
1 2 3
2 4 5
3 6
DEPOT_SECTION
1
-1
EOF
"""


def write(tmp_path: Path, text: str, name: str = "x.vrp") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_prizes_are_read_and_zero_prize_clients_are_required(tmp_path: Path) -> None:
    inst = read_instance(write(tmp_path, PC), visits=True)
    v = inst.visits
    assert v is not None and v.kind == "PCVRPTW"
    assert v.prize.tolist() == [0, 15, 0, 25, 0]
    assert v.required.tolist() == [True, False, True, False, True]
    assert inst.rounding == "dimacs" and v.groups == ()


def test_groups_are_read_required_and_a_single_client_group_is_dropped(tmp_path: Path) -> None:
    inst = read_instance(write(tmp_path, GV), visits=True)
    v = inst.visits
    assert v is not None and v.kind == "GVRP"
    assert v.groups == (ClientGroup((1, 2)), ClientGroup((3, 4)))
    assert v.required.tolist() == [True, False, False, False, False, True]
    # GVRP: distances rounded to the nearest integer, and no windows.
    assert inst.rounding == "round" and inst.distance[0, 5] == 7.0


@pytest.mark.parametrize(
    ("text", "field"), [(PC, "PRIZE_SECTION"), (GV, "MUTUALLY_EXCLUSIVE_GROUP_SECTION")]
)
def test_without_visits_true_the_file_is_refused_naming_the_field(
    tmp_path: Path, text: str, field: str
) -> None:
    with pytest.raises(InstanceError) as exc:
        read_instance(write(tmp_path, text))
    assert exc.value.field == field
    assert exc.value.line == text.splitlines().index(field) + 1
    assert VISITS_REFUSAL in str(exc.value)
    assert field in HONOURED_FIELDS


@pytest.mark.parametrize(
    ("old", "new", "at", "words"),
    [
        (PC, ("4 25\n", "4 -25\n"), "4 -25", "prize -25 is negative"),
        (PC, ("PRIZE_SECTION\n1 0\n", "PRIZE_SECTION\n1 3\n"), "1 3", "depot 1 has prize 3"),
        (PC, ("5 0\nDEPOT", "DEPOT"), "PRIZE_SECTION", "has 4 rows, but DIMENSION is 5"),
        (PC, ("5 0\nDEPOT", "5 0\n5 1\nDEPOT"), "5 1", "node 5 appears twice"),
        (PC, ("4 25\n", "4 25 3\n"), "4 25 3", "expected a node id and 1 value"),
        (PC, ("4 25\n", "9 25\n"), "9 25", "node 9 is outside 1..5"),
        (GV, ("1 2 3\n", "1 1 2 3\n"), "1 1 2 3", "node 1 is a depot"),
        (GV, ("2 4 5\n", "2 4 5 3\n"), "2 4 5 3", "client 3 is also in the group on line"),
        (GV, ("3 6\n", "3 6 6\n"), "3 6 6", "client 6 is twice"),
        (GV, ("3 6\n", "3\n"), "3", "group 3 lists no client"),
        (GV, ("3 6\n", "2 6\n"), "2 6", "group 2 appears twice"),
    ],
)  # fmt: skip
def test_bad_input_names_file_line_and_field(
    tmp_path: Path, old: str, new: tuple[str, str], at: str, words: str
) -> None:
    assert new[0] in old
    text = old.replace(new[0], new[1], 1)
    with pytest.raises(InstanceError) as exc:
        read_instance(write(tmp_path, text), visits=True)
    field = "PRIZE_SECTION" if old is PC else "MUTUALLY_EXCLUSIVE_GROUP_SECTION"
    assert exc.value.field == field
    assert words in str(exc.value)
    lines = text.splitlines()
    assert exc.value.line == len(lines) - lines[::-1].index(at)  # its last occurrence


def same(a: Instance, b: Instance) -> bool:
    return (
        a.name == b.name and a.visits == b.visits and a.num_vehicles == b.num_vehicles
        and a.capacity == b.capacity and a.rounding == b.rounding
        and all(np.array_equal(getattr(a, k), getattr(b, k))
                for k in ("distance", "demand", "ready", "due", "service"))
    )  # fmt: skip


@pytest.mark.parametrize("text", [PC, GV])
def test_the_writer_round_trips(tmp_path: Path, text: str) -> None:
    inst = read_instance(write(tmp_path, text), visits=True)
    out = tmp_path / "back.vrp"
    write_instance(out, inst)
    assert same(read_instance(out, visits=True), inst)


@pytest.mark.parametrize(
    ("folder", "name"), [("pcvrptw", "RC2_10_3"), ("gvrp", "M-n101-k10-C34-V4")]
)
def test_shared_files_round_trip(tmp_path: Path, folder: str, name: str) -> None:
    inst = read_instance(shared_instance(folder, f"{name}.vrp"), visits=True)
    out = tmp_path / "back.vrp"
    write_instance(out, inst)
    assert same(read_instance(out, visits=True), inst)


def test_what_the_dialect_cannot_say_is_refused_by_the_writer(tmp_path: Path) -> None:
    import dataclasses

    inst = read_instance(write(tmp_path, PC), visits=True)
    free = make_visits(5, prize=[0, 15, 0, 25, 0], required=[True, False, False, False, True])
    with pytest.raises(ValueError, match="client 2 is optional with prize 0"):
        write_instance(tmp_path / "o.vrp", dataclasses.replace(inst, visits=free))
    loose = make_visits(5, groups=[ClientGroup((1, 2), required=False)])
    with pytest.raises(ValueError, match="group 1 is optional"):
        write_instance(tmp_path / "o.vrp", dataclasses.replace(inst, visits=loose))


def test_sol_lists_the_clients_left_out_and_reads_them_back(tmp_path: Path) -> None:
    inst = read_instance(write(tmp_path, PC), visits=True)
    sol = tmp_path / "x.sol"
    write_solution(sol, [[2, 1]], 55.0, inst)
    text = sol.read_text()
    assert "Unserved: 3 4" in text
    back = read_solution(sol, inst)
    assert back.routes == ((2, 1),) and back.unserved == (3, 4) and back.cost == 55.0
    # The shared files have no such line: then it is None, and the routes decide.
    assert read_solution(shared_instance("gvrp", "M-n101-k10-C34-V4.sol")).unserved is None


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ("Unserved: 3 x", "client 'x' is not an integer"),
        ("Unserved: 3 9", "client 9 is not in 1..4"),
    ],
)
def test_a_bad_unserved_line_names_its_line(tmp_path: Path, body: str, words: str) -> None:
    inst = read_instance(write(tmp_path, PC), visits=True)
    sol = tmp_path / "x.sol"
    sol.write_text(f"Route #1: 1 2\n{body}\nCost: 3\n")
    with pytest.raises(SolutionFileError) as exc:
        read_solution(sol, inst)
    assert exc.value.line == 2 and exc.value.field == "Unserved" and words in str(exc.value)


#: Two depots (a fleet field) with a PRIZE_SECTION: the fleet reader and the visits combine.
MD_PC = """\
NAME: MDPC
TYPE: MDVRPTW
DIMENSION: 5
VEHICLES: 2
CAPACITY: 10
EDGE_WEIGHT_TYPE: EUC_2D
NODE_COORD_SECTION
1 0 0
2 100 0
3 10 0
4 90 0
5 50 0
DEMAND_SECTION
1 0
2 0
3 1
4 1
5 1
VEHICLES_DEPOT_SECTION
1 1
2 2
PRIZE_SECTION
1 0
2 0
3 0
4 0
5 500
DEPOT_SECTION
1
2
-1
EOF
"""


def test_visits_combine_with_a_fleet(tmp_path: Path) -> None:
    from hqts.check.visits import check_visits_solution

    with pytest.raises(InstanceError, match="fleet"):
        read_instance(write(tmp_path, MD_PC), visits=True)
    inst = read_instance(write(tmp_path, MD_PC), visits=True, fleet=True)
    assert inst.fleet is not None and inst.visits is not None
    assert inst.visits.required.tolist() == [True, True, True, True, False]
    # PyVRP's exact convention (x 1000) scales the prize as it scales the distances.
    assert inst.visits.prize[4] == 500_000.0
    rep = check_visits_solution(inst, [(2,), (3,)])
    assert rep.feasible, rep.violations
    assert rep.uncollected == 500_000.0 and rep.route_cost == 40_000.0
    out = tmp_path / "back.vrp"
    write_instance(out, inst)
    assert same(read_instance(out, visits=True, fleet=True), inst)
    assert not check_visits_solution(inst, [(2,), ()]).feasible  # required client 3 left out
