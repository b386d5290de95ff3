"""Text read from a file, shown on a terminal as the characters it holds and nothing else.

An instance's ``NAME``, a path, a job id or a row of a bench CSV is data, not markup and not
terminal commands. Rich reads ``[bold]`` and ``[link=...]`` in a printed string as markup
(``[/bold]`` alone raises ``MarkupError``), and an escape sequence (``ESC ]0;title BEL``,
``ESC [2J``) reaches the terminal as it stands. So every line the CLI prints that may hold
file text goes through :func:`echo` (markup off, control characters written as ``\\x1b``),
and every table cell or progress field through :func:`plain` or :func:`markup_safe`.
"""

from __future__ import annotations

import logging
import sys
import unicodedata
from collections.abc import Sequence
from typing import Any

__all__ = [
    "PlainFormatter",
    "control_characters",
    "echo",
    "escape_controls",
    "markup_safe",
    "plain",
]

#: Unicode categories shown escaped: controls (C0, DEL, C1) and format characters (the
#: bidirectional overrides, zero-width joiners), which can make a line read other than it is.
_HIDDEN = ("Cc", "Cf")


#: Escapes as Python writes them, for the controls a user knows by name.
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape_char(ch: str) -> str:
    if unicodedata.category(ch) not in _HIDDEN:
        return ch
    if ch in _NAMED:
        return _NAMED[ch]
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def escape_controls(text: object) -> str:
    """``text`` with every control or format character written as ``\\n``, ``\\xNN`` or
    ``\\uNNNN``.

    Printable characters (any script) are kept; a tab or a newline is escaped too, so that
    one value stays on one line.
    """
    s = str(text)
    if s.isprintable():  # the common case: nothing to do
        return s
    return "".join(_escape_char(ch) for ch in s)


def control_characters(text: str) -> list[str]:
    """The control or format characters in ``text``, escaped (``['\\\\n']``); empty when none."""
    return sorted({_escape_char(ch) for ch in text if unicodedata.category(ch) in _HIDDEN})


def markup_safe(text: object) -> str:
    """``text`` for a place rich reads as markup (a progress column, a table cell)."""
    from rich.markup import escape

    return escape(escape_controls(text))


def plain(text: object) -> Any:
    """``text`` as a rich ``Text``: printed as it is, never read as markup."""
    from rich.text import Text

    return Text(escape_controls(text))


def echo(line: object, console: Any = None, *, stderr: bool = False) -> None:
    """Print one line that may hold file text: markup off, control characters escaped.

    Parameters
    ----------
    line
        The line (already formatted).
    console
        A rich console; ``None`` prints with :func:`print` (to stderr with ``stderr``).
    stderr
        Without a console, print to stderr.
    """
    text = escape_controls(line)
    if console is None:
        print(text, file=sys.stderr if stderr else sys.stdout)
        return
    console.print(text, markup=False, highlight=False, emoji=False)


class PlainFormatter(logging.Formatter):
    """A log formatter whose line (level, logger, message) has its control characters
    escaped: a warning may quote a file. A traceback after it keeps its lines."""

    def formatMessage(self, record: logging.LogRecord) -> str:  # noqa: N802 - logging's name
        return escape_controls(super().formatMessage(record))


def print_verdict(out: Any, feasible: bool, violations: Sequence[str]) -> int:
    """``hqts check``'s last lines: FEASIBLE, or INFEASIBLE and each violation as text;
    the exit code, 0 or 1 (one place for the plain, fleet and optional-visit checks)."""
    if feasible:
        out.print("FEASIBLE")
        return 0
    out.print("INFEASIBLE:")
    for v in violations:
        echo(f"  - {v}", out)
    return 1
