"""Reading and writing VRPLIB solution files (``.sol``).

Layout::

    Route #1: 5 3 7 8
    Route #2: 13 17 18
    Cost 827.3

Customers are numbered ``1..n``; the depot (0) is not written.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import vrplib

from hqts.errors import SolutionFileError
from hqts.instance import Instance

Routes = tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class SolutionFile:
    """Content of a ``.sol`` file.

    Attributes
    ----------
    routes
        The routes, in file order.
    cost
        The value of the ``Cost`` line, or ``None`` when there is none.
    path
        Where it was read from.
    """

    routes: Routes
    cost: float | None
    path: Path | None = None


def read_solution(path: str | Path, instance: Instance | None = None) -> SolutionFile:
    """Read a VRPLIB ``.sol`` file.

    Parameters
    ----------
    path
        The file.
    instance
        When given, customer numbers are checked against ``1..n``.

    Raises
    ------
    SolutionFileError
        With the file, line and field of the first problem found.
    """
    p = Path(path)
    if not p.exists():
        raise SolutionFileError("no such file", p)
    if p.is_dir():
        raise SolutionFileError("is a directory, not a solution file", p)
    try:
        text = p.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise SolutionFileError(f"not a text file ({exc.reason})", p) from None
    routes: list[tuple[int, ...]] = []
    cost: float | None = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        low = line.lower()
        if low.startswith("route"):
            if ":" not in line:
                raise SolutionFileError("expected 'Route #k: c1 c2 ...'", p, lineno, "Route")
            body = line.split(":", 1)[1].split()
            stops: list[int] = []
            for tok in body:
                try:
                    c = int(tok)
                except ValueError:
                    raise SolutionFileError(
                        f"customer {tok!r} is not an integer", p, lineno, "Route"
                    ) from None
                if instance is not None and not 1 <= c <= instance.num_customers:
                    raise SolutionFileError(
                        f"customer {c} is not in 1..{instance.num_customers}", p, lineno, "Route"
                    )
                stops.append(c)
            routes.append(tuple(stops))
        elif low.startswith("cost"):
            parts = line.replace(":", " ").split()
            if len(parts) < 2:
                raise SolutionFileError("missing value", p, lineno, "Cost")
            try:
                cost = float(parts[1])
            except ValueError:
                raise SolutionFileError(
                    f"value {parts[1]!r} is not a number", p, lineno, "Cost"
                ) from None
            if not math.isfinite(cost):
                raise SolutionFileError(f"value {parts[1]!r} is not finite", p, lineno, "Cost")
        else:
            # Other key/value lines (Time, Vehicles, ...) are allowed by VRPLIB; ignore them.
            continue
    if not routes:
        raise SolutionFileError("no 'Route #k:' lines", p)
    return SolutionFile(tuple(routes), cost, p)


def write_solution(
    path: str | Path, routes: Sequence[Sequence[int]], cost: float, **extra: object
) -> None:
    """Write routes as a VRPLIB ``.sol`` file (empty routes are left out)."""
    data: dict[str, object] = {"Cost": cost, **extra}
    vrplib.write_solution(str(path), [list(map(int, r)) for r in routes if len(r)], data)


def normalize_routes(routes: Sequence[Sequence[int]]) -> Routes:
    """Drop empty routes and make everything hashable ints."""
    return tuple(tuple(int(c) for c in r) for r in routes if len(r))
