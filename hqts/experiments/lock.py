"""One sweep at a time per results CSV: an advisory lock (``fcntl.flock``) on the file.

Two benches on one CSV would both find the same runs missing and do every run twice (no
row is lost, but the time is). The bench holds an exclusive lock on the CSV itself for the
whole sweep, its reports included; a second one is refused at once, or waits for the lock
with ``--wait``. The lock is advisory: it binds hqts processes, not other programs, and it
ends with the process that holds it, however that process ends.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from hqts.base.errors import InputError


class SweepLockedError(InputError):
    """Another process holds the lock of the results CSV."""


@contextlib.contextmanager
def sweep_lock(csv_path: str | Path, wait: bool = False) -> Iterator[None]:
    """Hold the exclusive lock of ``csv_path`` within the block.

    The CSV is created (empty) if needed, so that there is a file to lock; when the block
    leaves it empty, it is removed again.

    Parameters
    ----------
    csv_path
        The results CSV.
    wait
        Block until the lock is free, instead of failing at once.

    Raises
    ------
    SweepLockedError
        Without ``wait``, when another process holds the lock.
    """
    path = Path(csv_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    existed = path.exists()
    fd = _acquire(path, wait)
    try:
        yield
    finally:
        try:
            if not existed and os.fstat(fd).st_size == 0:
                with contextlib.suppress(OSError):
                    path.unlink()
        finally:
            os.close(fd)  # releases the lock


def _acquire(path: Path, wait: bool) -> int:
    """An open descriptor of ``path`` holding its lock."""
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
            except BlockingIOError:
                raise SweepLockedError(
                    "another hqts bench is writing this results file (it holds the file's "
                    "lock); wait for it to end, or pass --wait",
                    path,
                    field="--out",
                ) from None
            # While we waited, the holder may have replaced the file (an old CSV migrated to
            # the new header): the lock must be on the file now at the path.
            held = os.fstat(fd)
            with contextlib.suppress(FileNotFoundError):
                now = os.stat(path)
                if (now.st_dev, now.st_ino) == (held.st_dev, held.st_ino):
                    return fd
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)
