"""Reading TSPTW benchmark files (López-Ibáñez & Blum layout)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hqts.base.errors import InstanceError
from hqts.check.evaluation import evaluate_route
from hqts.io import looks_like_tsptw, read_tsptw

SAMPLE = """\
4
0 5 8 6
5 0 3 9
7 3 0 2
6 9 2 0
0 100
0 20
10 30
5 60
# sum of service times: 0
"""


def write(tmp_path: Path, text: str, name: str = "n3w20.001.txt") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_reads_the_layout(tmp_path: Path) -> None:
    inst = read_tsptw(write(tmp_path, SAMPLE))
    assert inst.name == "n3w20.001" and inst.num_customers == 3 and inst.num_vehicles == 1
    assert inst.distance[2, 0] == 7 and inst.distance[0, 2] == 8  # asymmetric kept
    assert list(inst.ready) == [0, 0, 10, 5] and list(inst.due) == [100, 20, 30, 60]
    assert not inst.service.any() and not inst.demand.any() and not inst.coords.any()
    rep = evaluate_route(inst, [1, 2, 3])
    assert rep.distance == 5 + 3 + 2 + 6 and rep.time_feasible and rep.feasible


def test_detected_by_content(tmp_path: Path, solomon_dir: Path) -> None:
    assert looks_like_tsptw(write(tmp_path, SAMPLE, "whatever.vrp"))
    assert not looks_like_tsptw(solomon_dir / "C101.vrp")
    assert not looks_like_tsptw(write(tmp_path, "C101\n\nVEHICLE\n", "c101.txt"))
    assert not looks_like_tsptw(tmp_path / "missing.txt")


@pytest.mark.parametrize(
    "text, line, field, match",
    [
        ("", None, None, "empty"),
        ("four\n", 1, "N", "not an integer"),
        ("1\n0\n0 10\n", 1, "N", "at least one customer"),
        ("3 3\n", 1, "N", "number of nodes alone"),
        ("2\n0 1\n1 0 4\n0 10\n0 10\n", 3, "matrix", "row 1 has 3 values"),
        ("2\n0 x\n1 0\n0 10\n0 10\n", 2, "matrix", "'x' is not a number"),
        ("2\n0 -1\n1 0\n0 10\n0 10\n", 2, "matrix", "negative"),
        ("2\n0 1\n1 0\n0 10\n", 4, "time window", "ends early"),
        ("2\n0 1\n1 0\n0 10\n9 5\n", 5, "time window", "after due"),
        ("2\n0 1\n1 0\n0 10\n0 inf\n", 5, "time window", "not finite"),
        ("2\n0 1\n1 0\n0 10\n0\n", 5, "time window", "expected 'ready due'"),
        ("2\n0 1\n1 0\n0 10\n0 10\n7 7\n", 6, None, "unexpected content"),
    ],
)
def test_errors_name_file_line_and_field(
    tmp_path: Path, text: str, line: int | None, field: str | None, match: str
) -> None:
    p = write(tmp_path, text)
    with pytest.raises(InstanceError, match=match) as err:
        read_tsptw(p)
    assert err.value.path == str(p) and err.value.line == line and err.value.field == field


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InstanceError, match="no such file"):
        read_tsptw(tmp_path / "nope.txt")


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    n=st.integers(2, 8),
    seed=st.integers(0, 2**31 - 1),
    comments=st.booleans(),
)
def test_round_trip(tmp_path: Path, n: int, seed: int, comments: bool) -> None:
    rng = np.random.default_rng(seed)
    d = rng.integers(0, 1000, size=(n, n))
    ready = rng.integers(0, 500, n)
    due = ready + rng.integers(0, 500, n)
    rows = [" ".join(map(str, r)) for r in d]
    tws = [f"{a}   {b}" for a, b in zip(ready, due, strict=True)]
    lines = [str(n), *rows, *tws]
    if comments:
        lines = ["# generated", lines[0] + "  # nodes", *lines[1:], "", "# end"]
    inst = read_tsptw(write(tmp_path, "\n".join(lines) + "\n"))
    assert np.array_equal(inst.distance, d)
    assert np.array_equal(inst.ready, ready) and np.array_equal(inst.due, due)
