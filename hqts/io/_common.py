"""Text primitives shared by the instance readers: numbered lines, numbers, parsed content.

Every reader reports problems as :class:`~hqts.base.errors.InstanceError` with the path, the
1-based line (as an editor numbers it) and the field.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from hqts.base.errors import InstanceError
from hqts.model.instance import ROUNDINGS, Rounding

#: Why a fleet instance is refused where only today's CVRPTW is handled.
FLEET_REFUSAL = (
    "vehicle types, several depots, route limits or site dependence (a fleet instance, "
    "PyVRP's dialect) are not handled by the search yet; `hqts check` judges a solution of it"
)

# Larger magnitudes are certainly typos and would overflow the squared distances.
_MAX_ABS = 1e12
_INT_RE = re.compile(r"[+-]?\d{1,12}\Z", re.ASCII)
_FLOAT_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,3})?\Z", re.ASCII)
#: A VRPLIB ``KEY : value`` line or a bare ``KEY`` (a section name or ``EOF``).
HEADER_RE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\s*(?::\s*(.*))?\Z")


@dataclass(frozen=True)
class Line:
    """One non-blank line of the file: its 1-based number and its stripped text."""

    number: int
    text: str


def read_lines(path: Path) -> list[Line]:
    """The non-blank lines of a text file, numbered as an editor numbers them."""
    if not path.exists():
        raise InstanceError("no such file", path)
    if path.is_dir():
        raise InstanceError("is a directory, not an instance file", path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InstanceError(f"cannot be read ({exc.strerror or exc})", path) from None
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise InstanceError("not a text file (contains NUL bytes)", path, line)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InstanceError(f"not a UTF-8 text file ({exc.reason})", path, line) from None
    # Split on "\n" only: str.splitlines() also breaks on form feeds and other separators,
    # which would make our line numbers disagree with the user's editor.
    lines = [Line(k, raw.strip()) for k, raw in enumerate(text.split("\n"), start=1) if raw.strip()]
    if not lines:
        raise InstanceError("the file is empty", path)
    return lines


def to_float(token: str, path: Path, line: int, what: str) -> float:
    if not _FLOAT_RE.match(token):
        raise InstanceError(f"{token!r} is not a number", path, line, what)
    value = float(token)
    if not math.isfinite(value) or abs(value) > _MAX_ABS:
        raise InstanceError(f"{token!r} is out of range", path, line, what)
    return value


def to_int(token: str, path: Path, line: int, what: str) -> int:
    if not _INT_RE.match(token):
        if _FLOAT_RE.match(token):
            raise InstanceError(f"{token!r} is not an integer", path, line, what)
        raise InstanceError(f"{token!r} is not a number", path, line, what)
    return int(token)


@dataclass
class Parsed:
    """What a parser found, in instance order (depot first), with where each value came from.

    ``lines[category][i]`` is the line that defined ``category`` (``"coord"``, ``"demand"``,
    ``"window"``, ``"service"``) of node ``i``; ``fields[category]`` names it as the file does.
    """

    name: str
    coords: list[tuple[float, float]] | None
    demand: list[float]
    ready: list[float]
    due: list[float]
    service: list[float]
    capacity: float
    num_vehicles: int
    labels: list[str]
    lines: dict[str, list[int | None]] = field(default_factory=dict)
    fields: dict[str, str] = field(default_factory=dict)
    #: An explicit ``(n+1, n+1)`` travel matrix in instance order, or None (from ``coords``).
    distance: NDArray[np.float64] | None = None
    #: The file gives no time windows (VRPLIB ``TYPE : CVRP``): ``ready``/``due`` are
    #: placeholders, and the reader sets a horizon that cannot bind.
    windowless: bool = False
    #: The distance convention the file's own benchmark set uses (``--rounding auto``).
    convention: Rounding = "dimacs"


#: ``rounding`` of :func:`hqts.io.read_instance`: a convention, or ``"auto"`` (the file's
#: own).
ReadRounding = Literal["auto", "dimacs", "exact", "round"]
READ_ROUNDINGS: tuple[ReadRounding, ...] = ("auto", *ROUNDINGS)


def matrix_convention(matrix: NDArray[np.float64]) -> Rounding:
    """How the totals of an explicit matrix are summed and shown: ``"dimacs"`` or ``"exact"``.

    The matrix itself is never rounded; the label only decides how totals are summed and
    shown (:func:`hqts.check.evaluation.exact_sum`,
    :func:`hqts.check.evaluation.round_cost`), since the
    search never reads it. A matrix whose entries are all whole tenths (DIMACS distances
    written out, or integers) has totals that are whole tenths, so it is labelled
    ``"dimacs"``: its totals are snapped to the tenth and shown with one decimal, exactly as
    for the coordinate file it may come from (R101 as a matrix then reports 1637.7 and a gap
    of 0.00 % to its best-known 1637.7, as the EUC_2D file does). Any other matrix is
    ``"exact"``: totals by ``math.fsum``, shown to 4 decimals.
    """
    tenths = matrix * 10.0
    return "dimacs" if bool(np.all(np.abs(tenths - np.rint(tenths)) <= 1e-6)) else "exact"
