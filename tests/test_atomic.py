"""Atomic outputs: a failed write leaves the old file whole."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hqts.atomic import atomic_path, atomic_write_text, check_writable


def test_write_replaces_whole_file(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    target.write_text("old\n")
    atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_failed_write_keeps_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "out.sol"
    target.write_text("Route #1: 1 2\nCost 3\n")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("Route #1: 1")  # a fragment, then the writer dies
        raise RuntimeError("disk full")
    assert target.read_text() == "Route #1: 1 2\nCost 3\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.sol"]


def test_temporary_keeps_suffix_and_new_file_gets_umask_mode(tmp_path: Path) -> None:
    target = tmp_path / "plot.png"
    with atomic_path(target) as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"x")
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask


def test_check_writable_names_the_problem(tmp_path: Path) -> None:
    assert check_writable(tmp_path / "fine.json") is None
    assert "does not exist" in str(check_writable(tmp_path / "no" / "such.json"))
    assert check_writable(tmp_path) == "is a folder"
    ro = tmp_path / "ro.json"
    ro.write_text("{}")
    ro.chmod(0o444)
    if os.geteuid() != 0:  # root may write anything
        assert check_writable(ro) == "file is read-only"
