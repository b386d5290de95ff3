"""VRPLIB with explicit matrices, CVRP files without windows, and the ``auto`` rounding."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import vrplib

import hqts
from hqts.base.errors import InstanceError
from hqts.io import read_instance, write_instance
from hqts.io.vrplib import EDGE_WEIGHT_FORMATS, no_window_horizon
from hqts.model.instance import Instance
from tests._paths import solomon

#: Four nodes; the depot's window is the horizon. Customers 1..3 are VRPLIB nodes 2..4.
HEAD = """\
NAME : M4
TYPE : CVRPTW
DIMENSION : 4
VEHICLES : 2
CAPACITY : 10
SERVICE_TIME : 1
EDGE_WEIGHT_TYPE : EXPLICIT
EDGE_WEIGHT_FORMAT : {fmt}
EDGE_WEIGHT_SECTION
"""
TAIL = """\
DEMAND_SECTION
1 0
2 3
3 4
4 5
TIME_WINDOW_SECTION
1 0 1000
2 0 500
3 0 500
4 0 500
DEPOT_SECTION
1
-1
EOF
"""

ASYMMETRIC = np.array([[0, 3, 5.5, 7], [4, 0, 2, 6], [5, 2.5, 0, 1], [8, 6, 1.5, 0]], dtype=float)
SYMMETRIC = np.array([[0, 3, 5, 7], [3, 0, 2, 6], [5, 2, 0, 1], [7, 6, 1, 0]], dtype=float)


def _stream(fmt: str, m: np.ndarray) -> list[list[float]]:
    """The rows of ``m`` as TSPLIB95 lays them out for ``fmt``."""
    n = len(m)
    if fmt == "FULL_MATRIX":
        return [list(row) for row in m]
    if fmt == "LOWER_ROW":
        return [list(m[i, :i]) for i in range(1, n)]
    if fmt == "UPPER_ROW":
        return [list(m[i, i + 1 :]) for i in range(n - 1)]
    if fmt == "LOWER_DIAG_ROW":
        return [list(m[i, : i + 1]) for i in range(n)]
    return [list(m[i, i:]) for i in range(n)]  # UPPER_DIAG_ROW


def _text(fmt: str, rows: list[list[float]], head: str = HEAD, tail: str = TAIL) -> str:
    body = "".join(" ".join(f"{v:g}" for v in row) + "\n" for row in rows)
    return head.format(fmt=fmt) + body + tail


def _write(tmp_path: Path, text: str, name: str = "m.vrp") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("fmt", EDGE_WEIGHT_FORMATS)
def test_every_format_reads_the_matrix(tmp_path: Path, fmt: str) -> None:
    m = ASYMMETRIC if fmt == "FULL_MATRIX" else SYMMETRIC
    inst = read_instance(_write(tmp_path, _text(fmt, _stream(fmt, m))))
    np.testing.assert_array_equal(inst.distance, m)
    assert inst.timed_by_distance  # VRPLIB: travel time is the matrix
    assert inst.coords is None and not inst.has_coordinates
    assert inst.objective == "distance"
    np.testing.assert_array_equal(inst.demand, [0, 3, 4, 5])


@pytest.mark.parametrize("fmt", ["FULL_MATRIX", "LOWER_ROW"])
def test_matrix_agrees_with_the_vrplib_package(tmp_path: Path, fmt: str) -> None:
    """vrplib 2.2 reads these two formats; the others follow TSPLIB95 (tested above)."""
    m = ASYMMETRIC if fmt == "FULL_MATRIX" else SYMMETRIC
    path = _write(tmp_path, _text(fmt, _stream(fmt, m)))
    np.testing.assert_array_equal(
        read_instance(path).distance, vrplib.read_instance(str(path))["edge_weight"]
    )


def test_numbers_are_one_stream_whatever_the_line_breaks(tmp_path: Path) -> None:
    flat = [v for row in _stream("UPPER_DIAG_ROW", SYMMETRIC) for v in row]
    wrapped = [flat[:3], flat[3:4], flat[4:]]
    inst = read_instance(_write(tmp_path, _text("UPPER_DIAG_ROW", wrapped)))
    np.testing.assert_array_equal(inst.distance, SYMMETRIC)


def test_depot_with_another_id_reorders_the_matrix(tmp_path: Path) -> None:
    text = _text("FULL_MATRIX", _stream("FULL_MATRIX", ASYMMETRIC))
    text = text.replace("DEPOT_SECTION\n1\n", "DEPOT_SECTION\n3\n")
    text = text.replace("1 0\n2 3\n3 4\n", "1 4\n2 3\n3 0\n").replace("3 0 500", "3 0 2000")
    text = text.replace("1 0 1000", "1 0 500").replace("2 0 500", "2 0 500")
    inst = read_instance(_write(tmp_path, text.replace("3 0 2000", "3 0 1000")))
    order = [2, 0, 1, 3]
    np.testing.assert_array_equal(inst.distance, ASYMMETRIC[np.ix_(order, order)])


def test_coordinates_beside_a_matrix_are_kept_for_plots(tmp_path: Path) -> None:
    coords = "NODE_COORD_SECTION\n1 0 0\n2 1 0\n3 2 0\n4 3 0\n"
    text = _text("FULL_MATRIX", _stream("FULL_MATRIX", ASYMMETRIC), tail=coords + TAIL)
    inst = read_instance(_write(tmp_path, text))
    np.testing.assert_array_equal(inst.distance, ASYMMETRIC)  # the matrix, not the coordinates
    assert inst.has_coordinates and inst.coords[3, 0] == 3


def test_whole_tenths_are_shown_as_dimacs_others_exactly(tmp_path: Path) -> None:
    assert (
        read_instance(_write(tmp_path, _text("FULL_MATRIX", ASYMMETRIC.tolist()))).rounding
        == "dimacs"
    )
    odd = ASYMMETRIC.copy()
    odd[0, 1] = 3.14159
    assert read_instance(_write(tmp_path, _text("FULL_MATRIX", odd.tolist()))).rounding == "exact"


def test_missing_type_is_read_as_a_cvrptw(tmp_path: Path) -> None:
    text = _text("FULL_MATRIX", ASYMMETRIC.tolist()).replace("TYPE : CVRPTW\n", "")
    assert read_instance(_write(tmp_path, text)).num_customers == 3


def test_missing_type_without_windows_says_how_to_declare_a_cvrp(tmp_path: Path) -> None:
    text = _text("FULL_MATRIX", ASYMMETRIC.tolist()).replace("TYPE : CVRPTW\n", "")
    text = text[: text.index("TIME_WINDOW_SECTION")] + text[text.index("DEPOT_SECTION") :]
    with pytest.raises(InstanceError, match="TYPE : CVRP"):
        read_instance(_write(tmp_path, text))


CVRP = """\
NAME : X-tiny
COMMENT : a CVRPLIB X-style file
TYPE : CVRP
DIMENSION : 4
EDGE_WEIGHT_TYPE : EUC_2D
CAPACITY : 10
NODE_COORD_SECTION
1 0 0
2 1 1
3 4 0
4 0 7
DEMAND_SECTION
1 0
2 3
3 4
4 5
DEPOT_SECTION
1
-1
EOF
"""


def test_cvrp_without_windows_gets_a_horizon_that_never_binds(tmp_path: Path) -> None:
    inst = read_instance(_write(tmp_path, CVRP))
    assert inst.rounding == "round"  # CVRPLIB X's convention, by --rounding auto
    np.testing.assert_array_equal(inst.distance[0], [0, 1, 4, 7])  # nint(1.414) = 1
    assert not inst.ready.any()
    horizon = no_window_horizon(inst.duration, inst.service)
    assert np.all(inst.due == horizon) and np.isfinite(horizon)
    # The worst route there is (every customer, in the longest order) still ends in time.
    assert hqts.check_solution(inst, [[3, 1, 2]]).routes[0].time_feasible
    assert read_instance(_write(tmp_path, CVRP), rounding="dimacs").distance[0, 1] == 1.4


def test_cvrp_with_a_time_window_section_uses_it(tmp_path: Path) -> None:
    windows = "TIME_WINDOW_SECTION\n1 0 100\n2 0 50\n3 0 60\n4 0 70\n"
    inst = read_instance(_write(tmp_path, CVRP.replace("DEPOT_SECTION", windows + "DEPOT_SECTION")))
    np.testing.assert_array_equal(inst.due, [100, 50, 60, 70])


# --------------------------------------------------------------------------- bad matrices

#: (what to do to the FULL_MATRIX text, line, phrase); the section starts on line 10.
BAD_MATRICES = {
    "short_row": (lambda rows: [rows[0], rows[1][:3], *rows[2:]], 11, "row 2 has 3 numbers, not 4"),
    "long_row": (lambda rows: [rows[0], [*rows[1], 9], *rows[2:]], 11, "row 2 has 5 numbers"),
    "missing_row": (lambda rows: rows[:3], 9, "has 3 rows of 4"),
    "extra_row": (lambda rows: [*rows, [1, 2, 3, 4]], 14, "has 5 rows of 4"),
    "negative": (
        lambda rows: [rows[0], [4, 0, -2, 6], *rows[2:]],
        11,
        "-2; travel costs must be >= 0",
    ),
    "nan": (
        lambda rows: [rows[0], rows[1], ["nan", 2.5, 0, 1], rows[3]],
        12,
        "'nan' is not a number",
    ),
    "inf": (
        lambda rows: [rows[0], rows[1], rows[2], [8, "inf", 1.5, 0]],
        13,
        "'inf' is not a number",
    ),
    "diagonal": (
        lambda rows: [rows[0], rows[1], [5, 2.5, 7, 1], rows[3]],
        12,
        "node 3 to itself is 7",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_MATRICES))
def test_bad_matrix_gives_file_line_and_field(tmp_path: Path, case: str) -> None:
    change, line, phrase = BAD_MATRICES[case]
    rows = change(ASYMMETRIC.tolist())
    body = "".join(" ".join(str(v) for v in row) + "\n" for row in rows)
    path = _write(tmp_path, HEAD.format(fmt="FULL_MATRIX") + body + TAIL)
    with pytest.raises(InstanceError) as info:
        read_instance(path)
    assert phrase in info.value.message
    assert (info.value.line, info.value.field) == (line, "EDGE_WEIGHT_SECTION")
    assert str(info.value).startswith(f"{path}:{line}: EDGE_WEIGHT_SECTION: ")


def test_triangular_count_errors(tmp_path: Path) -> None:
    rows = _stream("LOWER_ROW", SYMMETRIC)
    with pytest.raises(InstanceError, match="has 5 numbers; LOWER_ROW of DIMENSION 4") as info:
        read_instance(_write(tmp_path, _text("LOWER_ROW", [rows[0], rows[1], rows[2][:2]])))
    assert info.value.line == 9
    with pytest.raises(InstanceError, match="first extra number") as info:
        read_instance(_write(tmp_path, _text("LOWER_ROW", [*rows, [5]])))
    assert info.value.line == 13
    diag = _stream("LOWER_DIAG_ROW", SYMMETRIC)
    diag[2][2] = 4
    with pytest.raises(InstanceError, match="node 3 to itself is 4") as info:
        read_instance(_write(tmp_path, _text("LOWER_DIAG_ROW", diag)))
    assert info.value.line == 12


def test_explicit_header_errors(tmp_path: Path) -> None:
    text = _text("FULL_MATRIX", ASYMMETRIC.tolist())
    with pytest.raises(InstanceError, match="unsupported EDGE_WEIGHT_FORMAT 'FUNCTION'") as info:
        read_instance(_write(tmp_path, text.replace("FULL_MATRIX", "FUNCTION")))
    assert (info.value.line, info.value.field) == (8, "EDGE_WEIGHT_FORMAT")
    with pytest.raises(InstanceError, match="unsupported EDGE_WEIGHT_TYPE 'GEO'"):
        read_instance(_write(tmp_path, text.replace(": EXPLICIT", ": GEO")))
    with pytest.raises(InstanceError, match="needs EDGE_WEIGHT_TYPE : EXPLICIT"):
        read_instance(_write(tmp_path, text.replace(": EXPLICIT", ": EUC_2D")))
    no_section = text[: text.index("EDGE_WEIGHT_SECTION")] + TAIL
    with pytest.raises(InstanceError, match="missing EDGE_WEIGHT_SECTION"):
        read_instance(_write(tmp_path, no_section))


def test_window_outside_the_horizon(tmp_path: Path) -> None:
    text = _text("FULL_MATRIX", ASYMMETRIC.tolist()).replace("3 0 500", "3 0 1200")
    with pytest.raises(
        InstanceError, match=r"window \[0, 1200\] is outside the depot's horizon"
    ) as info:
        read_instance(_write(tmp_path, text))
    assert (info.value.line, info.value.field) == (22, "TIME_WINDOW_SECTION")


# --------------------------------------------------------------------------- writing


def _matrix_only(inst: Instance, distance: np.ndarray | None = None) -> Instance:
    return Instance(
        name=inst.name, coords=None, demand=inst.demand, ready=inst.ready, due=inst.due,
        service=inst.service, capacity=inst.capacity, num_vehicles=inst.num_vehicles,
        distance=inst.distance if distance is None else distance,
    )  # fmt: skip


def test_matrix_only_instance_is_written_as_full_matrix(tmp_path: Path) -> None:
    inst = read_instance(_write(tmp_path, _text("FULL_MATRIX", ASYMMETRIC.tolist())))
    out = tmp_path / "out.vrp"
    write_instance(out, inst)
    text = out.read_text()
    assert "EDGE_WEIGHT_TYPE: EXPLICIT" in text and "EDGE_WEIGHT_FORMAT: FULL_MATRIX" in text
    back = read_instance(out)
    np.testing.assert_array_equal(back.distance, ASYMMETRIC)
    np.testing.assert_array_equal(vrplib.read_instance(str(out))["edge_weight"], ASYMMETRIC)


def test_distinct_duration_cannot_be_written_as_vrplib(tmp_path: Path) -> None:
    inst = Instance.from_arrays(
        distance=ASYMMETRIC, duration=ASYMMETRIC * 2, demand=[0, 1, 1, 1], ready=[0] * 4,
        due=[100] * 4, service=[0, 1, 1, 1], capacity=5, num_vehicles=2,
    )  # fmt: skip
    with pytest.raises(ValueError, match="VROOM JSON"):
        write_instance(tmp_path / "x.vrp", inst)


@pytest.mark.solomon
@pytest.mark.slow
def test_r101_as_full_matrix_gives_the_same_routes(tmp_path: Path) -> None:
    """Issue 15's done-when: R101 written as EXPLICIT FULL_MATRIX with its DIMACS distances
    solves to the same routes as the EUC_2D file, for seeds 1-3 at 20,000 iterations."""
    euc = read_instance(solomon("R101.vrp"))
    path = tmp_path / "R101-matrix.vrp"
    write_instance(path, _matrix_only(euc))
    assert "EXPLICIT" in path.read_text()
    explicit = read_instance(path)
    assert explicit.coords is None and explicit.rounding == "dimacs"
    np.testing.assert_array_equal(explicit.distance, euc.distance)
    for seed in (1, 2, 3):
        a = hqts.solve(euc, hqts.MaxIterations(20_000), seed=seed)
        b = hqts.solve(explicit, hqts.MaxIterations(20_000), seed=seed)
        assert a.routes == b.routes, f"seed {seed}"
        assert a.distance == b.distance
