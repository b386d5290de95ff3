"""The contract of ``hqts.cli.main`` on hostile input (issue 30, item 20).

Random VRPLIB headers and sections, known and unknown, and random VROOM JSON values (NaN,
Infinity, huge, deeply nested, of the wrong type) are written to a temporary folder and
solved in-process with a tiny iteration budget. Each ends in one of two ways:

* solved: exit 0 (feasible) or 1 (infeasible), with a result JSON that names every
  customer once;
* refused: exit 2 and exactly one line on stderr, ``hqts: FILE...: ...``, never a traceback.

Either way no file outside the temporary folder changes (the checkout is compared before
and after, and the input file itself is left as it was).
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hqts.cli import main
from tests.io.test_vroom import problem

ROOT = Path(__file__).resolve().parents[2]

#: A tiny valid VRPLIB instance: header lines, then sections of rows.
HEADER = [("NAME", "fuzz"), ("TYPE", "CVRPTW"), ("DIMENSION", "5"), ("VEHICLES", "3"),
          ("CAPACITY", "10"), ("EDGE_WEIGHT_TYPE", "EUC_2D")]  # fmt: skip
SECTIONS = {
    "NODE_COORD_SECTION": [["1", "0", "0"], ["2", "0", "10"], ["3", "10", "10"],
                           ["4", "10", "0"], ["5", "-10", "0"]],
    "DEMAND_SECTION": [["1", "0"], ["2", "3"], ["3", "4"], ["4", "3"], ["5", "5"]],
    "TIME_WINDOW_SECTION": [["1", "0", "200"], ["2", "0", "150"], ["3", "0", "160"],
                            ["4", "0", "180"], ["5", "0", "140"]],
    "SERVICE_TIME_SECTION": [["1", "0"], ["2", "5"], ["3", "5"], ["4", "5"], ["5", "5"]],
    "DEPOT_SECTION": [["1"], ["-1"]],
}  # fmt: skip

#: Values a field may be given: sound, huge, negative, not finite, not a number, not ASCII.
HOSTILE_TEXT = st.sampled_from([
    "0", "1", "2", "7", "-3", "2.5", "999999999999", "100000000", "1e400", "1e308", "nan",
    "inf", "-inf", "NaN", "abc", "", "２１", "2_1", "0x10", "1,5", "[1]", "\t", "EXPLICIT",
    "CVRP", "CVRPTW", "FULL_MATRIX", "9" * 400,
])  # fmt: skip
KEYS = st.sampled_from([
    "NAME", "TYPE", "DIMENSION", "VEHICLES", "CAPACITY", "EDGE_WEIGHT_TYPE", "SERVICE_TIME",
    "EDGE_WEIGHT_FORMAT", "COMMENT", "DISTANCE", "NODE_COORD_TYPE", "BOGUS", "VEHICLES ",
])  # fmt: skip
SECTION_NAMES = st.sampled_from([
    *SECTIONS, "EDGE_WEIGHT_SECTION", "RELEASE_TIME_SECTION", "PICKUP_SECTION",
    "CAPACITY_SECTION", "UNKNOWN_SECTION",
])  # fmt: skip


@st.composite
def vrplib_files(draw: st.DrawFn) -> str:
    """The tiny instance with a few headers and sections changed, added or removed."""
    header = list(HEADER)
    sections = copy.deepcopy(SECTIONS)
    for _ in range(draw(st.integers(1, 4))):
        action = draw(st.sampled_from(["set", "set", "add", "drop", "row", "cell", "section"]))
        if action == "set" and header:
            k = draw(st.integers(0, len(header) - 1))
            header[k] = (header[k][0], draw(HOSTILE_TEXT))
        elif action == "add":
            header.append((draw(KEYS), draw(HOSTILE_TEXT)))
        elif action == "drop":
            name = draw(st.sampled_from(sorted(sections)))
            del sections[name]
            if not sections:
                sections["DEPOT_SECTION"] = [["1"], ["-1"]]
        elif action == "row":
            name = draw(st.sampled_from(sorted(sections)))
            rows = sections[name]
            if rows and draw(st.booleans()):
                rows.pop(draw(st.integers(0, len(rows) - 1)))
            else:
                rows.append(list(draw(st.lists(HOSTILE_TEXT, min_size=1, max_size=3))))
        elif action == "cell":
            name = draw(st.sampled_from(sorted(sections)))
            rows = sections[name]
            if rows:
                row = rows[draw(st.integers(0, len(rows) - 1))]
                row[draw(st.integers(0, len(row) - 1))] = draw(HOSTILE_TEXT)
        else:
            rows = draw(st.lists(st.lists(HOSTILE_TEXT, min_size=1, max_size=3), max_size=3))
            sections[draw(SECTION_NAMES)] = [list(r) for r in rows]
    sep = draw(st.sampled_from([" : ", ": ", ":"]))
    lines = [f"{k}{sep}{v}" for k, v in header]
    for name, rows in sections.items():
        lines.append(name)
        lines += [" ".join(r) for r in rows]
    return "\n".join([*lines, "EOF", ""])


#: JSON values that have broken readers: not finite, huge, of the wrong type, nested.
HOSTILE_JSON: st.SearchStrategy[Any] = st.sampled_from([
    float("nan"), float("inf"), -float("inf"), 10**400, 2**64 + 1, 1e308, -1, 0, 1.5, True,
    False, None, "high", "", [], {}, [[[[[]]]]], [1, 2], {"a": 1}, 101,
])  # fmt: skip


def _paths(doc: Any, here: tuple[str | int, ...] = ()) -> Iterator[tuple[str | int, ...]]:
    """Every path of ``doc`` (objects' keys and arrays' indices), the root excepted."""
    if here:
        yield here
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*here, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, (*here, i))


@st.composite
def vroom_files(draw: st.DrawFn) -> str:
    """The VROOM problem of tests.io.test_vroom with a few values replaced or added."""
    doc = problem()
    for _ in range(draw(st.integers(1, 3))):
        every = list(_paths(doc))  # again: a change may have replaced a whole branch
        # Half the time a field outside the matrices (ids, indices, windows, amounts), which
        # are few beside the 50 matrix entries and where most readers' traps were.
        fields = [p for p in every if p[0] != "matrices"]
        where = draw(st.sampled_from(fields if fields and draw(st.booleans()) else every))
        node: Any = doc
        for part in where[:-1]:
            node = node[part]
        if isinstance(node, dict) and draw(st.integers(0, 4)) == 0:
            key = draw(st.sampled_from(["priority", "shipments", "skills", "setup", "x"]))
            node[key] = copy.deepcopy(draw(HOSTILE_JSON))
        else:
            # A copy: sampled_from gives the same list or dict each time, and a later step
            # may write into it, which made the strategy depend on earlier examples
            # (hypothesis' FlakyStrategyDefinition).
            node[where[-1]] = copy.deepcopy(draw(HOSTILE_JSON))
    text = json.dumps(doc)  # writes NaN and Infinity, as a careless writer would
    if draw(st.integers(0, 4)) == 0:
        depth = draw(st.sampled_from([63, 65, 200_000]))
        text = text[:-1] + ', "deep": ' + "[" * depth + "]" * depth + "}"
    return text


_CACHES = {".git", "__pycache__", ".hypothesis", ".pytest_cache", ".mypy_cache", ".ruff_cache"}


def _snapshot() -> dict[str, tuple[int, int]]:
    """Size and mtime of every file of the checkout but caches (numba writes its own)."""
    out = {}
    for base, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in _CACHES]
        for name in files:
            st_ = os.stat(os.path.join(base, name))
            out[os.path.join(base, name)] = (st_.st_size, st_.st_mtime_ns)
    return out


def _solve(text: str, suffix: str, check: Callable[[int, str, Path], None]) -> None:
    before = _snapshot()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = folder / f"input{suffix}"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        data = path.read_bytes()
        out, err = io.StringIO(), io.StringIO()
        argv = ["solve", str(path), "--iterations", "10", "--seed", "1", "--quiet",
                "--json", str(folder / "r.json"), "--sol", str(folder / "r.sol")]  # fmt: skip
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(argv)
            except SystemExit as exc:  # argparse; no argument here should reach it
                rc = int(exc.code or 0)
        check(rc, err.getvalue(), folder)
        assert path.read_bytes() == data  # the input is never written
    assert _snapshot() == before


def _solved_or_one_line(rc: int, err: str, folder: Path) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err, err
    if rc == 2:
        assert len(lines) == 1 and lines[0].startswith("hqts: "), err
        assert not (folder / "r.json").exists()
        return
    assert rc in (0, 1), (rc, err)
    doc = json.loads((folder / "r.json").read_text())
    served = sorted(c for route in doc["routes"] for c in route)
    assert served == list(range(1, len(served) + 1)) and served, doc["routes"]


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(text=vrplib_files())
def test_any_vrplib_file_is_solved_or_refused_in_one_line(text: str) -> None:
    _solve(text, ".vrp", _solved_or_one_line)


@SETTINGS
@given(text=vroom_files())
def test_any_vroom_problem_is_solved_or_refused_in_one_line(text: str) -> None:
    _solve(text, ".json", _solved_or_one_line)
