"""Strict JSON output (hqts.base.jsonio): no NaN or Infinity, atomic files."""

from __future__ import annotations

import errno
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from hqts.base.jsonio import dumps, json_safe, write_json


def strict(text: str) -> object:
    def reject(name: str) -> object:
        raise ValueError(name)

    return json.loads(text, parse_constant=reject)


def test_non_finite_floats_become_null_at_any_depth() -> None:
    doc = {"gap": math.nan, "bound": -math.inf, "xs": [1.5, math.inf, (np.float64("nan"),)],
           "n": np.int64(3), "a": np.array([1.0, np.inf])}  # fmt: skip
    assert strict(dumps(doc)) == {
        "gap": None, "bound": None, "xs": [1.5, None, [None]], "n": 3, "a": [1.0, None]
    }  # fmt: skip
    assert json_safe(2.5) == 2.5 and json_safe("NaN") == "NaN"


def test_write_json_that_fails_midway_keeps_the_previous_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full disk is simulated by an fsync that raises ENOSPC after the data was written."""
    path = tmp_path / "r.json"
    write_json(path, {"distance": 1.0})

    def full_disk(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    with pytest.raises(OSError, match="No space"):
        write_json(path, {"distance": 2.0, "pad": "x" * 10_000})
    assert strict(path.read_text()) == {"distance": 1.0}
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_write_json_through_a_symlink_keeps_the_link(tmp_path: Path) -> None:
    real = tmp_path / "real.json"
    link = tmp_path / "link.json"
    real.write_text("{}")
    link.symlink_to(real)
    write_json(link, {"a": 1})
    assert link.is_symlink() and strict(real.read_text()) == {"a": 1}


# --- reading (issue 30, item 16) -----------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "field", "phrase"),
    [
        ('{"jobs": [{"id": NaN}]}', "jobs[0].id", "NaN is not a number"),
        ('{"a": [1, {"b": -Infinity}]}', "a[1].b", "-Infinity is not a number"),
        ('{"d": [[0, 1e400]]}', "d[0][1]", "overflows to infinity"),
        ('{"d": [[0, 1E+400]]}', "d[0][1]", "overflows to infinity"),
        ('{"d": ' + "1" * 401 + "}", "d", "an integer of 401 digits is too large"),
        ("[Infinity]", "[0]", "Infinity is not a number"),
    ],
)
def test_loads_refuses_what_strict_json_cannot_hold(text: str, field: str, phrase: str) -> None:
    from hqts.base.errors import InputError
    from hqts.base.jsonio import loads

    with pytest.raises(InputError) as info:
        loads(text, "f.json")
    assert (info.value.path, info.value.field) == ("f.json", field)
    assert phrase in info.value.message


def test_loads_keeps_what_strict_json_holds() -> None:
    from hqts.base.jsonio import MAX_INT, loads

    text = f'{{"a": [{MAX_INT}, 1e-400, 1.5e300, "NaN [[[[", true], "b": {{"c": null}}}}'
    assert loads(text) == {"a": [MAX_INT, 0.0, 1.5e300, "NaN [[[[", True], "b": {"c": None}}


@pytest.mark.parametrize(
    ("text", "line", "phrase"),
    [
        ('{"a": 1,\n"b": ' + "[" * 200_000, 2, "nested deeper than 64 levels"),
        ("[" * 65 + "]" * 65, 1, "nested deeper than 64 levels"),
        ('{"x":\n\n' + "9" * 5000 + "}", 3, "an integer with thousands of digits"),
        ('{"a": 1\n "b": 2}', 2, "not valid JSON: Expecting ',' delimiter"),
    ],
)
def test_loads_names_the_line(text: str, line: int, phrase: str) -> None:
    from hqts.base.errors import InputError
    from hqts.base.jsonio import loads

    with pytest.raises(InputError) as info:
        loads(text, "f.json")
    assert info.value.line == line and phrase in info.value.message


def test_nesting_at_the_limit_and_brackets_in_strings_are_read() -> None:
    from hqts.base.jsonio import MAX_DEPTH, loads

    assert loads("[" * MAX_DEPTH + "]" * MAX_DEPTH) is not None
    assert loads('["' + "[" * 1000 + '"]') == ["[" * 1000]


def test_read_json_names_the_file(tmp_path: Path) -> None:
    from hqts.base.errors import InputError
    from hqts.base.jsonio import read_json

    path = tmp_path / "x.json"
    path.write_bytes(b"\xef\xbb\xbf" + b'{"a": 1}')
    assert read_json(path) == {"a": 1}
    path.write_bytes(b'{"a": "\xff"}')
    with pytest.raises(InputError, match="not a UTF-8 text file"):
        read_json(path)
