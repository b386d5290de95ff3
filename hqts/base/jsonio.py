"""Strict JSON, in and out: no ``NaN`` or ``Infinity``, bounded numbers and nesting.

Python's :mod:`json` writes ``NaN``, ``Infinity`` and ``-Infinity`` by default; they are not
JSON, and strict parsers (``jq``, JavaScript, most other languages) reject the whole file.
Every JSON file hqts writes goes through :func:`dumps`, which maps a non-finite float to
``null`` and then serialises with ``allow_nan=False``, so no path can emit one.

Every JSON file hqts reads (VROOM problems and answers, result JSONs) goes through
:func:`loads` (or :func:`read_json`), which refuses, with an
:class:`~hqts.base.errors.InputError` naming the file and the line or the JSON path:

* ``NaN``, ``Infinity`` and ``-Infinity`` (Python's parser takes them; JSON has none);
* a number too large for a double (``1e400``, which Python reads as ``inf``), and an
  integer beyond ``2**64`` (VROOM's ids are 64-bit; a ``10**400`` duration is a typo);
* nesting deeper than :data:`MAX_DEPTH` arrays and objects, checked on the text before
  the recursive parser runs (200,000 ``[`` would otherwise raise :class:`RecursionError`).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hqts.base.atomic import atomic_write_text
from hqts.base.errors import InputError

__all__ = ["MAX_DEPTH", "MAX_INT", "dumps", "json_safe", "loads", "read_json", "write_json"]

#: Deepest nesting of arrays and objects read. A VROOM problem needs 5
#: (``matrices.car.durations[i][j]``), a result JSON about as many.
MAX_DEPTH = 64

#: Largest integer magnitude read: VROOM's ids are unsigned 64-bit integers.
MAX_INT = 2**64

# A string literal: blanked before the scans below (a "[" or a digit inside one is text).
_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')
# Byte tables for bytes.translate: keep only brackets; map every digit to "0" and "E" to "e".
_ALL = bytes(range(256))
_NOT_BRACKETS = bytes(c for c in range(256) if c not in b"[]{}")
_DIGITS = _ALL.translate(bytes.maketrans(b"123456789E", b"000000000e"))


def json_safe(value: object) -> object:
    """``value`` with non-finite floats as ``None`` and numpy scalars and arrays as Python ones.

    Parameters
    ----------
    value
        Nested dicts, lists, tuples and scalars.

    Returns
    -------
    object
        The same structure, made only of what strict JSON can hold (tuples become lists;
        anything else is left to :func:`json.dumps`).
    """
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        return json_safe(value.item())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def dumps(doc: object, indent: int | None = 2) -> str:
    """Serialise ``doc`` as strict JSON (see the module docstring).

    Raises
    ------
    ValueError
        Never for a float; only if something non-finite slipped past :func:`json_safe`.
    """
    return json.dumps(json_safe(doc), indent=indent, allow_nan=False)


def write_json(path: str | Path, doc: object) -> None:
    """Write ``doc`` as strict JSON to ``path``, atomically.

    Raises
    ------
    OSError
        When the file cannot be written; an existing file is then left as it was.
    """
    atomic_write_text(path, dumps(doc) + "\n")


# --- reading -------------------------------------------------------------------------------


class _Constant:
    """``NaN``, ``Infinity`` or ``-Infinity`` as read, kept to be refused with its JSON path."""

    def __init__(self, name: str) -> None:
        self.name = name


def _too_deep(bare: bytes) -> int | None:
    """The 1-based line where nesting first passes :data:`MAX_DEPTH`, or None.

    ``bare`` is the text with its strings blanked (a ``[`` inside one does not nest); JSON
    strings hold no raw newline, so line numbers are kept. Only the brackets are counted,
    with numpy: a 5 MB matrix takes milliseconds.
    """
    brackets = np.frombuffer(bare.translate(None, _NOT_BRACKETS), dtype=np.uint8)
    if brackets.size <= MAX_DEPTH:
        return None
    step = np.where((brackets == ord("[")) | (brackets == ord("{")), 1, -1)
    over = np.flatnonzero(np.cumsum(step) > MAX_DEPTH)
    if not over.size:
        return None
    text = np.frombuffer(bare, dtype=np.uint8)
    where = np.flatnonzero(np.isin(text, np.frombuffer(b"[]{}", dtype=np.uint8)))
    return bare.count(b"\n", 0, int(where[over[0]])) + 1


def _may_overflow(bare: bytes) -> bool:
    """Whether the text holds a run of 20 digits or a 3-digit positive exponent."""
    digits = bare.translate(_DIGITS)
    return b"0" * 20 in digits or b"e000" in digits or b"e+000" in digits


def _where(parts: list[str | int]) -> str:
    """``jobs[0].id`` from ``["jobs", 0, "id"]``."""
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _bad_value(doc: object) -> tuple[str, str] | None:
    """``(json path, what is wrong)`` of the first value strict JSON cannot hold, or None."""
    stack: list[tuple[object, list[str | int]]] = [(doc, [])]
    while stack:
        value, parts = stack.pop()
        if isinstance(value, _Constant):
            return _where(parts), f"{value.name} is not a number (JSON has no NaN or Infinity)"
        if isinstance(value, float) and not math.isfinite(value):
            return _where(parts), "is too large for a number (it overflows to infinity)"
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > MAX_INT:
            return _where(parts), f"an integer of {len(str(abs(value)))} digits is too large"
        if isinstance(value, dict):
            stack.extend((v, [*parts, str(k)]) for k, v in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend((v, [*parts, i]) for i, v in reversed(list(enumerate(value))))
    return None


def loads(text: str, source: str | Path | None = None) -> object:
    """Parse ``text`` as strict JSON (see the module docstring).

    Parameters
    ----------
    text
        The JSON text.
    source
        The file it came from, for the messages.

    Raises
    ------
    InputError
        Naming ``source`` and the line (syntax, nesting) or the JSON path in ``field``
        (``NaN``, ``Infinity``, a number too large).
    """
    bare = _STRING.sub(b'""', text.encode("utf-8", "surrogatepass"))
    line = _too_deep(bare)
    if line is not None:
        raise InputError(f"not valid JSON here: nested deeper than {MAX_DEPTH} levels", source,
                         line)  # fmt: skip
    flagged: list[str] = []

    def constant(name: str) -> _Constant:
        flagged.append(name)
        return _Constant(name)

    try:
        doc = json.loads(text, parse_constant=constant)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not valid JSON: {exc.msg} (column {exc.colno})", source, exc.lineno
        ) from None
    except ValueError:  # an integer past Python's 4,300-digit conversion limit
        m = re.search(r"[0-9]{4300,}", text)
        line = None if m is None else text.count("\n", 0, m.start()) + 1
        raise InputError("not valid JSON here: an integer with thousands of digits", source,
                         line) from None  # fmt: skip
    except RecursionError:  # the text check above should make this unreachable
        raise InputError("not valid JSON: nested too deeply", source) from None
    if flagged or _may_overflow(bare):
        bad = _bad_value(doc)
        if bad is not None:
            raise InputError(bad[1], source, None, bad[0] or "(top level)")
    return doc


def read_json(path: str | Path) -> object:
    """The strict JSON of a file (:func:`loads`); a UTF-8 byte-order mark is allowed.

    Raises
    ------
    InputError
        When the file cannot be read, is not UTF-8, or is not strict JSON.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"cannot be read ({exc.strerror or exc})", p) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"not a UTF-8 text file ({exc.reason})", p) from None
    return loads(text, p)
