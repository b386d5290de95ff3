"""Reading and writing CVRPTW instances, with errors that point at the offending line.

Two layouts are read, recognised by their content (never by the file extension):

* **VRPLIB** (the CVRPTW flavour used for the Solomon set, e.g. ``C101.vrp``)::

      NAME : C101
      TYPE : CVRPTW
      DIMENSION : 101
      VEHICLES : 25
      CAPACITY : 200
      SERVICE_TIME : 90          (or a SERVICE_TIME_SECTION; the depot gets 0)
      EDGE_WEIGHT_TYPE : EUC_2D
      NODE_COORD_SECTION
      1 40 50
      ...
      DEMAND_SECTION
      TIME_WINDOW_SECTION
      DEPOT_SECTION
      1
      -1
      EOF

* **Solomon's original text layout** (``C101.txt``): a name line, a ``VEHICLE`` block
  (``NUMBER CAPACITY`` header and one values line) and a ``CUSTOMER`` table with the columns
  ``CUST NO. XCOORD. YCOORD. DEMAND READY TIME DUE DATE SERVICE TIME``; customer 0 is the
  depot. CRLF line ends, trailing blanks and blank lines are accepted.

The depot always becomes node 0 of the :class:`~hqts.instance.Instance` and the customers
follow **by increasing node id, whatever the order of the rows**, which is the numbering of
the VRPLIB ``.sol`` files: with the depot as VRPLIB node 1, customer ``c`` is node ``c + 1``;
in Solomon's layout customer ``c`` is ``CUST NO. c``. The ids must be exactly ``1..DIMENSION``
(VRPLIB) or ``0..n`` (Solomon); a duplicate, a gap or an id out of range is an error.

The :mod:`vrplib` package is used for writing only: it does not report line numbers, so the
reader is a small line-aware parser of its own. Every problem ends in
:class:`~hqts.errors.InstanceError` carrying the path, the 1-based line and the field.
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import vrplib

from hqts.atomic import atomic_path
from hqts.errors import InstanceError
from hqts.evaluation import TIME_EPS
from hqts.instance import ROUNDINGS, Instance, Rounding

logger = logging.getLogger(__name__)

InstanceFormat = Literal["vrplib", "solomon"]

#: Values of the VRPLIB ``TYPE`` field that describe a CVRPTW instance.
ACCEPTED_TYPES = ("CVRPTW", "VRPTW")

# Larger magnitudes are certainly typos and would overflow the squared distances.
_MAX_ABS = 1e12
_INT_RE = re.compile(r"[+-]?\d{1,12}\Z", re.ASCII)
_FLOAT_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,3})?\Z", re.ASCII)
_HEADER_RE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\s*(?::\s*(.*))?\Z")

_SOLOMON_COLUMNS = (
    "CUST NO.",
    "XCOORD.",
    "YCOORD.",
    "DEMAND",
    "READY TIME",
    "DUE DATE",
    "SERVICE TIME",
)

#: VRPLIB data sections read by :func:`read_instance`, with the number of values per row.
_VRPLIB_SECTIONS = {
    "NODE_COORD_SECTION": 2,
    "DEMAND_SECTION": 1,
    "TIME_WINDOW_SECTION": 2,
    "SERVICE_TIME_SECTION": 1,
}
_REQUIRED_SECTIONS = ("NODE_COORD_SECTION", "DEMAND_SECTION", "TIME_WINDOW_SECTION")


# --------------------------------------------------------------------------- text and tokens


@dataclass(frozen=True)
class _Line:
    """One non-blank line of the file: its 1-based number and its stripped text."""

    number: int
    text: str


def _read_lines(path: Path) -> list[_Line]:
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
    lines = [
        _Line(k, raw.strip()) for k, raw in enumerate(text.split("\n"), start=1) if raw.strip()
    ]
    if not lines:
        raise InstanceError("the file is empty", path)
    return lines


def _to_float(token: str, path: Path, line: int, what: str) -> float:
    if not _FLOAT_RE.match(token):
        raise InstanceError(f"{token!r} is not a number", path, line, what)
    value = float(token)
    if not math.isfinite(value) or abs(value) > _MAX_ABS:
        raise InstanceError(f"{token!r} is out of range", path, line, what)
    return value


def _to_int(token: str, path: Path, line: int, what: str) -> int:
    if not _INT_RE.match(token):
        if _FLOAT_RE.match(token):
            raise InstanceError(f"{token!r} is not an integer", path, line, what)
        raise InstanceError(f"{token!r} is not a number", path, line, what)
    return int(token)


def detect_format(lines: Sequence[str]) -> InstanceFormat | None:
    """Tell the layout of an instance from its (stripped, non-blank) lines.

    Parameters
    ----------
    lines
        The file's lines.

    Returns
    -------
    "vrplib", "solomon" or None
        ``None`` when the text looks like neither.
    """
    for text in lines:
        up = text.upper()
        m = _HEADER_RE.match(text)
        if m and (m.group(2) is not None or up.endswith("_SECTION")):
            return "vrplib"
        if up == "VEHICLE" or up == "CUSTOMER" or up.startswith("CUST NO"):
            return "solomon"
    return None


# --------------------------------------------------------------------------- parsed content


@dataclass
class _Parsed:
    """What a parser found, in instance order (depot first), with where each value came from.

    ``lines[category][i]`` is the line that defined ``category`` (``"coord"``, ``"demand"``,
    ``"window"``, ``"service"``) of node ``i``; ``fields[category]`` names it as the file does.
    """

    name: str
    coords: list[tuple[float, float]]
    demand: list[float]
    ready: list[float]
    due: list[float]
    service: list[float]
    capacity: float
    num_vehicles: int
    labels: list[str]
    lines: dict[str, list[int | None]] = field(default_factory=dict)
    fields: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class _Row:
    node: int
    values: tuple[float, ...]
    line: int


@dataclass(frozen=True)
class _Spec:
    value: str
    line: int


# --------------------------------------------------------------------------- VRPLIB


def _parse_vrplib(lines: list[_Line], path: Path) -> _Parsed:
    specs: dict[str, _Spec] = {}
    sections: dict[str, list[_Row]] = {}
    section_line: dict[str, int] = {}
    depots: list[tuple[int, int]] = []
    current: str | None = None
    depot_closed = False
    seen: dict[str, dict[int, int]] = {}  # section -> node -> line (linear, not quadratic)

    for ln in lines:
        text = ln.text
        m = _HEADER_RE.match(text)
        key = m.group(1).upper() if m else ""
        if m and (m.group(2) is not None or key.endswith("_SECTION") or key == "EOF"):
            if key == "EOF":
                break
            if key in specs or key in section_line:
                first = specs[key].line if key in specs else section_line[key]
                raise InstanceError(f"appears twice (first on line {first})", path, ln.number, key)
            value = m.group(2)
            if key.endswith("_SECTION") and not value:
                section_line[key] = ln.number
                sections[key] = []
                current = key
                depot_closed = False
                if key not in _VRPLIB_SECTIONS and key != "DEPOT_SECTION":
                    logger.debug("%s:%d: ignoring section %s", path, ln.number, key)
                continue
            specs[key] = _Spec((value or "").strip(), ln.number)
            current = None
            continue
        # A data row.
        if current is None or (current == "DEPOT_SECTION" and depot_closed):
            raise InstanceError(
                f"unexpected line {text[:40]!r} outside any section", path, ln.number
            )
        tokens = text.split()
        if current == "DEPOT_SECTION":
            for tok in tokens:
                node = _to_int(tok, path, ln.number, current)
                if node == -1:
                    depot_closed = True
                    break
                depots.append((node, ln.number))
            continue
        if current not in _VRPLIB_SECTIONS:
            continue
        width = _VRPLIB_SECTIONS[current]
        if len(tokens) != width + 1:
            raise InstanceError(
                f"expected a node id and {width} value{'s' if width > 1 else ''}, "
                f"found {len(tokens) - 1} value{'s' if len(tokens) != 2 else ''} after the id",
                path,
                ln.number,
                current,
            )
        node = _to_int(tokens[0], path, ln.number, current)
        values = tuple(_to_float(t, path, ln.number, current) for t in tokens[1:])
        first_line = seen.setdefault(current, {}).setdefault(node, ln.number)
        if first_line != ln.number:
            raise InstanceError(
                f"node {node} appears twice (first on line {first_line})",
                path,
                ln.number,
                current,
            )
        sections[current].append(_Row(node, values, ln.number))

    # Header fields.
    if "TYPE" in specs:
        kind = specs["TYPE"].value
        if kind.upper() not in ACCEPTED_TYPES:
            raise InstanceError(
                f"unknown TYPE {kind!r}; expected {' or '.join(ACCEPTED_TYPES)}",
                path,
                specs["TYPE"].line,
                "TYPE",
            )
    if "EDGE_WEIGHT_TYPE" in specs and specs["EDGE_WEIGHT_TYPE"].value.upper() != "EUC_2D":
        raise InstanceError(
            f"unsupported EDGE_WEIGHT_TYPE {specs['EDGE_WEIGHT_TYPE'].value!r}; only EUC_2D",
            path,
            specs["EDGE_WEIGHT_TYPE"].line,
            "EDGE_WEIGHT_TYPE",
        )
    if "DIMENSION" not in specs:
        raise InstanceError("missing DIMENSION", path, None, "DIMENSION")
    dim_spec = specs["DIMENSION"]
    dim = _to_int(dim_spec.value, path, dim_spec.line, "DIMENSION")
    if dim < 2:
        raise InstanceError(
            f"is {dim}; need at least 2 (the depot and one customer)",
            path,
            dim_spec.line,
            "DIMENSION",
        )
    if "CAPACITY" not in specs:
        raise InstanceError("missing CAPACITY", path, None, "CAPACITY")
    capacity = _to_float(specs["CAPACITY"].value, path, specs["CAPACITY"].line, "CAPACITY")
    if capacity <= 0:
        raise InstanceError(
            f"must be positive, got {specs['CAPACITY'].value}",
            path,
            specs["CAPACITY"].line,
            "CAPACITY",
        )
    for name in (*_REQUIRED_SECTIONS, "DEPOT_SECTION"):
        if name not in section_line:
            raise InstanceError(f"missing {name}", path, None, name)
    if "SERVICE_TIME" in specs and "SERVICE_TIME_SECTION" in section_line:
        raise InstanceError(
            "both SERVICE_TIME and SERVICE_TIME_SECTION are given; keep one",
            path,
            section_line["SERVICE_TIME_SECTION"],
            "SERVICE_TIME_SECTION",
        )

    # Row counts: when every section agrees on a count that is not DIMENSION, the
    # DIMENSION line is the one that is wrong.
    data_sections = [s for s in _VRPLIB_SECTIONS if s in section_line]
    counts = {len(sections[s]) for s in data_sections}
    if len(counts) == 1 and dim not in counts:
        (count,) = counts
        raise InstanceError(
            f"is {dim}, but every section has {count} rows", path, dim_spec.line, "DIMENSION"
        )
    for s in data_sections:
        for row in sections[s]:
            if not 1 <= row.node <= dim:
                raise InstanceError(
                    f"node {row.node} is outside 1..{dim} (DIMENSION on line {dim_spec.line})",
                    path,
                    row.line,
                    s,
                )
    for s in data_sections:
        rows = sections[s]
        if len(rows) < dim:
            present = {r.node for r in rows}
            missing = [k for k in range(1, dim + 1) if k not in present][:5]
            more = ", ..." if dim - len(rows) > len(missing) else ""
            raise InstanceError(
                f"has {len(rows)} rows, but DIMENSION is {dim} "
                f"(missing node {', '.join(map(str, missing))}{more})",
                path,
                section_line[s],
                s,
            )

    # The depot.
    if not depots:
        raise InstanceError("lists no depot", path, section_line["DEPOT_SECTION"], "DEPOT_SECTION")
    if len(depots) > 1:
        raise InstanceError(
            f"lists {len(depots)} depots; only one is supported",
            path,
            depots[1][1],
            "DEPOT_SECTION",
        )
    depot, depot_line = depots[0]
    if not 1 <= depot <= dim:
        raise InstanceError(f"depot {depot} is outside 1..{dim}", path, depot_line, "DEPOT_SECTION")

    # Customers by node id, not by row: customer k of a .sol is the k-th id after the
    # depot. The checks above make the ids of every section exactly 1..dim.
    order = [depot] + [node for node in range(1, dim + 1) if node != depot]
    by_id = {s: {r.node: r for r in sections[s]} for s in data_sections}

    def column(s: str, k: int) -> list[float]:
        return [by_id[s][node].values[k] for node in order]

    def lines_of(s: str) -> list[int | None]:
        return [by_id[s][node].line for node in order]

    lines_map: dict[str, list[int | None]] = {
        "coord": lines_of("NODE_COORD_SECTION"),
        "demand": lines_of("DEMAND_SECTION"),
        "window": lines_of("TIME_WINDOW_SECTION"),
    }
    fields_map = {
        "coord": "NODE_COORD_SECTION",
        "demand": "DEMAND_SECTION",
        "window": "TIME_WINDOW_SECTION",
    }
    if "SERVICE_TIME_SECTION" in by_id:
        service = column("SERVICE_TIME_SECTION", 0)
        lines_map["service"] = lines_of("SERVICE_TIME_SECTION")
        fields_map["service"] = "SERVICE_TIME_SECTION"
    elif "SERVICE_TIME" in specs:
        spec = specs["SERVICE_TIME"]
        value = _to_float(spec.value, path, spec.line, "SERVICE_TIME")
        service = [0.0] + [value] * (dim - 1)
        lines_map["service"] = [None] + [spec.line] * (dim - 1)
        fields_map["service"] = "SERVICE_TIME"
    else:
        service = [0.0] * dim
        lines_map["service"] = [None] * dim
        fields_map["service"] = "SERVICE_TIME"

    if "VEHICLES" in specs:
        spec = specs["VEHICLES"]
        vehicles = _to_int(spec.value, path, spec.line, "VEHICLES")
        if vehicles < 1:
            raise InstanceError(f"must be at least 1, got {vehicles}", path, spec.line, "VEHICLES")
    else:
        vehicles = dim - 1
        logger.warning(
            "%s: no VEHICLES field; allowing one vehicle per customer (%d)", path, vehicles
        )

    xs, ys = column("NODE_COORD_SECTION", 0), column("NODE_COORD_SECTION", 1)
    return _Parsed(
        name=specs["NAME"].value if specs.get("NAME") and specs["NAME"].value else path.stem,
        coords=list(zip(xs, ys, strict=True)),
        demand=column("DEMAND_SECTION", 0),
        ready=column("TIME_WINDOW_SECTION", 0),
        due=column("TIME_WINDOW_SECTION", 1),
        service=service,
        capacity=capacity,
        num_vehicles=vehicles,
        labels=[f"node {node}" for node in order],
        lines=lines_map,
        fields=fields_map,
    )


# --------------------------------------------------------------------------- Solomon


def _next_line(lines: list[_Line], k: int, path: Path, expected: str) -> _Line:
    if k >= len(lines):
        raise InstanceError(f"the file ends before {expected}", path, lines[-1].number)
    return lines[k]


def _parse_solomon(lines: list[_Line], path: Path) -> _Parsed:
    ups = [ln.text.upper() for ln in lines]
    if "VEHICLE" not in ups:
        raise InstanceError("missing VEHICLE block", path, None, "VEHICLE")
    k = ups.index("VEHICLE")
    name = lines[0].text if k > 0 else path.stem

    header = _next_line(lines, k + 1, path, "the 'NUMBER CAPACITY' header")
    if "NUMBER" not in header.text.upper() or "CAPACITY" not in header.text.upper():
        raise InstanceError(
            f"expected the header 'NUMBER CAPACITY', found {header.text[:40]!r}",
            path,
            header.number,
            "VEHICLE",
        )
    values = _next_line(lines, k + 2, path, "the vehicle number and capacity")
    tokens = values.text.split()
    if len(tokens) != 2:
        raise InstanceError(
            f"expected 2 values (NUMBER CAPACITY), found {len(tokens)}",
            path,
            values.number,
            "VEHICLE",
        )
    vehicles = _to_int(tokens[0], path, values.number, "NUMBER")
    if vehicles < 1:
        raise InstanceError(f"must be at least 1, got {vehicles}", path, values.number, "NUMBER")
    capacity = _to_float(tokens[1], path, values.number, "CAPACITY")
    if capacity <= 0:
        raise InstanceError(f"must be positive, got {tokens[1]}", path, values.number, "CAPACITY")

    block = _next_line(lines, k + 3, path, "the CUSTOMER block")
    if block.text.upper() != "CUSTOMER":
        raise InstanceError(
            f"expected 'CUSTOMER', found {block.text[:40]!r}", path, block.number, "CUSTOMER"
        )
    table = _next_line(lines, k + 4, path, "the CUSTOMER column header")
    if not table.text.upper().startswith("CUST"):
        raise InstanceError(
            "expected the column header 'CUST NO. XCOORD. YCOORD. DEMAND READY TIME "
            f"DUE DATE SERVICE TIME', found {table.text[:40]!r}",
            path,
            table.number,
            "CUSTOMER",
        )
    rows: list[tuple[int, list[float], int]] = []
    seen: dict[int, int] = {}
    for ln in lines[k + 5 :]:
        tokens = ln.text.split()
        if len(tokens) != len(_SOLOMON_COLUMNS):
            raise InstanceError(
                f"expected {len(_SOLOMON_COLUMNS)} values ({' | '.join(_SOLOMON_COLUMNS)}), "
                f"found {len(tokens)}",
                path,
                ln.number,
                "CUSTOMER",
            )
        cust = _to_int(tokens[0], path, ln.number, _SOLOMON_COLUMNS[0])
        if cust < 0:
            raise InstanceError(
                f"customer number {cust} is negative", path, ln.number, _SOLOMON_COLUMNS[0]
            )
        if cust in seen:
            raise InstanceError(
                f"customer {cust} appears twice (first on line {seen[cust]})",
                path,
                ln.number,
                _SOLOMON_COLUMNS[0],
            )
        seen[cust] = ln.number
        vals = [
            _to_float(t, path, ln.number, col)
            for t, col in zip(tokens[1:], _SOLOMON_COLUMNS[1:], strict=True)
        ]
        rows.append((cust, vals, ln.number))
    if not rows:
        raise InstanceError("the CUSTOMER table has no rows", path, table.number, "CUSTOMER")
    if 0 not in seen:
        raise InstanceError(
            "no depot: the table has no customer 0", path, table.number, _SOLOMON_COLUMNS[0]
        )
    n = len(rows) - 1
    missing = [c for c in range(n + 1) if c not in seen][:5]
    if missing:
        raise InstanceError(
            f"customer numbers must run 0..{n} without gaps; missing "
            f"{', '.join(map(str, missing))}",
            path,
            table.number,
            _SOLOMON_COLUMNS[0],
        )
    # By customer number, not by row: the numbers are exactly 0..n (checked above).
    ordered = sorted(rows, key=lambda r: r[0])
    row_lines: list[int | None] = [r[2] for r in ordered]
    return _Parsed(
        name=name,
        coords=[(r[1][0], r[1][1]) for r in ordered],
        demand=[r[1][2] for r in ordered],
        ready=[r[1][3] for r in ordered],
        due=[r[1][4] for r in ordered],
        service=[r[1][5] for r in ordered],
        capacity=capacity,
        num_vehicles=vehicles,
        labels=[f"customer {r[0]}" if r[0] else "the depot (customer 0)" for r in ordered],
        lines={c: list(row_lines) for c in ("coord", "demand", "window", "service")},
        fields={
            "coord": "XCOORD./YCOORD.",
            "demand": "DEMAND",
            "window": "DUE DATE",
            "service": "SERVICE TIME",
        },
    )


# --------------------------------------------------------------------------- validation


@dataclass(frozen=True)
class InstanceProblem:
    """The first reason an instance cannot be solved.

    Attributes
    ----------
    node
        Index of the node concerned (0 = depot).
    category
        ``"demand"``, ``"service"`` or ``"window"``: which data is wrong.
    message
        A sentence for the user; it names the node as ``{label}``.
    """

    node: int
    category: str
    message: str


def find_problem(instance: Instance, labels: Sequence[str] | None = None) -> InstanceProblem | None:
    """Look for data that make an instance impossible to solve.

    Checks, in this order: the depot has no demand and no service time; demands are not
    negative and fit in one vehicle; service times are not negative; ``ready <= due`` at every
    node; and every customer can be served on a route of its own (depot → customer → depot)
    with the instance's own distances: the earliest start ``max(ready_0 + d_0i, ready_i)``
    is at most ``due_i`` and that start plus ``service_i + d_i0`` is at most ``due_0``.

    Parameters
    ----------
    instance
        The data to check.
    labels
        How to name each node in messages (default ``"customer i"``).

    Returns
    -------
    InstanceProblem or None
        The first problem found, or ``None`` when the instance is sound.
    """
    n1 = instance.num_nodes
    names = (
        list(labels)
        if labels is not None
        else ["the depot"] + [f"customer {i}" for i in range(1, n1)]
    )
    demand, service = instance.demand, instance.service
    ready, due, cap = instance.ready, instance.due, instance.capacity

    def first(mask: np.ndarray) -> int | None:
        idx = np.flatnonzero(mask)
        return int(idx[0]) if idx.size else None

    if demand[0] != 0:
        return InstanceProblem(0, "demand", f"the depot's demand must be 0, got {demand[0]:g}")
    if service[0] != 0:
        return InstanceProblem(
            0, "service", f"the depot's service time must be 0, got {service[0]:g}"
        )
    if (i := first(demand < 0)) is not None:
        return InstanceProblem(i, "demand", f"{names[i]} has a negative demand {demand[i]:g}")
    if (i := first(demand > cap)) is not None:
        return InstanceProblem(
            i, "demand", f"{names[i]} has demand {demand[i]:g} > vehicle capacity {cap:g}"
        )
    if (i := first(service < 0)) is not None:
        return InstanceProblem(
            i, "service", f"{names[i]} has a negative service time {service[i]:g}"
        )
    if (i := first(ready > due)) is not None:
        return InstanceProblem(
            i, "window", f"{names[i]} has ready time {ready[i]:g} after due date {due[i]:g}"
        )
    dist = instance.distance
    start = np.maximum(ready[0] + dist[0, :], ready)
    if (i := first(start[1:] > due[1:] + TIME_EPS)) is not None:
        i += 1
        return InstanceProblem(
            i,
            "window",
            f"{names[i]} cannot be served even on a route of its own: the earliest arrival "
            f"{start[i]:g} is after its due date {due[i]:g}",
        )
    back = start + service + dist[:, 0]
    if (i := first(back[1:] > due[0] + TIME_EPS)) is not None:
        i += 1
        return InstanceProblem(
            i,
            "window",
            f"{names[i]} cannot be served even on a route of its own: the vehicle gets back "
            f"to the depot at {back[i]:g}, after the depot's due date {due[0]:g}",
        )
    return None


def validate_instance(instance: Instance) -> None:
    """Raise :class:`~hqts.errors.InstanceError` when :func:`find_problem` finds a problem.

    The error carries ``instance.source`` but no line (use :func:`read_instance` for that).
    """
    problem = find_problem(instance)
    if problem is not None:
        raise InstanceError(problem.message, instance.source)


# --------------------------------------------------------------------------- public API


def read_instance(path: str | Path, rounding: Rounding = "dimacs") -> Instance:
    """Read and validate a CVRPTW instance in VRPLIB or Solomon layout.

    Parameters
    ----------
    path
        The instance file; its layout is recognised from its content.
    rounding
        Distance convention of the returned instance, see :func:`hqts.instance.distance_matrix`.
        The feasibility checks (a customer must be servable on a route of its own) use it too.

    Returns
    -------
    Instance
        The depot is node 0, the customers follow by increasing node id (not row order).

    Raises
    ------
    InstanceError
        For a missing, unreadable, empty or binary file, an unknown layout, a missing field or
        section, a malformed or duplicate row, or data that make the problem impossible
        (``ready > due``, negative demand, demand above capacity, a customer that cannot be
        served even alone). The error gives the file, the 1-based line and the field
        whenever they exist.
    """
    if rounding not in ROUNDINGS:
        raise ValueError(f"unknown rounding {rounding!r}; choose from {ROUNDINGS}")
    p = Path(path)
    lines = _read_lines(p)
    fmt = detect_format([ln.text for ln in lines])
    if fmt is None:
        raise InstanceError(
            "neither a VRPLIB instance ('KEY : value' lines and *_SECTION blocks) nor a "
            "Solomon instance (VEHICLE and CUSTOMER blocks)",
            p,
            lines[0].number,
        )
    parsed = _parse_vrplib(lines, p) if fmt == "vrplib" else _parse_solomon(lines, p)
    if len(parsed.demand) < 2:
        key = "DIMENSION" if fmt == "vrplib" else "CUSTOMER"
        where = next((ln.number for ln in lines if ln.text.strip().upper().startswith(key)), None)
        raise InstanceError("no customers: the instance has only the depot", p, where, key)
    instance = Instance(
        name=parsed.name,
        coords=np.asarray(parsed.coords, dtype=np.float64).reshape(-1, 2),
        demand=np.asarray(parsed.demand, dtype=np.float64),
        ready=np.asarray(parsed.ready, dtype=np.float64),
        due=np.asarray(parsed.due, dtype=np.float64),
        service=np.asarray(parsed.service, dtype=np.float64),
        capacity=parsed.capacity,
        num_vehicles=parsed.num_vehicles,
        rounding=rounding,
        source=p,
    )
    problem = find_problem(instance, parsed.labels)
    if problem is not None:
        raise InstanceError(
            problem.message,
            p,
            parsed.lines[problem.category][problem.node],
            parsed.fields[problem.category],
        )
    logger.debug(
        "read %s (%s): %d customers, %d vehicles of capacity %g",
        p,
        fmt,
        instance.num_customers,
        instance.num_vehicles,
        instance.capacity,
    )
    return instance


def _plain(value: float) -> int | float:
    """An integral float as an int, so that files read ``40`` rather than ``40.0``."""
    value = float(value)
    return int(value) if value.is_integer() else value


def write_instance(path: str | Path, instance: Instance) -> None:
    """Write an instance as a VRPLIB CVRPTW file that :func:`read_instance` reads back.

    A single ``SERVICE_TIME`` line is written when every customer has the same service time,
    otherwise a ``SERVICE_TIME_SECTION``. The distance convention is not part of the format:
    read the file back with the same ``rounding``.

    Parameters
    ----------
    path
        Where to write (replaced whole, atomically).

    Raises
    ------
    OSError
        When the file cannot be written; a previous file is then left as it was.
    instance
        The instance; node 0 is written as node 1, the depot.
    """
    n1 = instance.num_nodes
    data: dict[str, object] = {
        "NAME": instance.name,
        "TYPE": "CVRPTW",
        "DIMENSION": n1,
        "VEHICLES": instance.num_vehicles,
        "CAPACITY": _plain(instance.capacity),
    }
    customer_service = instance.service[1:]
    uniform = instance.service[0] == 0 and bool(np.all(customer_service == customer_service[0]))
    if uniform:
        data["SERVICE_TIME"] = _plain(customer_service[0])
    data["EDGE_WEIGHT_TYPE"] = "EUC_2D"
    data["NODE_COORD_SECTION"] = [[_plain(x), _plain(y)] for x, y in instance.coords]
    data["DEMAND_SECTION"] = [_plain(q) for q in instance.demand]
    data["TIME_WINDOW_SECTION"] = [
        [_plain(a), _plain(b)] for a, b in zip(instance.ready, instance.due, strict=True)
    ]
    if not uniform:
        data["SERVICE_TIME_SECTION"] = [_plain(s) for s in instance.service]
    data["DEPOT_SECTION"] = [1, -1]
    # Through a temporary file beside ``path``: a failed write keeps the previous file.
    with atomic_path(path) as tmp:
        vrplib.write_instance(str(tmp), data)  # type: ignore[arg-type]
