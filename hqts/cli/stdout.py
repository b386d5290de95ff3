"""Standard output that fails in one known way.

A summary printed to a closed pipe (``hqts solve ... | head -c1``) or a full device
(``> /dev/full``) raises :class:`OSError` from wherever the print happened, or even at the
interpreter's exit. Wrapped by :func:`guarded_stdout`, every write and flush of
``sys.stdout`` raises :class:`StdoutError` instead, which the CLI turns into one line on
stderr. The commands write their files before the summary, so such a failure loses none.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from typing import Any, TextIO

from hqts.base.errors import HQTSError


class StdoutError(HQTSError):
    """Standard output cannot be written (a closed pipe, a full device)."""

    def __init__(self, exc: OSError) -> None:
        self.reason = exc.strerror or str(exc)
        super().__init__(
            f"stdout: cannot write the summary ({self.reason}); the files, if any, were "
            "written before it"
        )


class _Guarded:
    """A text stream that raises :class:`StdoutError` where the wrapped one raises OSError."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as exc:
            raise StdoutError(exc) from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise StdoutError(exc) from None

    def __getattr__(self, name: str) -> Any:  # isatty, fileno, encoding, ...
        return getattr(self._stream, name)


def silence_stdout() -> None:
    """Point file descriptor 1 at ``/dev/null``, so that the interpreter's final flush of
    what is still buffered cannot fail again (and print "Exception ignored ...").

    Only for the process's own stdout: a stream put in its place (a test's capture) is
    left alone.
    """
    if sys.stdout is not sys.__stdout__:
        return
    with contextlib.suppress(OSError, ValueError):
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.__stdout__.fileno() if sys.__stdout__ else 1)
        os.close(fd)


@contextlib.contextmanager
def guarded_stdout() -> Iterator[None]:
    """Within the block, ``sys.stdout`` raises :class:`StdoutError`; it is flushed at the
    end, so that a failure shows here rather than at the interpreter's exit."""
    original = sys.stdout
    sys.stdout = _Guarded(original)  # type: ignore[assignment]
    try:
        yield
        sys.stdout.flush()
    finally:
        sys.stdout = original
