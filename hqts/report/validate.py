"""Check the fields of a result JSON that a report shows, before anything is drawn.

A result JSON is a file: anyone may have edited it. Every field the solve report reads is
checked for its type here (a number is a JSON number, finite; a count a whole number >= 0; a
name a string), so that a bad one ends in one line naming its JSON path
(``stats.router_calls``) and exit 2, never in a traceback nor in markup on the page. The page
still escapes every text it shows (:func:`hqts.report.page.esc`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from hqts.base.errors import InputError

__all__ = ["check_result_doc"]


def _shown(value: object) -> str:
    """A short quote of a bad value for the message."""
    try:
        text = json.dumps(value, allow_nan=True)
    except (TypeError, ValueError):  # pragma: no cover - parsed JSON always dumps
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _fail(path: Path, field: str, value: object, expected: str) -> InputError:
    return InputError(f"{_shown(value)} is not {expected}", path, None, field)


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _positive(value: object) -> bool:
    return _number(value) and float(value) > 0  # type: ignore[arg-type]


def _nonneg(value: object) -> bool:
    return _number(value) and float(value) >= 0  # type: ignore[arg-type]


def _count(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _integer(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _text(value: object) -> bool:
    return isinstance(value, str)


def _flag(value: object) -> bool:
    return isinstance(value, bool)


#: Top-level fields the report reads: (check, what it must be). ``null`` is always allowed.
_TOP: dict[str, tuple[Callable[[object], bool], str]] = {
    "instance": (_text, "a string (the instance's name)"),
    "source": (_text, "a string (the instance file)"),
    "rounding": (_text, "a string (the rounding convention)"),
    "router": (_text, "a string (the router's name)"),
    "formulation": (_text, "a string (the formulation's name)"),
    "sampler": (_text, "a string (the sampler's name)"),
    "distance": (_nonneg, "a finite number >= 0"),
    "bks": (_positive, "a finite number > 0 (the best-known distance)"),
    "gap_pct": (_number, "a finite number (the gap in percent)"),
    "runtime_s": (_nonneg, "a finite number of seconds >= 0"),
    "time_limit_s": (_positive, "a number of seconds > 0"),
    "iterations": (_count, "a whole number >= 0"),
    "seed": (_integer, "an integer"),
    "interrupted": (_flag, "true or false"),
    "feasible": (_flag, "true or false"),
}

#: Fields of ``stats`` the report reads.
_STATS: dict[str, tuple[Callable[[object], bool], str]] = {
    "router_calls": (_count, "a whole number >= 0"),
    "cache_hits": (_count, "a whole number >= 0"),
}

#: Fields of each ``history`` entry.
_HISTORY: dict[str, tuple[Callable[[object], bool], str]] = {
    "elapsed_s": (_nonneg, "a finite number of seconds >= 0"),
    "best_distance": (_number, "a finite number"),
    "iteration": (_count, "a whole number >= 0"),
}


def _fields(
    doc: Mapping[str, Any],
    spec: Mapping[str, tuple[Callable[[object], bool], str]],
    prefix: str,
    path: Path,
    required: tuple[str, ...] = (),
) -> None:
    for key, (ok, expected) in spec.items():
        if key not in doc:
            if key in required:
                raise InputError("missing", path, None, f"{prefix}{key}")
            continue
        value = doc[key]
        if value is not None and not ok(value):
            raise _fail(path, f"{prefix}{key}", value, expected)


def _stats(stats: object, path: Path) -> None:
    if stats is None:
        return
    if not isinstance(stats, dict):
        raise _fail(path, "stats", stats, "an object (the run's statistics)")
    _fields(stats, _STATS, "stats.", path)
    calls = stats.get("calls")
    if calls is None:
        return
    if not isinstance(calls, list):
        raise _fail(path, "stats.calls", calls, "an array (one object per router call)")
    for k, call in enumerate(calls):
        if not isinstance(call, dict):
            raise _fail(path, f"stats.calls[{k}]", call, "an object (one router call)")
        sampler = call.get("sampler")
        if sampler is not None and not isinstance(sampler, str):
            raise _fail(path, f"stats.calls[{k}].sampler", sampler, "a string or null")


def _history(history: object, path: Path) -> None:
    if history is None:
        return
    if not isinstance(history, list):
        raise _fail(path, "history", history, "an array (the best distance over time)")
    for k, entry in enumerate(history):
        if not isinstance(entry, dict):
            raise _fail(path, f"history[{k}]", entry, "an object")
        _fields(entry, _HISTORY, f"history[{k}].", path, required=("elapsed_s", "best_distance"))


def check_result_doc(doc: Mapping[str, Any], path: str | Path) -> None:
    """Check every field of a result JSON that the solve report reads.

    Parameters
    ----------
    doc
        The parsed document (its ``routes`` already checked).
    path
        The file, for the message.

    Raises
    ------
    InputError
        For the first field of the wrong type, naming its JSON path (``history[2].elapsed_s``)
        and what it must be.
    """
    p = Path(path)
    _fields(doc, _TOP, "", p)
    _stats(doc.get("stats"), p)
    _history(doc.get("history"), p)
