"""PyVRP's VRPLIB dialect for real fleets: reading, refusing, writing back, the vehicle .sol."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hqts.base.errors import InstanceError, SolutionFileError
from hqts.io import read_instance, read_solution, write_instance, write_solution
from hqts.io.solution_fleet import vehicle_routes
from hqts.io.vrplib import HARMLESS_SECTIONS, HARMLESS_SPECS, HONOURED_FIELDS
from hqts.model.fleet import INF
from hqts.model.instance import Instance
from tests._paths import shared_instance

#: Two depots (nodes 1, 2), four clients (3..6), three vehicles: two at depot 1, one at 2.
SMALL = """\
NAME: SMALL
TYPE: MDVRPTW
DIMENSION: 6
VEHICLES: 3
VEHICLES_MAX_DURATION: 400
EDGE_WEIGHT_TYPE: EUC_2D
NODE_COORD_SECTION
1 0 0
2 100 0
3 10 0
4 20 0
5 90 0
6 80 0
DEMAND_SECTION
1 0 0
2 0 0
3 3 1
4 4 0
5 5 2
6 1 1
SERVICE_TIME_SECTION
1 0
2 0
3 1
4 1
5 1
6 1
TIME_WINDOW_SECTION
1 0 500
2 0 500
3 0 400
4 0 400
5 0 400
6 0 400
CAPACITY_SECTION
1 10 3
2 10 3
3 20 5
VEHICLES_DEPOT_SECTION
1 1
2 1
3 2
VEHICLES_FIXED_COST_SECTION
1 7
2 7
3 9
VEHICLES_UNIT_DISTANCE_COST_SECTION
1 1
2 1
3 2
VEHICLES_ALLOWED_CLIENTS_SECTION
1 3 4 5 6
2 3 4 5 6
3 5 6
DEPOT_SECTION
1
2
-1
EOF
"""


def write(tmp_path: Path, text: str, name: str = "f.vrp") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def line_of(text: str, prefix: str) -> int:
    return next(k for k, ln in enumerate(text.split("\n"), start=1) if ln.startswith(prefix))


def test_small_fleet_file_is_read_with_pyvrp_exact_units(tmp_path: Path) -> None:
    inst = read_instance(write(tmp_path, SMALL), fleet=True)
    fleet = inst.fleet
    assert fleet is not None and fleet.scale == 1000 and fleet.kind == "MDVRPTW"
    assert inst.num_depots == 2 and inst.num_customers == 4
    assert [vt.num_available for vt in fleet.vehicle_types] == [2, 1]  # consecutive runs
    van, truck = fleet.vehicle_types
    assert van.capacity == (10.0, 3.0) and truck.capacity == (20.0, 5.0)
    assert (van.start_depot, truck.start_depot) == (0, 1)
    assert (van.fixed_cost, truck.fixed_cost) == (7000.0, 9000.0)  # x 1000, as PyVRP
    assert truck.unit_distance_cost == 2.0  # unit costs are not scaled
    assert van.max_duration == 400_000.0
    assert van.allowed_clients is None  # every client listed: no restriction
    assert truck.allowed_clients == frozenset({4, 5})
    assert inst.distance[0, 2] == 10_000.0 and inst.due[2] == 400_000.0
    assert fleet.depots[1].tw_late == 500_000.0


def test_fleet_file_is_refused_where_only_todays_problem_is_handled(tmp_path: Path) -> None:
    path = write(tmp_path, SMALL)
    with pytest.raises(InstanceError) as info:
        read_instance(path)
    assert info.value.line == 2 and info.value.field == "TYPE"
    assert "not handled by the search yet" in info.value.message
    assert "hqts check" in info.value.message


def test_a_fleet_field_in_a_cvrptw_file_is_read_by_the_fleet_reader(tmp_path: Path) -> None:
    text = SMALL.replace("TYPE: MDVRPTW", "TYPE: CVRPTW")
    inst = read_instance(write(tmp_path, text), fleet=True)
    assert inst.fleet is not None and inst.fleet.scale == 1  # the CVRPTW convention
    assert inst.distance[0, 2] == 10.0
    with pytest.raises(InstanceError) as info:
        read_instance(write(tmp_path, text))
    assert info.value.field == "VEHICLES_MAX_DURATION"


def test_rounding_option_keeps_the_file_units(tmp_path: Path) -> None:
    inst = read_instance(write(tmp_path, SMALL), rounding="exact", fleet=True)
    assert inst.fleet is not None and inst.fleet.scale == 1 and inst.distance[0, 2] == 10.0


BAD = [
    # (what to replace, by what, field, phrase, line marker)
    ("3 2\nVEHICLES_FIXED", "3 4\nVEHICLES_FIXED", "VEHICLES_DEPOT_SECTION", "not a depot",
     "3 4\nVEHICLES_FIXED"),
    ("3 5 6\nDEPOT", "3 2 5 6\nDEPOT", "VEHICLES_ALLOWED_CLIENTS_SECTION", "is a depot",
     "3 2 5 6"),
    ("1 7\n2 7\n3 9", "1 7\n2 -7\n3 9", "VEHICLES_FIXED_COST_SECTION", "negative", "2 -7"),
    ("VEHICLES_MAX_DURATION: 400", "VEHICLES_MAX_DURATION: -400", "VEHICLES_MAX_DURATION",
     "negative", "VEHICLES_MAX_DURATION"),
    ("2 1\n3 2\nVEHICLES_FIXED", "2 1\nVEHICLES_FIXED", "VEHICLES_DEPOT_SECTION",
     "has 2 rows, but VEHICLES is 3", "VEHICLES_DEPOT_SECTION"),
    ("1 10 3\n2 10 3\n3 20 5", "1 10\n2 10\n3 20", "DEMAND_SECTION",
     "a demand dimension no vehicle has", "1 0 0"),
    ("1 3 4 5 6\n2 3 4 5 6\n3 5 6", "1 3 5 6\n2 3 5 6\n3 5 6",
     "VEHICLES_ALLOWED_CLIENTS_SECTION", "no vehicle may serve client node 4",
     "VEHICLES_ALLOWED_CLIENTS_SECTION"),
    ("6 1 1\nSERVICE", "6 1\nSERVICE", "DEMAND_SECTION", "has 1 values", "6 1\nSERVICE"),
    ("DEPOT_SECTION\n1\n2\n-1", "DEPOT_SECTION\n1\n3\n-1", "DEPOT_SECTION",
     "the depots must be nodes 1..d", "3\n-1"),
    ("1 7\n2 7\n3 9", "1 7\n2 7\n3 9\n3 9", "VEHICLES_FIXED_COST_SECTION", "appears twice",
     "3 9\n3 9"),
]  # fmt: skip


@pytest.mark.parametrize(("old", "new", "field", "phrase", "marker"), BAD)
def test_bad_fleet_input_names_file_line_and_field(
    tmp_path: Path, old: str, new: str, field: str, phrase: str, marker: str
) -> None:
    assert old in SMALL
    text = SMALL.replace(old, new)
    path = write(tmp_path, text)
    with pytest.raises(InstanceError) as info:
        read_instance(path, fleet=True)
    err = info.value
    assert err.field == field and phrase in err.message, str(err)
    assert err.path == str(path)
    # The line is the row that is wrong (for "appears twice": its second occurrence).
    lines = text.split("\n")
    first = marker.split("\n")[0]
    wanted = [k for k, ln in enumerate(lines, start=1) if ln == first or ln.startswith(first)]
    if "appears twice" in phrase:
        assert err.line == wanted[1]
    elif field == "DEMAND_SECTION" and "no vehicle" in phrase:
        assert err.line == line_of(text, "3 3 1")  # the first client that needs dimension 2
    else:
        assert err.line in wanted, (err.line, wanted)


REFUSED = [
    ("DISTANCE : 10", "DISTANCE", "route-length limit"),
    ("RELEASE_TIME_SECTION\n2 5", "RELEASE_TIME_SECTION", "release times"),
    ("BACKHAUL_SECTION\n2 5", "BACKHAUL_SECTION", "backhauls"),
    ("PICKUP_SECTION\n2 5", "PICKUP_SECTION", "pickups"),
    ("PRIZE_SECTION\n2 5", "PRIZE_SECTION", "prizes"),
    ("MUTUALLY_EXCLUSIVE_GROUP_SECTION\n1 2", "MUTUALLY_EXCLUSIVE_GROUP_SECTION", "groups"),
    ("FROBNICATE : 3", "FROBNICATE", "not a field hqts reads"),
    ("NODE_COORD_TYPE : THREED_COORDS", "NODE_COORD_TYPE", "only TWOD_COORDS"),
]

#: Today's CVRPTW layout, one depot; a field inserted after CAPACITY.
CVRPTW = """\
NAME : T3
TYPE : CVRPTW
DIMENSION : 3
VEHICLES : 2
CAPACITY : 10
{extra}
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
2 0 10
3 10 0
DEMAND_SECTION
1 0
2 3
3 4
TIME_WINDOW_SECTION
1 0 100
2 0 50
3 0 60
DEPOT_SECTION
1
-1
EOF
"""


@pytest.mark.parametrize(("extra", "field", "phrase"), REFUSED)
def test_fields_not_honoured_are_refused_by_name(
    tmp_path: Path, extra: str, field: str, phrase: str
) -> None:
    """Issue 30 item 7: these were dropped without a word, and check then said FEASIBLE."""
    path = write(tmp_path, CVRPTW.format(extra=extra))
    for fleet in (False, True):
        with pytest.raises(InstanceError) as info:
            read_instance(path, fleet=fleet)
        assert info.value.field == field and info.value.line == 6
        assert phrase in info.value.message


@pytest.mark.parametrize(
    "extra",
    ["COMMENT : a note", "NODE_COORD_TYPE : TWOD_COORDS", "DISPLAY_DATA_TYPE : COORD_DISPLAY",
     "DISPLAY_DATA_SECTION\n1 0 0\n2 0 10\n3 10 0"],
)  # fmt: skip
def test_harmless_fields_are_accepted(tmp_path: Path, extra: str) -> None:
    inst = read_instance(write(tmp_path, CVRPTW.format(extra=extra)))
    assert inst.fleet is None and inst.num_customers == 2


def test_the_honoured_list_is_documented_and_complete() -> None:
    for key in ("NAME", "CAPACITY_SECTION", "VEHICLES_ALLOWED_CLIENTS_SECTION", "DEPOT_SECTION",
                "EDGE_WEIGHT_SECTION", *HARMLESS_SPECS, *HARMLESS_SECTIONS):  # fmt: skip
        assert key in HONOURED_FIELDS
    # PRIZE_SECTION and MUTUALLY_EXCLUSIVE_GROUP_SECTION are read since issue 29 (behind
    # read_instance(visits=True); refused by default, see REFUSED above).
    for key in ("DISTANCE", "RELEASE_TIME_SECTION", "PICKUP_SECTION", "BACKHAUL_SECTION"):
        assert key not in HONOURED_FIELDS


# --- writing back --------------------------------------------------------------------------


def assert_same(a: Instance, b: Instance) -> None:
    assert a.name == b.name and a.fleet == b.fleet
    for f in ("demand", "ready", "due", "service", "distance"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert (a.coords is None) == (b.coords is None)
    if a.coords is not None:
        assert np.array_equal(a.coords, b.coords)
    assert (a.capacity, a.num_vehicles, a.rounding) == (b.capacity, b.num_vehicles, b.rounding)


@pytest.mark.parametrize(
    ("folder", "name"),
    [("mdvrptw", "PR11A.vrp"), ("hfvrp", "X101-FSMFD.vrp"), ("hfvrp", "X110-HD.vrp"),
     ("sdvrptw", "PR01.vrp")],
)  # fmt: skip
def test_read_write_read_gives_the_same_instance(tmp_path: Path, folder: str, name: str) -> None:
    a = read_instance(shared_instance(folder, name), fleet=True)
    write_instance(tmp_path / "w.vrp", a)
    assert_same(a, read_instance(tmp_path / "w.vrp", fleet=True))


def test_small_file_round_trips_with_two_dimensions_and_site_dependence(tmp_path: Path) -> None:
    a = read_instance(write(tmp_path, SMALL), fleet=True)
    write_instance(tmp_path / "w.vrp", a)
    assert_same(a, read_instance(tmp_path / "w.vrp", fleet=True))


def test_explicit_matrix_round_trips(tmp_path: Path) -> None:
    from hqts.model.fleet import VehicleType

    d = np.array([[0, 0, 3, 4], [0, 0, 5, 6], [3, 5, 0, 2.5], [4, 6, 2.5, 0]])
    a = Instance.from_arrays(
        distance=d, duration=None, demand=[0, 0, 1, 2], ready=[0] * 4, due=[INF] * 4,
        service=[0] * 4, capacity=0, num_vehicles=0, num_depots=2,
        vehicle_types=[VehicleType(1, (5,), 0, 0, fixed_cost=3, max_distance=50),
                       VehicleType(2, (9,), 1, 1, max_distance=40)],
    )  # fmt: skip
    write_instance(tmp_path / "m.vrp", a)
    b = read_instance(tmp_path / "m.vrp", fleet=True)
    assert_same(a, b)


def test_writer_refuses_what_the_dialect_cannot_express(tmp_path: Path) -> None:
    from hqts.model.fleet import VehicleType

    a = Instance.from_arrays(
        distance=np.array([[0, 3, 4], [3, 0, 2], [4, 2, 0.0]]), duration=None,
        demand=[0, 1, 2], ready=[0] * 3, due=[INF] * 3, service=[0] * 3, capacity=0,
        num_vehicles=0, vehicle_types=[VehicleType(1, (5,), 0, None)],
    )  # fmt: skip
    with pytest.raises(ValueError, match="open route"):
        write_instance(tmp_path / "o.vrp", a)
    assert not (tmp_path / "o.vrp").exists()


# --- the vehicle-aligned .sol --------------------------------------------------------------


def test_vehicle_aligned_sol_maps_routes_to_vehicles(tmp_path: Path) -> None:
    inst = read_instance(write(tmp_path, SMALL), fleet=True)
    sol = write(tmp_path, "Route #1: 2 3\nRoute #2:\nRoute #3: 5 4\nCost: 1\n", "s.sol")
    assert vehicle_routes(read_solution(sol, inst), inst) == ((2, 3), (), (5, 4))
    # Written back: every vehicle a line, the unused one empty.
    write_solution(tmp_path / "w.sol", [(2, 3), (), (5, 4)], 1, instance=inst)
    assert (tmp_path / "w.sol").read_text() == "Route #1: 2 3\nRoute #2:\nRoute #3: 5 4\nCost: 1\n"
    assert vehicle_routes(read_solution(tmp_path / "w.sol", inst), inst) == ((2, 3), (), (5, 4))


def test_vehicle_aligned_sol_refuses_a_vehicle_the_fleet_lacks(tmp_path: Path) -> None:
    inst = read_instance(write(tmp_path, SMALL), fleet=True)
    sol = write(tmp_path, "Route #1: 2 3\nRoute #4: 5 4\n", "s.sol")
    with pytest.raises(SolutionFileError) as info:
        vehicle_routes(read_solution(sol, inst), inst)
    assert info.value.line == 2 and "3 vehicles" in info.value.message
    # A depot is not a client: node 1 is depot 2.
    bad = write(tmp_path, "Route #1: 1 3\n", "d.sol")
    with pytest.raises(SolutionFileError) as info:
        read_solution(bad, inst)
    assert info.value.line == 1 and "not in 2..5" in info.value.message


def test_todays_sol_is_unchanged_for_todays_problem(tmp_path: Path) -> None:
    write_solution(tmp_path / "t.sol", [(1, 2), (), (3,)], 12.5)
    assert (tmp_path / "t.sol").read_text().splitlines()[:2] == ["Route #1: 1 2", "Route #2: 3"]


@pytest.mark.parametrize(
    ("old", "new", "check"),
    [
        ("VEHICLES_MAX_DURATION: 400", "VEHICLES_MAX_DISTANCE: 50",
         lambda vts: [vt.max_distance for vt in vts] == [50_000.0, 50_000.0]),
        ("VEHICLES_MAX_DURATION: 400",
         "VEHICLES_MAX_DISTANCE_SECTION\n1 50\n2 50\n3 60\nVEHICLES_MAX_DURATION_SECTION\n1 9\n"
         "2 9\n3 8",
         lambda vts: [(vt.max_distance, vt.max_duration) for vt in vts]
         == [(50_000.0, 9000.0), (60_000.0, 8000.0)]),
        ("VEHICLES_FIXED_COST_SECTION\n1 7\n2 7\n3 9\n", "",
         lambda vts: [vt.fixed_cost for vt in vts] == [0.0, 0.0]),
        ("VEHICLES_UNIT_DISTANCE_COST_SECTION\n1 1\n2 1\n3 2\n",
         "VEHICLES_UNIT_DISTANCE_COST_SECTION\n1 1.5\n2 1.5\n3 2\n",
         lambda vts: [vt.unit_distance_cost for vt in vts] == [1.5, 2.0]),
    ],
)  # fmt: skip
def test_route_limits_and_costs_as_header_or_section(
    tmp_path: Path, old: str, new: str, check: object
) -> None:
    assert old in SMALL
    inst = read_instance(write(tmp_path, SMALL.replace(old, new)), fleet=True)
    assert inst.fleet is not None and check(inst.fleet.vehicle_types)  # type: ignore[operator]


def test_header_and_section_of_one_field_are_refused(tmp_path: Path) -> None:
    text = SMALL.replace("VEHICLES_MAX_DURATION: 400", "VEHICLES_FIXED_COST: 3")
    with pytest.raises(InstanceError) as info:
        read_instance(write(tmp_path, text), fleet=True)
    assert info.value.field == "VEHICLES_FIXED_COST_SECTION" and "keep one" in info.value.message


def test_without_depot_section_node_1_is_the_depot(tmp_path: Path) -> None:
    """As PyVRP reads it (the sdvrptw files have no DEPOT_SECTION)."""
    text = SMALL.replace("DEPOT_SECTION\n1\n2\n-1\n", "").replace(
        "3 2\nVEHICLES_FIXED", "3 1\nVEHICLES_FIXED"
    )
    text = text.replace("2 0 0\n3 3 1", "2 1 0\n3 3 1")  # node 2 is a client now
    text = text.replace("VEHICLES_ALLOWED_CLIENTS_SECTION\n1 3 4 5 6\n2 3 4 5 6\n3 5 6\n", "")
    inst = read_instance(write(tmp_path, text), fleet=True)
    assert inst.num_depots == 1 and inst.num_customers == 5
