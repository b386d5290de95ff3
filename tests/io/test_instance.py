"""Tests of hqts.io: both instance readers, the bad-file corpus, round trips, fuzzing."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import numpy as np
import pytest
import vrplib
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hqts.base.errors import InstanceError
from hqts.io import detect_format, read_instance, write_instance
from hqts.model.instance import Instance
from hqts.model.validation import find_problem
from tests._layouts import Plain, solomon_text, vrplib_text
from tests._paths import SOLOMON as SOLOMON_DIR
from tests.conftest import DATA

BAD_DIR = DATA / "bad"
SOLOMON_NAMES = sorted(p.stem for p in SOLOMON_DIR.glob("*.vrp"))

#: The tiny instance of conftest in VRPLIB layout (line numbers matter for the corpus).
TINY_VRPLIB = """\
NAME : TINY5
TYPE : CVRPTW
DIMENSION : 6
VEHICLES : 3
CAPACITY : 10
SERVICE_TIME : 5
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
2 0 10
3 10 10
4 10 0
5 -10 0
6 -10 -10
DEMAND_SECTION
1 0
2 3
3 4
4 3
5 5
6 2
TIME_WINDOW_SECTION
1 0 100
2 0 50
3 10 60
4 20 80
5 0 40
6 30 90
DEPOT_SECTION
1
-1
EOF
"""

#: The same instance in Solomon's original layout.
TINY_SOLOMON = """\
TINY5

VEHICLE
NUMBER     CAPACITY
  3          10

CUSTOMER
CUST NO.  XCOORD.   YCOORD.    DEMAND   READY TIME  DUE DATE   SERVICE   TIME

    0       0          0          0          0        100          0
    1       0         10          3          0         50          5
    2      10         10          4         10         60          5
    3      10          0          3         20         80          5
    4     -10          0          5          0         40          5
    5     -10        -10          2         30         90          5
"""


def to_solomon_text(instance: Instance, crlf: bool = False) -> str:
    """Render an instance in Solomon's layout, with the quirks of files found in the wild."""
    rows = [
        f"{i:5d}{x:11g}{y:11g}{q:11g}{a:11g}{b:11g}{s:11g}   "
        for i, ((x, y), q, a, b, s) in enumerate(
            zip(
                instance.coords,
                instance.demand,
                instance.ready,
                instance.due,
                instance.service,
                strict=True,
            )
        )
    ]
    lines = [
        instance.name,
        "",
        "VEHICLE",
        "NUMBER     CAPACITY",
        f"  {instance.num_vehicles:<10d} {instance.capacity:g}",
        "",
        "CUSTOMER",
        "CUST NO.  XCOORD.   YCOORD.    DEMAND   READY TIME  DUE DATE   SERVICE   TIME",
        " ",
        *rows,
        "",
    ]
    return ("\r\n" if crlf else "\n").join(lines)


def assert_same_data(a: Instance, b: Instance) -> None:
    for name in ("coords", "demand", "ready", "due", "service", "distance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.capacity == b.capacity
    assert a.num_vehicles == b.num_vehicles
    assert a.name == b.name


# --------------------------------------------------------------------------- good files


@pytest.mark.solomon
@pytest.mark.parametrize("stem", SOLOMON_NAMES or ["C101"])
def test_vrplib_reader_agrees_with_vrplib_package(solomon_dir: Path, stem: str) -> None:
    path = solomon_dir / f"{stem}.vrp"
    ours = read_instance(path)
    ref = vrplib.read_instance(str(path), compute_edge_weights=False)
    np.testing.assert_array_equal(ours.coords, ref["node_coord"])
    np.testing.assert_array_equal(ours.demand, ref["demand"])
    np.testing.assert_array_equal(np.c_[ours.ready, ours.due], ref["time_window"])
    assert ours.capacity == ref["capacity"]
    assert ours.num_vehicles == ref["vehicles"]
    assert ours.name == ref["name"] == stem
    assert ours.service[0] == 0
    np.testing.assert_array_equal(ours.service[1:], ref["service_time"])
    assert ours.source == path


@pytest.mark.solomon
def test_all_56_solomon_files_present(solomon_dir: Path) -> None:
    assert len(SOLOMON_NAMES) == 56


@pytest.mark.solomon
def test_c101_fields(c101: Instance) -> None:
    assert c101.num_customers == 100
    assert c101.num_vehicles == 25
    assert c101.capacity == 200
    assert tuple(c101.coords[0]) == (40, 50)
    assert c101.due[0] == 1236
    assert c101.service[0] == 0 and set(c101.service[1:]) == {90}
    assert find_problem(c101) is None


@pytest.mark.solomon
@pytest.mark.parametrize("stem", ["C101", "R101", "RC201"])
@pytest.mark.parametrize("crlf", [False, True])
def test_solomon_layout_reads_like_vrplib(
    solomon_dir: Path, tmp_path: Path, stem: str, crlf: bool
) -> None:
    ref = read_instance(solomon_dir / f"{stem}.vrp")
    path = tmp_path / f"{stem}.txt"
    path.write_bytes(to_solomon_text(ref, crlf=crlf).encode())
    assert_same_data(read_instance(path), ref)


def test_tiny_in_both_layouts(tmp_path: Path, tiny_instance: Instance) -> None:
    a, b = tmp_path / "a.vrp", tmp_path / "b.txt"
    a.write_text(TINY_VRPLIB)
    b.write_text(TINY_SOLOMON)
    assert_same_data(read_instance(a), dataclasses.replace(tiny_instance, name="TINY5"))
    assert_same_data(read_instance(b), read_instance(a))


def test_format_is_detected_by_content_not_extension(tmp_path: Path) -> None:
    swapped_a, swapped_b = tmp_path / "really_solomon.vrp", tmp_path / "really_vrplib.txt"
    swapped_a.write_text(TINY_SOLOMON)
    swapped_b.write_text(TINY_VRPLIB)
    assert_same_data(read_instance(swapped_a), read_instance(swapped_b))
    assert detect_format(TINY_VRPLIB.splitlines()) == "vrplib"
    assert detect_format([ln for ln in TINY_SOLOMON.splitlines() if ln.strip()]) == "solomon"
    assert detect_format(["hello", "world"]) is None


def test_crlf_trailing_blanks_and_blank_lines(tmp_path: Path) -> None:
    messy = "\r\n\r\n".join(line + " \t" for line in TINY_VRPLIB.splitlines())
    path = tmp_path / "messy.vrp"
    path.write_bytes(("\ufeff" + messy).encode())
    clean = tmp_path / "clean.vrp"
    clean.write_text(TINY_VRPLIB)
    assert_same_data(read_instance(path), read_instance(clean))


def test_depot_with_another_id_becomes_node_zero(tmp_path: Path) -> None:
    text = TINY_VRPLIB.replace("DEPOT_SECTION\n1\n", "DEPOT_SECTION\n3\n")
    # Node 3 (10, 10) must carry the depot's data: no demand, window [10, 60] -> widen it.
    text = text.replace("3 4\n", "3 0\n").replace("1 0\n", "1 4\n", 1)
    text = text.replace("3 10 60", "3 0 100").replace("1 0 100", "1 10 60")
    path = tmp_path / "depot3.vrp"
    path.write_text(text)
    inst = read_instance(path)
    assert tuple(inst.coords[0]) == (10, 10)
    # The customers keep the file order: nodes 1, 2, 4, 5, 6.
    np.testing.assert_array_equal(inst.coords[1:], [(0, 0), (0, 10), (10, 0), (-10, 0), (-10, -10)])
    np.testing.assert_array_equal(inst.demand, [0, 4, 3, 3, 5, 2])
    assert inst.service[0] == 0 and set(inst.service[1:]) == {5}


def test_missing_vehicles_warns_and_allows_one_per_customer(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "novehicles.vrp"
    path.write_text(TINY_VRPLIB.replace("VEHICLES : 3\n", ""))
    with caplog.at_level(logging.WARNING, logger="hqts.io.vrplib"):
        inst = read_instance(path)
    assert inst.num_vehicles == 5
    assert any("VEHICLES" in r.getMessage() for r in caplog.records)


def test_service_time_section(tmp_path: Path) -> None:
    section = "SERVICE_TIME_SECTION\n1 0\n2 1\n3 2\n4 3\n5 4\n6 5\n"
    path = tmp_path / "svc.vrp"
    path.write_text(
        TINY_VRPLIB.replace("SERVICE_TIME : 5\n", "").replace(
            "DEPOT_SECTION", section + "DEPOT_SECTION"
        )
    )
    np.testing.assert_array_equal(read_instance(path).service, [0, 1, 2, 3, 4, 5])


def test_no_service_time_means_zero(tmp_path: Path) -> None:
    path = tmp_path / "nosvc.vrp"
    path.write_text(TINY_VRPLIB.replace("SERVICE_TIME : 5\n", ""))
    assert not read_instance(path).service.any()


def test_rounding_is_applied(tmp_path: Path) -> None:
    path = tmp_path / "t.vrp"
    path.write_text(TINY_VRPLIB)
    assert read_instance(path).distance[0, 5] == 14.1
    assert read_instance(path, rounding="exact").distance[0, 5] == pytest.approx(200**0.5)
    with pytest.raises(ValueError, match="rounding"):
        read_instance(path, rounding="nearest")  # type: ignore[arg-type]


def test_servability_check_uses_the_chosen_rounding(tmp_path: Path) -> None:
    # Customer at (1, 1): DIMACS distance 1.4 meets the due date 1.4, the exact 1.414 misses it.
    text = (
        "NAME : R\nTYPE : CVRPTW\nDIMENSION : 2\nVEHICLES : 1\nCAPACITY : 5\n"
        "EDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 1 1\nDEMAND_SECTION\n1 0\n2 1\n"
        "TIME_WINDOW_SECTION\n1 0 100\n2 0 1.4\nDEPOT_SECTION\n1\n-1\nEOF\n"
    )
    path = tmp_path / "round.vrp"
    path.write_text(text)
    assert read_instance(path, rounding="dimacs").num_customers == 1
    with pytest.raises(InstanceError, match="earliest arrival") as info:
        read_instance(path, rounding="exact")
    assert info.value.line == 15


# --------------------------------------------------------------------------- writing


def test_write_round_trip_tiny(tmp_path: Path, tiny_instance: Instance) -> None:
    path = tmp_path / "tiny.vrp"
    write_instance(path, tiny_instance)
    assert "SERVICE_TIME: 5" in path.read_text()
    assert_same_data(read_instance(path), tiny_instance)


def test_write_round_trip_fractional_and_mixed_service(tmp_path: Path) -> None:
    inst = Instance(
        name="frac",
        coords=[(0.5, 0.25), (3.125, 4.0), (1e-3, 7.0)],
        demand=[0, 1.5, 2],
        ready=[0, 0.1, 2],
        due=[1000, 500.75, 600],
        service=[0, 3, 4.5],
        capacity=10.5,
        num_vehicles=2,
        rounding="exact",
    )
    path = tmp_path / "frac.vrp"
    write_instance(path, inst)
    assert "SERVICE_TIME_SECTION" in path.read_text()
    assert_same_data(read_instance(path, rounding="exact"), inst)


@pytest.mark.solomon
def test_write_round_trip_c101(tmp_path: Path, c101: Instance) -> None:
    path = tmp_path / "C101.vrp"
    write_instance(path, c101)
    assert_same_data(read_instance(path), c101)


# --------------------------------------------------------------------------- bad files

#: Every file of tests/data/bad with the line (None: no line applies), field and a key phrase.
BAD_FILES: dict[str, tuple[int | None, str | None, str]] = {
    "binary.vrp": (2, None, "not a text file"),
    "solomon_depot_only.txt": (7, "CUSTOMER", "no customers"),
    "blank_lines_only.txt": (None, None, "the file is empty"),
    "empty.vrp": (None, None, "the file is empty"),
    "latin1_name.vrp": (1, None, "not a UTF-8 text file"),
    "unknown_format.txt": (1, None, "neither a VRPLIB instance"),
    "vrplib_cannot_return_to_depot.vrp": (
        28,
        "TIME_WINDOW_SECTION",
        "after the depot's due date 100",
    ),
    "vrplib_demand_exceeds_capacity.vrp": (17, "DEMAND_SECTION", "demand 12 > vehicle capacity 10"),
    "vrplib_dimension_mismatch.vrp": (3, "DIMENSION", "is 7, but every section has 6 rows"),
    "vrplib_duplicate_keyword.vrp": (6, "CAPACITY", "appears twice (first on line 5)"),
    "vrplib_duplicate_node_id.vrp": (19, "DEMAND_SECTION", "node 3 appears twice"),
    "vrplib_empty_depot_section.vrp": (29, "DEPOT_SECTION", "lists no depot"),
    "vrplib_explicit_without_format.vrp": (7, "EDGE_WEIGHT_FORMAT", "needs an EDGE_WEIGHT_FORMAT"),
    "vrplib_missing_capacity.vrp": (None, "CAPACITY", "missing CAPACITY"),
    "vrplib_missing_demand_section.vrp": (None, "DEMAND_SECTION", "missing DEMAND_SECTION"),
    "vrplib_missing_depot_section.vrp": (None, "DEPOT_SECTION", "missing DEPOT_SECTION"),
    "vrplib_missing_dimension.vrp": (None, "DIMENSION", "missing DIMENSION"),
    "vrplib_nan_coordinate.vrp": (12, "NODE_COORD_SECTION", "'nan' is not a number"),
    "vrplib_negative_demand.vrp": (20, "DEMAND_SECTION", "negative demand -5"),
    "vrplib_node_id_out_of_range.vrp": (21, "DEMAND_SECTION", "node 9 is outside 1..6"),
    "vrplib_non_numeric_demand.vrp": (18, "DEMAND_SECTION", "'four' is not a number"),
    "vrplib_ready_after_due.vrp": (25, "TIME_WINDOW_SECTION", "ready time 70 after due date 60"),
    "vrplib_text_outside_section.vrp": (8, None, "outside any section"),
    "vrplib_too_few_coord_rows.vrp": (8, "NODE_COORD_SECTION", "has 5 rows, but DIMENSION is 6"),
    # Two depots make a fleet instance (PyVRP's dialect), which only `hqts check` reads.
    "vrplib_two_depots.vrp": (31, "DEPOT_SECTION", "not handled by the search yet"),
    "vrplib_unknown_type.vrp": (2, "TYPE", "unknown TYPE 'TSP'"),
    "vrplib_unreachable_customer.vrp": (26, "TIME_WINDOW_SECTION", "earliest arrival 10"),
    "vrplib_wrong_value_count.vrp": (11, "NODE_COORD_SECTION", "expected a node id and 2 values"),
    "solomon_bad_capacity.txt": (5, "CAPACITY", "'ten' is not a number"),
    "solomon_demand_exceeds_capacity.txt": (14, "DEMAND", "demand 11 > vehicle capacity 10"),
    "solomon_duplicate_customer.txt": (13, "CUST NO.", "customer 2 appears twice"),
    "solomon_gap_in_customer_numbers.txt": (8, "CUST NO.", "without gaps; missing 5"),
    "solomon_missing_customer_header.txt": (9, "CUSTOMER", "expected the column header"),
    "solomon_missing_depot.txt": (8, "CUST NO.", "no customer 0"),
    "solomon_missing_vehicle_block.txt": (None, "VEHICLE", "missing VEHICLE block"),
    "solomon_negative_demand.txt": (12, "DEMAND", "negative demand -4"),
    "solomon_non_numeric_due_date.txt": (13, "DUE DATE", "'8O' is not a number"),
    "solomon_ready_after_due.txt": (11, "DUE DATE", "ready time 60 after due date 50"),
    "solomon_short_row.txt": (12, "CUSTOMER", "expected 7 values"),
    "solomon_unreachable_customer_crlf.txt": (14, "DUE DATE", "cannot be served even on a route"),
}


def test_bad_corpus_is_complete() -> None:
    on_disk = {p.name for p in BAD_DIR.iterdir()}
    assert on_disk == set(BAD_FILES)
    assert len(on_disk) >= 15
    assert any(n.startswith("solomon_") for n in on_disk)
    assert any(n.startswith("vrplib_") for n in on_disk)


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_file_gives_precise_error(name: str) -> None:
    line, field, phrase = BAD_FILES[name]
    path = BAD_DIR / name
    with pytest.raises(InstanceError) as info:
        read_instance(path)
    err = info.value
    assert phrase in err.message
    assert err.line == line
    assert err.field == field
    assert err.path == str(path)
    where = f"{path}:{line}: " if line is not None else f"{path}: "
    assert str(err).startswith(where)


def test_missing_path_and_directory(tmp_path: Path) -> None:
    with pytest.raises(InstanceError, match="no such file"):
        read_instance(tmp_path / "nope.vrp")
    with pytest.raises(InstanceError, match="is a directory"):
        read_instance(tmp_path)


def test_bad_file_on_both_roundings_and_str(tmp_path: Path) -> None:
    with pytest.raises(InstanceError) as info:
        read_instance(BAD_DIR / "vrplib_unknown_type.vrp", rounding="exact")
    assert str(info.value) == (
        f"{BAD_DIR / 'vrplib_unknown_type.vrp'}:2: TYPE: unknown TYPE 'TSP'; "
        "expected CVRPTW, VRPTW, CVRP, MDVRPTW, HFVRP, SDVRPTW, PCVRPTW, GVRP"
    )


def test_huge_numbers_are_rejected(tmp_path: Path) -> None:
    path = tmp_path / "huge.vrp"
    path.write_text(TINY_VRPLIB.replace("4 10 0\n", "4 1e300 0\n"))
    with pytest.raises(InstanceError, match="out of range") as info:
        read_instance(path)
    assert info.value.line == 12
    path.write_text(TINY_VRPLIB.replace("DIMENSION : 6", "DIMENSION : " + "9" * 5000))
    with pytest.raises(InstanceError, match="DIMENSION|not"):
        read_instance(path)


# --------------------------------------------------------------------------- fuzzing

GARBAGE = st.one_of(
    st.sampled_from(
        [
            "",
            "abc",
            "-1",
            "0",
            "-0",
            "1e999",
            "nan",
            "inf",
            "1.5",
            "999999999",
            "-5",
            ":",
            "EOF",
            "DEPOT_SECTION",
            "NAME :",
            "1e5",
            "0x10",
            "1_000",
            "٣",
            "\t",
            "--",
        ]
    ),
    st.text(max_size=6),
)

MUTATION = st.one_of(
    st.tuples(st.just("delete"), st.integers(0, 10_000)),
    st.tuples(st.just("duplicate"), st.integers(0, 10_000)),
    st.tuples(st.just("swap"), st.integers(0, 10_000), st.integers(0, 10_000)),
    st.tuples(st.just("token"), st.integers(0, 10_000), st.integers(0, 20), GARBAGE),
    st.tuples(st.just("truncate"), st.integers(0, 100_000)),
    st.tuples(st.just("insert"), st.integers(0, 100_000), st.binary(min_size=1, max_size=8)),
)


def mutate(data: bytes, ops: list[tuple]) -> bytes:
    """Apply line and byte mutations; indices wrap around the current length."""
    for op in ops:
        lines = data.split(b"\n")
        kind = op[0]
        if kind == "delete":
            del lines[op[1] % len(lines)]
        elif kind == "duplicate":
            i = op[1] % len(lines)
            lines.insert(i, lines[i])
        elif kind == "swap":
            i, j = op[1] % len(lines), op[2] % len(lines)
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "token":
            i = op[1] % len(lines)
            tokens = lines[i].split()
            if tokens:
                tokens[op[2] % len(tokens)] = op[3].encode("utf-8", "surrogatepass")
                lines[i] = b" ".join(tokens)
        if kind in ("delete", "duplicate", "swap", "token"):
            data = b"\n".join(lines)
        elif kind == "truncate":
            data = data[: op[1] % (len(data) + 1)]
        elif kind == "insert":
            pos = op[1] % (len(data) + 1)
            data = data[:pos] + op[2] + data[pos:]
    return data


@pytest.fixture(scope="module")
def fuzz_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz") / "mutant.vrp"


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    base=st.sampled_from([TINY_VRPLIB, TINY_SOLOMON, TINY_SOLOMON.replace("\n", "\r\n")]),
    ops=st.lists(MUTATION, min_size=1, max_size=4),
    exact=st.booleans(),
)
def test_mutated_files_raise_only_instance_error(
    fuzz_file: Path, base: str, ops: list[tuple], exact: bool
) -> None:
    fuzz_file.write_bytes(mutate(base.encode(), ops))
    try:
        inst = read_instance(fuzz_file, rounding="exact" if exact else "dimacs")
    except InstanceError as exc:
        assert exc.path == str(fuzz_file)
        assert exc.line is None or exc.line >= 1
        return
    # Whatever was accepted must be a sound instance.
    assert find_problem(inst) is None
    assert inst.num_customers >= 1


# --------------------------------------------------------------------------- node ids

_SHUFFLE_PLAIN = Plain(
    name="SHUF",
    xy=[(0, 0), (0, 10), (10, 10), (10, 0), (-10, 0), (-10, -10)],
    demand=[0, 3, 4, 3, 5, 2],
    ready=[0, 0, 10, 20, 0, 30],
    due=[100, 50, 60, 80, 40, 90],
    service=[0, 5, 5, 5, 5, 5],
    capacity=10,
    vehicles=3,
)


def test_vrplib_rows_in_any_order_are_numbered_by_node_id(tmp_path: Path) -> None:
    """Customer c is VRPLIB node c + 1, whatever row (and section order) it is written on."""
    orders = [[3, 0, 5, 1, 4, 2], [5, 4, 3, 2, 1, 0], [1, 0, 2, 5, 3, 4], [2, 3, 4, 5, 0, 1]]
    shuffled, plain = tmp_path / "shuf.vrp", tmp_path / "plain.vrp"
    shuffled.write_text(vrplib_text(_SHUFFLE_PLAIN, orders))
    plain.write_text(vrplib_text(_SHUFFLE_PLAIN))
    inst = read_instance(shuffled)
    assert_same_data(inst, read_instance(plain))
    np.testing.assert_array_equal(inst.coords, _SHUFFLE_PLAIN.xy)
    np.testing.assert_array_equal(inst.demand, _SHUFFLE_PLAIN.demand)


def test_solomon_rows_in_any_order_are_numbered_by_customer_number(tmp_path: Path) -> None:
    shuffled, plain = tmp_path / "shuf.txt", tmp_path / "plain.txt"
    shuffled.write_text(solomon_text(_SHUFFLE_PLAIN, [4, 2, 0, 5, 1, 3]))
    plain.write_text(solomon_text(_SHUFFLE_PLAIN))
    inst = read_instance(shuffled)
    assert_same_data(inst, read_instance(plain))
    np.testing.assert_array_equal(inst.ready, _SHUFFLE_PLAIN.ready)
    np.testing.assert_array_equal(inst.due, _SHUFFLE_PLAIN.due)


def test_write_instance_that_fails_midway_keeps_the_previous_file(
    tmp_path: Path, tiny_instance: Instance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full disk is simulated by a writer that writes a fragment, then raises ENOSPC."""
    import errno

    path = tmp_path / "g.vrp"
    write_instance(path, tiny_instance)
    before = path.read_bytes()

    def full_disk(name: str, data: object, *args: object, **kwargs: object) -> None:
        Path(name).write_text("NAME : tr")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(vrplib, "write_instance", full_disk)
    with pytest.raises(OSError, match="No space"):
        write_instance(path, tiny_instance)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["g.vrp"]


@settings(
    max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    n=st.integers(2, 14),
    seed=st.integers(0, 10_000),
    data=st.data(),
)
def test_shuffled_rows_change_no_solve_or_check_result(
    n: int, seed: int, data: st.DataObject, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Rows in any order (VRPLIB sections shuffled one by one, Solomon rows shuffled).

    ``hqts solve`` (fixed seed and iterations) returns the same routes in node ids, and
    ``hqts check`` the same verdict and distance, as on the file with sorted rows.
    """
    import json

    from hqts.cli import main
    from hqts.model.generator import generate_instance
    from tests._layouts import from_arrays, simulate, sol_text

    gen = generate_instance(n, rng=np.random.default_rng(seed))
    i = gen.instance
    plain = from_arrays("P", i.coords, i.demand, i.ready, i.due, i.service, i.capacity,
                        i.num_vehicles)  # fmt: skip
    nodes = list(range(n + 1))
    orders = [data.draw(st.permutations(nodes)) for _ in range(4)]
    files = {
        "sorted.vrp": vrplib_text(plain),
        "shuffled.vrp": vrplib_text(plain, orders),
        "shuffled.txt": solomon_text(plain, data.draw(st.permutations(nodes))),
    }
    # A solution in node ids: the generator's plan, or everyone on one route (often not).
    routes = data.draw(st.sampled_from([[list(r) for r in gen.plan], [list(range(1, n + 1))]]))
    sol = tmp_path / "s.sol"
    sol.write_bytes(sol_text(routes, list(range(1, len(routes) + 1))))
    solved, checked = {}, {}
    for name, text in files.items():
        path, js = tmp_path / name, tmp_path / f"{name}.json"
        path.write_text(text)
        capsys.readouterr()
        rc = main(["solve", str(path), "--iterations", "60", "--seed", "1", "--quiet",
                   "--json", str(js)])  # fmt: skip
        doc = json.loads(js.read_text())
        solved[name] = (rc, doc["routes"], doc["distance"])
        capsys.readouterr()
        rc = main(["check", str(path), str(sol), "--summary"])
        out = capsys.readouterr().out
        checked[name] = (rc, [ln for ln in out.splitlines() if ln.startswith("Total")])
    assert len(set(map(repr, solved.values()))) == 1, solved
    assert len(set(map(repr, checked.values()))) == 1, checked
    # ... and agree with a plain re-simulation of the plain data.
    want = simulate(plain, routes)
    rc, total = checked["shuffled.txt"]
    assert rc == (0 if want.feasible else 1)
    assert float(total[0].split()[2]) == want.tenths / 10


def test_the_instance_shares_only_a_frozen_matrix_and_copies_a_writeable_one() -> None:
    # A writeable matrix is the caller's: the instance keeps its own copy. A read-only one
    # (what the readers build) is taken as it is, so that 5,000 customers do not copy 200 MB.
    rng = np.random.default_rng(0)
    mine = np.round(rng.uniform(1, 9, (4, 4)), 1)
    np.fill_diagonal(mine, 0.0)
    kw = dict(demand=[0, 1, 1, 1], ready=[0] * 4, due=[100] * 4, service=[0] * 4,
              capacity=5, num_vehicles=2)  # fmt: skip
    copied = Instance("w", None, distance=mine, **kw)  # type: ignore[arg-type]
    mine[1, 2] = 99.0
    assert copied.distance[1, 2] != 99.0 and not copied.distance.flags.writeable
    frozen = mine.copy()
    frozen.setflags(write=False)
    assert Instance("r", None, distance=frozen, **kw).distance is frozen  # type: ignore[arg-type]
    view = frozen[:, :]
    assert Instance("v", None, distance=view, **kw).distance is not view  # type: ignore[arg-type]


def test_a_read_instance_holds_the_matrix_it_built_once() -> None:
    from hqts.model.generator import demo_instance_path

    inst = read_instance(demo_instance_path())
    assert inst.distance.base is None and not inst.distance.flags.writeable
    assert inst.duration is inst.distance


# --- issue 30, item 12: a huge count in a tiny file -----------------------------------------

#: Reads one file in a child whose address space is capped at what it already uses plus
#: HEADROOM_MB, after every lazy import has happened (on a normal file): a reader that sizes
#: anything by the file's count (3.7 GB for VEHICLES : 100000000) dies with MemoryError.
_CAPPED_READ = """
import resource, sys
from hqts.base.errors import InputError
from hqts.io.instance import load_problem
load_problem(sys.argv[1])  # every lazy import, before the cap
size = next(int(line.split()[1]) for line in open("/proc/self/status")
            if line.startswith("VmSize:")) * 1024
cap = size + int(sys.argv[3]) * 2**20
resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
try:
    p = load_problem(sys.argv[2])
    print("read", p.instance.num_vehicles, len(p.vehicle_ids))
except InputError as exc:
    print("refused", exc)
"""
HEADROOM_MB = 200


def _tiny_vrplib(dimension: str = "4", vehicles: str = "2", short: bool = False) -> str:
    rows = range(1, 5)
    coords = "\n".join(f"{i} {3 * i} {2 * i}" for i in rows)
    demand = "\n".join(f"{i} {0 if i == 1 else 1}" for i in rows if not (short and i == 4))
    windows = "\n".join(f"{i} 0 1000" for i in rows)
    return (f"NAME : huge\nTYPE : CVRPTW\nDIMENSION : {dimension}\nVEHICLES : {vehicles}\n"
            f"CAPACITY : 10\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n{coords}\n"
            f"DEMAND_SECTION\n{demand}\nTIME_WINDOW_SECTION\n{windows}\nDEPOT_SECTION\n1\n-1\n"
            "EOF\n")  # fmt: skip


@pytest.mark.parametrize(
    ("dimension", "vehicles", "short", "expected"),
    [
        ("4", "999999999999", False, "read 3 3"),
        ("4", "100000000", False, "read 3 3"),
        ("999999999999", "2", True, "refused"),
    ],
)
def test_a_huge_count_in_a_tiny_file_stays_small(
    tmp_path: Path, dimension: str, vehicles: str, short: bool, expected: str
) -> None:
    import subprocess
    import sys

    normal = tmp_path / "normal.vrp"
    normal.write_text(_tiny_vrplib())
    huge = tmp_path / "huge.vrp"
    huge.write_text(_tiny_vrplib(dimension, vehicles, short))
    done = subprocess.run(
        [sys.executable, "-c", _CAPPED_READ, str(normal), str(huge), str(HEADROOM_MB)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith(expected), done.stdout
    if expected == "refused":
        assert "DIMENSION is 999999999999 (missing node 5, 6, 7, 8, 9, ...)" in done.stdout


def test_the_fleet_is_capped_at_one_vehicle_per_customer(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    path = tmp_path / "big_fleet.vrp"
    path.write_text(_tiny_vrplib(vehicles="10"))
    with caplog.at_level(logging.INFO, logger="hqts.io.instance"):
        assert read_instance(path).num_vehicles == 3
    assert "10 vehicles for 3 customers: the fleet is capped at 3" in caplog.text
    path.write_text(_tiny_vrplib(vehicles="2"))
    assert read_instance(path).num_vehicles == 2
