"""Strict JSON output: no ``NaN`` or ``Infinity``, written atomically.

Python's :mod:`json` writes ``NaN``, ``Infinity`` and ``-Infinity`` by default; they are not
JSON, and strict parsers (``jq``, JavaScript, most other languages) reject the whole file.
Every JSON file hqts writes goes through :func:`dumps`, which maps a non-finite float to
``null`` and then serialises with ``allow_nan=False``, so no path can emit one.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hqts.base.atomic import atomic_write_text

__all__ = ["dumps", "json_safe", "write_json"]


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
