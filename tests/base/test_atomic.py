"""Atomic outputs: a failed write leaves the old file whole."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hqts.base.atomic import atomic_path, atomic_write_text, check_writable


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


def test_check_writable_refuses_a_folder_that_is_a_regular_file(tmp_path: Path) -> None:
    """Root cannot create a file under a regular file either (unlike a chmod 444 folder)."""
    plain = tmp_path / "plain"
    plain.write_text("")
    assert check_writable(plain / "out.sol") == f"{plain} is not a folder"


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
def test_a_pipe_is_written_through_not_replaced(tmp_path: Path) -> None:
    """A FIFO stands for /dev/null and /dev/stdout: renaming onto one would replace the node.

    (The real /dev/null is not used: a regression would replace it for the whole machine.)
    """
    import stat
    import threading

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    assert check_writable(fifo) is None
    atomic_write_text(fifo, "through the pipe\n")
    reader.join(timeout=5)
    assert got == [b"through the pipe\n"]
    assert stat.S_ISFIFO(fifo.lstat().st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["pipe"]


def test_a_symlink_is_written_through(tmp_path: Path) -> None:
    real, link = tmp_path / "real.sol", tmp_path / "link.sol"
    real.write_text("old\n")
    link.symlink_to(real)
    atomic_write_text(link, "new\n")
    assert link.is_symlink() and real.read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.sol", "real.sol"]
