"""Atomic file output: write to a temporary file beside the target, then ``os.replace`` it.

A disk that fills up, a killed process or a crash mid-write then leaves either the old file
or the complete new one, never a truncated fragment. The temporary file lives in the target's
folder so that ``os.replace`` is a rename within one file system, which POSIX makes atomic.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text", "check_writable"]


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on a clean exit, move it onto ``path``.

    For writers that want a file name (vrplib, matplotlib's ``savefig``). If the body
    raises, the temporary file is removed and ``path`` is left as it was. A symbolic link
    is written through (the file it points to is replaced, the link stays); a device or
    pipe (``/dev/null``, ``/dev/stdout``) is written directly, as renaming onto it would
    replace the device node.

    Parameters
    ----------
    path
        The final file.

    Yields
    ------
    Path
        A fresh, empty file in the same folder, with the same suffix as ``path`` (some
        writers choose the format from it).
    """
    target = _resolve(path)
    if target.exists() and not target.is_file():
        # A device or a pipe (``--json /dev/stdout``, ``/dev/null``): renaming onto it would
        # replace the device node itself, so write through it; atomicity means nothing there.
        yield target
        return
    fd, tmp_name = tempfile.mkstemp(
        prefix=f".{target.name}.", suffix=f".tmp{target.suffix}", dir=target.parent or "."
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        _keep_mode(target, tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see the module docstring)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see the module docstring)."""
    atomic_write_bytes(path, text.encode(encoding))


def check_writable(path: str | Path) -> str | None:
    """Say why ``path`` cannot be written, or return ``None`` when it can.

    Checks what a later atomic write needs: an existing folder (not a regular file) in
    which a file can be created, and a target that is not a folder. Nothing is left behind.
    Root passes permission checks, so for root only the folder tests and the probe file
    (which fails on a read-only file system) can refuse a path.
    """
    target = _resolve(path)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        return "is a folder"
    if target.exists() and not target.is_file():
        return None if os.access(target, os.W_OK) else "cannot be written"
    if folder.exists() and not folder.is_dir():
        return f"{folder} is not a folder"
    if not folder.is_dir():
        return f"folder {folder} does not exist"
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".probe", dir=folder)
    except OSError as exc:
        return f"cannot create a file in {folder}: {exc.strerror or exc}"
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    if target.exists() and not os.access(target, os.W_OK):
        return "file is read-only"
    return None


def _resolve(path: str | Path) -> Path:
    # Write through a symbolic link rather than replace the link with a file.
    target = Path(path)
    return Path(os.path.realpath(target)) if target.is_symlink() else target


def _keep_mode(target: Path, tmp: Path) -> None:
    # mkstemp makes the file 0600; a replaced file keeps its mode, a new one gets the
    # mode an ordinary open() would give it under the current umask.
    try:
        mode = target.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    os.chmod(tmp, mode)
