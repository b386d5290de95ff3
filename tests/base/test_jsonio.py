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
