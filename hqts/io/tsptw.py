"""Reading TSPTW benchmark files (López-Ibáñez & Blum collection: Dumas et al. 1995 and later).

Layout::

    N                      number of nodes, the depot (node 0) included
    c00 c01 ... c0,N-1     N rows of N travel times (row i = from node i)
    ...
    e0 l0                  N lines "ready due", node 0 (the depot) first
    ...

Lines starting with ``#`` (and anything after a ``#``) are comments. There are no service
times (the collection folds them into the matrix); the objective is the sum of travel times,
which is :func:`hqts.check.evaluation.route_distance` of the returned instance. The matrix need not
be symmetric nor satisfy the triangle inequality.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hqts.base.errors import InstanceError
from hqts.model.instance import Instance

#: Capacity given to a TSPTW instance: it has no demands, so any positive number works.
TSPTW_CAPACITY = 1e9


def _lines(path: Path) -> list[tuple[int, list[str]]]:
    """Non-empty lines as (1-based line number, tokens), comments removed."""
    if not path.exists():
        raise InstanceError("no such file", path)
    if path.is_dir():
        raise InstanceError("is a directory, not an instance file", path)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise InstanceError(f"not a text file ({exc.reason})", path) from None
    out = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        body = raw.split("#", 1)[0].split()
        if body:
            out.append((lineno, body))
    return out


def looks_like_tsptw(path: str | Path) -> bool:
    """Whether a file has the TSPTW benchmark layout (by content, not by name).

    True when the first non-comment line is a single integer and the next one has that many
    numbers. Solomon and VRPLIB files start with a name or ``KEY : value`` line instead.
    """
    try:
        with Path(path).open(encoding="utf-8", errors="replace") as fh:
            head: list[list[str]] = []
            for raw in fh:
                body = raw.split("#", 1)[0].split()
                if body:
                    head.append(body)
                if len(head) == 2:
                    break
    except OSError:
        return False
    if len(head) < 2 or len(head[0]) != 1:
        return False
    try:
        n = int(head[0][0])
        [float(t) for t in head[1]]
    except ValueError:
        return False
    return n >= 1 and len(head[1]) == n


def _number(tok: str, path: Path, line: int, what: str) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise InstanceError(f"{tok!r} is not a number", path, line, what) from None
    if not math.isfinite(v):
        raise InstanceError(f"{tok!r} is not finite", path, line, what)
    return v


def read_tsptw(path: str | Path, name: str | None = None) -> Instance:
    """Read a TSPTW benchmark file into an :class:`~hqts.model.instance.Instance`.

    Parameters
    ----------
    path
        The file.
    name
        Instance name; the file name without extension by default.

    Returns
    -------
    Instance
        Node 0 is the depot; ``distance`` is the matrix as given; coordinates are zeros,
        demands and service times 0, capacity :data:`TSPTW_CAPACITY`, one vehicle, and
        ``rounding="exact"`` (no rounding is applied to a given matrix).

    Raises
    ------
    InstanceError
        With the file, line and field (``N``, ``matrix``, ``time window``) of the first
        problem: a missing or non-integer node count, a row of the wrong length, a value that
        is not a finite number, a negative travel time, ``ready > due``, missing or extra
        lines.
    """
    p = Path(path)
    lines = _lines(p)
    n = _node_count(lines, p)
    dist = _matrix(lines[1 : 1 + n], n, p)
    ready, due = _windows(lines[1 + n : 1 + 2 * n], p)
    if len(lines) > 1 + 2 * n:
        lineno, toks = lines[1 + 2 * n]
        raise InstanceError(
            f"unexpected content after the {n} time windows: {' '.join(toks[:4])!r}",
            p,
            lineno,
        )
    return Instance(
        name=name or p.stem,
        coords=np.zeros((n, 2)),
        demand=np.zeros(n),
        ready=ready,
        due=due,
        service=np.zeros(n),
        capacity=TSPTW_CAPACITY,
        num_vehicles=1,
        rounding="exact",
        distance=dist,
        source=p,
    )


def _node_count(lines: list[tuple[int, list[str]]], p: Path) -> int:
    """N from the first line; the file must then hold N matrix rows and N windows."""
    if not lines:
        raise InstanceError("empty file", p)
    lineno, first = lines[0]
    if len(first) != 1:
        raise InstanceError(
            f"expected the number of nodes alone, got {len(first)} values", p, lineno, "N"
        )
    try:
        n = int(first[0])
    except ValueError:
        raise InstanceError(f"{first[0]!r} is not an integer", p, lineno, "N") from None
    if n < 2:
        raise InstanceError(
            f"need the depot and at least one customer, got N = {n}", p, lineno, "N"
        )
    if len(lines) < 1 + 2 * n:
        part = "matrix" if len(lines) < 1 + n else "time window"
        raise InstanceError(
            f"file ends early: expected {n} matrix rows and {n} time windows after N",
            p,
            lines[-1][0],
            part,
        )
    return n


def _matrix(rows: list[tuple[int, list[str]]], n: int, p: Path) -> np.ndarray:
    """The ``n x n`` travel-time matrix, as given (non-negative finite numbers)."""
    dist = np.empty((n, n))
    for r, (lineno, toks) in enumerate(rows):
        if len(toks) != n:
            raise InstanceError(
                f"row {r} has {len(toks)} values, expected {n}", p, lineno, "matrix"
            )
        for c, tok in enumerate(toks):
            v = _number(tok, p, lineno, "matrix")
            if v < 0:
                raise InstanceError(
                    f"travel time {r}->{c} is negative ({tok})", p, lineno, "matrix"
                )
            dist[r, c] = v
    return dist


def _windows(rows: list[tuple[int, list[str]]], p: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(ready, due)`` of every node, with ``ready <= due``."""
    ready = np.empty(len(rows))
    due = np.empty(len(rows))
    for r, (lineno, toks) in enumerate(rows):
        if len(toks) != 2:
            raise InstanceError(
                f"node {r}: expected 'ready due', got {len(toks)} values", p, lineno, "time window"
            )
        ready[r] = _number(toks[0], p, lineno, "time window")
        due[r] = _number(toks[1], p, lineno, "time window")
        if ready[r] > due[r]:
            raise InstanceError(
                f"node {r}: ready {toks[0]} is after due {toks[1]}", p, lineno, "time window"
            )
    return ready, due
