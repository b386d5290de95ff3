"""The VRPLIB CVRPTW layout (as used for the Solomon and Gehring–Homberger sets).

::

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

Reading is three steps: :func:`_tokenize` splits the lines into header fields, section
rows and depots; :func:`_check_header` and :func:`_check_rows` check them against each
other; :func:`_assemble` lays the nodes out depot first, customers by increasing node id.
The :mod:`vrplib` package is used for writing only: it does not report line numbers.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import vrplib

from hqts.atomic import atomic_path
from hqts.errors import InstanceError
from hqts.instance import Instance
from hqts.io._common import HEADER_RE, Line, Parsed, to_float, to_int

logger = logging.getLogger(__name__)

#: Values of the VRPLIB ``TYPE`` field that describe a CVRPTW instance.
ACCEPTED_TYPES = ("CVRPTW", "VRPTW")

#: Data sections that are read, with the number of values per row.
SECTIONS = {
    "NODE_COORD_SECTION": 2,
    "DEMAND_SECTION": 1,
    "TIME_WINDOW_SECTION": 2,
    "SERVICE_TIME_SECTION": 1,
}
_REQUIRED_SECTIONS = ("NODE_COORD_SECTION", "DEMAND_SECTION", "TIME_WINDOW_SECTION")


@dataclass(frozen=True)
class _Row:
    node: int
    values: tuple[float, ...]
    line: int


@dataclass(frozen=True)
class _Spec:
    value: str
    line: int


@dataclass
class _Tokens:
    """What the lines say, before any cross-check."""

    specs: dict[str, _Spec] = field(default_factory=dict)
    sections: dict[str, list[_Row]] = field(default_factory=dict)
    section_line: dict[str, int] = field(default_factory=dict)
    depots: list[tuple[int, int]] = field(default_factory=list)
    #: section -> node -> line of its row, so that a duplicate is found in constant time.
    seen: dict[str, dict[int, int]] = field(default_factory=dict)


@dataclass(frozen=True)
class _Header:
    dim: int
    dim_line: int
    capacity: float


# --- tokenize ------------------------------------------------------------------------------


def _tokenize(lines: list[Line], path: Path) -> _Tokens:
    """Split the lines into header fields, section rows and depots (up to ``EOF``)."""
    tok = _Tokens()
    current: str | None = None
    depot_closed = False
    for ln in lines:
        m = HEADER_RE.match(ln.text)
        key = m.group(1).upper() if m else ""
        if m and (m.group(2) is not None or key.endswith("_SECTION") or key == "EOF"):
            if key == "EOF":
                break
            current = _keyword(tok, key, m.group(2), ln, path)
            depot_closed = False
            continue
        if current is None or (current == "DEPOT_SECTION" and depot_closed):
            raise InstanceError(
                f"unexpected line {ln.text[:40]!r} outside any section", path, ln.number
            )
        if current == "DEPOT_SECTION":
            depot_closed = _depot_row(tok, ln, path)
        elif current in SECTIONS:
            _data_row(tok, current, ln, path)
    return tok


def _keyword(tok: _Tokens, key: str, value: str | None, ln: Line, path: Path) -> str | None:
    """Record a ``KEY : value`` field or open a section; return the open section or None."""
    if key in tok.specs or key in tok.section_line:
        first = tok.specs[key].line if key in tok.specs else tok.section_line[key]
        raise InstanceError(f"appears twice (first on line {first})", path, ln.number, key)
    if key.endswith("_SECTION") and not value:
        tok.section_line[key] = ln.number
        tok.sections[key] = []
        if key not in SECTIONS and key != "DEPOT_SECTION":
            logger.debug("%s:%d: ignoring section %s", path, ln.number, key)
        return key
    tok.specs[key] = _Spec((value or "").strip(), ln.number)
    return None


def _depot_row(tok: _Tokens, ln: Line, path: Path) -> bool:
    """Read depot ids from a DEPOT_SECTION line; True once its ``-1`` has been read."""
    for t in ln.text.split():
        node = to_int(t, path, ln.number, "DEPOT_SECTION")
        if node == -1:
            return True
        tok.depots.append((node, ln.number))
    return False


def _data_row(tok: _Tokens, section: str, ln: Line, path: Path) -> None:
    tokens = ln.text.split()
    width = SECTIONS[section]
    if len(tokens) != width + 1:
        raise InstanceError(
            f"expected a node id and {width} value{'s' if width > 1 else ''}, "
            f"found {len(tokens) - 1} value{'s' if len(tokens) != 2 else ''} after the id",
            path,
            ln.number,
            section,
        )
    node = to_int(tokens[0], path, ln.number, section)
    values = tuple(to_float(t, path, ln.number, section) for t in tokens[1:])
    first_line = tok.seen.setdefault(section, {}).setdefault(node, ln.number)
    if first_line != ln.number:
        raise InstanceError(
            f"node {node} appears twice (first on line {first_line})", path, ln.number, section
        )
    tok.sections[section].append(_Row(node, values, ln.number))


# --- check ---------------------------------------------------------------------------------


def _check_header(tok: _Tokens, path: Path) -> _Header:
    """TYPE, EDGE_WEIGHT_TYPE, DIMENSION, CAPACITY, VEHICLES and the required sections."""
    specs = tok.specs
    if "TYPE" in specs and specs["TYPE"].value.upper() not in ACCEPTED_TYPES:
        raise InstanceError(
            f"unknown TYPE {specs['TYPE'].value!r}; expected {' or '.join(ACCEPTED_TYPES)}",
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
    dim = to_int(dim_spec.value, path, dim_spec.line, "DIMENSION")
    if dim < 2:
        raise InstanceError(
            f"is {dim}; need at least 2 (the depot and one customer)",
            path,
            dim_spec.line,
            "DIMENSION",
        )
    if "CAPACITY" not in specs:
        raise InstanceError("missing CAPACITY", path, None, "CAPACITY")
    cap_spec = specs["CAPACITY"]
    capacity = to_float(cap_spec.value, path, cap_spec.line, "CAPACITY")
    if capacity <= 0:
        raise InstanceError(
            f"must be positive, got {cap_spec.value}", path, cap_spec.line, "CAPACITY"
        )
    for name in (*_REQUIRED_SECTIONS, "DEPOT_SECTION"):
        if name not in tok.section_line:
            raise InstanceError(f"missing {name}", path, None, name)
    if "SERVICE_TIME" in specs and "SERVICE_TIME_SECTION" in tok.section_line:
        raise InstanceError(
            "both SERVICE_TIME and SERVICE_TIME_SECTION are given; keep one",
            path,
            tok.section_line["SERVICE_TIME_SECTION"],
            "SERVICE_TIME_SECTION",
        )
    return _Header(dim, dim_spec.line, capacity)


def _vehicles(specs: dict[str, _Spec], dim: int, path: Path) -> int:
    if "VEHICLES" not in specs:
        logger.warning("%s: no VEHICLES field; allowing one vehicle per customer (%d)", path,
                       dim - 1)  # fmt: skip
        return dim - 1
    spec = specs["VEHICLES"]
    vehicles = to_int(spec.value, path, spec.line, "VEHICLES")
    if vehicles < 1:
        raise InstanceError(f"must be at least 1, got {vehicles}", path, spec.line, "VEHICLES")
    return vehicles


def _check_rows(tok: _Tokens, head: _Header, path: Path) -> int:
    """Every data section has exactly the ids ``1..DIMENSION``; return the depot's id."""
    dim = head.dim
    data_sections = [s for s in SECTIONS if s in tok.section_line]
    # When every section agrees on a count that is not DIMENSION, DIMENSION is wrong.
    counts = {len(tok.sections[s]) for s in data_sections}
    if len(counts) == 1 and dim not in counts:
        (count,) = counts
        raise InstanceError(
            f"is {dim}, but every section has {count} rows", path, head.dim_line, "DIMENSION"
        )
    for s in data_sections:
        for row in tok.sections[s]:
            if not 1 <= row.node <= dim:
                raise InstanceError(
                    f"node {row.node} is outside 1..{dim} (DIMENSION on line {head.dim_line})",
                    path,
                    row.line,
                    s,
                )
    for s in data_sections:
        rows = tok.sections[s]
        if len(rows) < dim:
            present = {r.node for r in rows}
            missing = [k for k in range(1, dim + 1) if k not in present][:5]
            more = ", ..." if dim - len(rows) > len(missing) else ""
            raise InstanceError(
                f"has {len(rows)} rows, but DIMENSION is {dim} "
                f"(missing node {', '.join(map(str, missing))}{more})",
                path,
                tok.section_line[s],
                s,
            )
    return _depot(tok, dim, path)


def _depot(tok: _Tokens, dim: int, path: Path) -> int:
    line = tok.section_line["DEPOT_SECTION"]
    if not tok.depots:
        raise InstanceError("lists no depot", path, line, "DEPOT_SECTION")
    if len(tok.depots) > 1:
        raise InstanceError(
            f"lists {len(tok.depots)} depots; only one is supported",
            path,
            tok.depots[1][1],
            "DEPOT_SECTION",
        )
    depot, depot_line = tok.depots[0]
    if not 1 <= depot <= dim:
        raise InstanceError(f"depot {depot} is outside 1..{dim}", path, depot_line, "DEPOT_SECTION")
    return depot


def _service_time(tok: _Tokens, path: Path) -> float:
    """The value of a ``SERVICE_TIME`` line (0 when there is none)."""
    spec = tok.specs.get("SERVICE_TIME")
    return 0.0 if spec is None else to_float(spec.value, path, spec.line, "SERVICE_TIME")


# --- assemble ------------------------------------------------------------------------------


def _assemble(tok: _Tokens, head: _Header, depot: int, path: Path) -> Parsed:
    """Nodes depot first, then customers by node id, not by row: customer ``k`` of a
    ``.sol`` is the ``k``-th id after the depot."""
    dim = head.dim
    order = [depot] + [node for node in range(1, dim + 1) if node != depot]
    by_id = {s: {r.node: r for r in tok.sections[s]} for s in SECTIONS if s in tok.sections}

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
        "service": "SERVICE_TIME",
    }
    spec = tok.specs.get("SERVICE_TIME")
    value = _service_time(tok, path)
    vehicles = _vehicles(tok.specs, dim, path)
    if "SERVICE_TIME_SECTION" in by_id:
        service = column("SERVICE_TIME_SECTION", 0)
        lines_map["service"] = lines_of("SERVICE_TIME_SECTION")
        fields_map["service"] = "SERVICE_TIME_SECTION"
    elif spec is not None:
        service = [0.0] + [value] * (dim - 1)
        lines_map["service"] = [None] + [spec.line] * (dim - 1)
    else:
        service = [0.0] * dim
        lines_map["service"] = [None] * dim
    name = tok.specs.get("NAME")
    xs, ys = column("NODE_COORD_SECTION", 0), column("NODE_COORD_SECTION", 1)
    return Parsed(
        name=name.value if name is not None and name.value else path.stem,
        coords=list(zip(xs, ys, strict=True)),
        demand=column("DEMAND_SECTION", 0),
        ready=column("TIME_WINDOW_SECTION", 0),
        due=column("TIME_WINDOW_SECTION", 1),
        service=service,
        capacity=head.capacity,
        num_vehicles=vehicles,
        labels=[f"node {node}" for node in order],
        lines=lines_map,
        fields=fields_map,
    )


def parse_vrplib(lines: list[Line], path: Path) -> Parsed:
    """Parse the numbered lines of a VRPLIB CVRPTW file."""
    tok = _tokenize(lines, path)
    head = _check_header(tok, path)
    depot = _check_rows(tok, head, path)
    return _assemble(tok, head, depot, path)


# --- writing -------------------------------------------------------------------------------


def _plain(value: float) -> int | float:
    """An integral float as an int, so that files read ``40`` rather than ``40.0``."""
    value = float(value)
    return int(value) if value.is_integer() else value


def write_instance(path: str | Path, instance: Instance) -> None:
    """Write an instance as a VRPLIB CVRPTW file that :func:`hqts.io.read_instance` reads back.

    A single ``SERVICE_TIME`` line is written when every customer has the same service time,
    otherwise a ``SERVICE_TIME_SECTION``. The distance convention is not part of the format:
    read the file back with the same ``rounding``.

    Parameters
    ----------
    path
        Where to write (replaced whole, atomically).
    instance
        The instance; node 0 is written as node 1, the depot.

    Raises
    ------
    OSError
        When the file cannot be written; a previous file is then left as it was.
    """
    data: dict[str, object] = {
        "NAME": instance.name,
        "TYPE": "CVRPTW",
        "DIMENSION": instance.num_nodes,
        "VEHICLES": instance.num_vehicles,
        "CAPACITY": _plain(instance.capacity),
    }
    customer_service = instance.service[1:]
    uniform = instance.service[0] == 0 and bool(np.all(customer_service == customer_service[0]))
    if uniform:
        data["SERVICE_TIME"] = _plain(customer_service[0])
    if instance.coords is None:
        raise ValueError(f"{instance.name}: no coordinates to write as EUC_2D")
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
