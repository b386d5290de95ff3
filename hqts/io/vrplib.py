"""The VRPLIB CVRPTW and CVRP layouts, with coordinates or an explicit matrix.

The Solomon and Gehring–Homberger sets look like this::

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

Also read, as the :mod:`vrplib` package and PyVRP read them:

* ``EDGE_WEIGHT_TYPE : EXPLICIT`` with an ``EDGE_WEIGHT_FORMAT`` of :data:`EDGE_WEIGHT_FORMATS`
  and an ``EDGE_WEIGHT_SECTION``: the numbers are one stream, however they are wrapped across
  lines (TSPLIB95); row ``i`` is the travel *from* node ``i``. The matrix is both distance and
  travel time, as VRPLIB defines it, taken as given (no rounding). ``NODE_COORD_SECTION`` is
  then optional and used only for plots. The triangular formats describe symmetric matrices.
* ``TYPE : CVRP`` without a ``TIME_WINDOW_SECTION``: no windows, see :func:`no_window_horizon`.
* No ``TYPE`` line, when the sections make a CVRPTW (a ``TIME_WINDOW_SECTION`` is present).

Reading is three steps: :func:`_tokenize` splits the lines into header fields, section
rows and depots; :func:`_check_header` and :func:`_check_rows` check them against each
other; :func:`_assemble` lays the nodes out depot first, customers by increasing node id.
The :mod:`vrplib` package is used for writing only: it does not report line numbers.
"""

from __future__ import annotations

import itertools
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import vrplib
from numpy.typing import NDArray

from hqts.base.atomic import atomic_path
from hqts.base.errors import InstanceError
from hqts.io._common import HEADER_RE, Line, Parsed, to_float, to_int
from hqts.model.instance import Instance, distance_matrix

logger = logging.getLogger(__name__)

#: Values of the VRPLIB ``TYPE`` field that describe a CVRPTW instance.
ACCEPTED_TYPES = ("CVRPTW", "VRPTW", "CVRP")

#: ``TYPE`` values of PyVRP's dialect for real fleets (:mod:`hqts.io.vrplib_fleet`).
FLEET_TYPES = ("MDVRPTW", "HFVRP", "SDVRPTW")

#: ``TYPE`` values of PyVRP's dialect for optional visits (:mod:`hqts.io.vrplib_visits`):
#: prize-collecting clients and mutually exclusive groups.
VISIT_TYPES = ("PCVRPTW", "GVRP")

#: ``TYPE`` values without windows, whose distances round to the nearest integer (CVRPLIB's
#: X set; the GVRP files of PyVRP's collection, ``round`` in ``gvrp/SOURCE-README.md``).
ROUND_TYPES = ("CVRP", "GVRP")

#: ``EDGE_WEIGHT_TYPE`` values that are read.
EDGE_WEIGHT_TYPES = ("EUC_2D", "EXPLICIT")

#: ``EDGE_WEIGHT_FORMAT`` values of an ``EXPLICIT`` matrix, as TSPLIB95 defines them.
EDGE_WEIGHT_FORMATS = ("FULL_MATRIX", "LOWER_ROW", "UPPER_ROW", "LOWER_DIAG_ROW", "UPPER_DIAG_ROW")
_FORMATS = ", ".join(EDGE_WEIGHT_FORMATS)

#: Data sections that are read, with the number of values per row. DEMAND_SECTION may have
#: more than one value (one per load dimension): such a file is a fleet instance.
SECTIONS = {
    "NODE_COORD_SECTION": 2,
    "DEMAND_SECTION": 1,
    "TIME_WINDOW_SECTION": 2,
    "SERVICE_TIME_SECTION": 1,
}
_WEIGHTS = "EDGE_WEIGHT_SECTION"

#: Specifications read for today's CVRPTW (one depot, identical vehicles).
SPECS = ("NAME", "TYPE", "DIMENSION", "CAPACITY", "VEHICLES", "SERVICE_TIME", "EDGE_WEIGHT_TYPE",
         "EDGE_WEIGHT_FORMAT")  # fmt: skip

#: Specifications and sections of PyVRP's dialect for real fleets, read by
#: :mod:`hqts.io.vrplib_fleet` (``hqts check`` judges them; ``hqts solve`` refuses them).
FLEET_SPECS = ("VEHICLES_MAX_DURATION", "VEHICLES_MAX_DISTANCE", "VEHICLES_FIXED_COST",
               "VEHICLES_UNIT_DISTANCE_COST")  # fmt: skip
FLEET_SECTIONS = ("CAPACITY_SECTION", "VEHICLES_DEPOT_SECTION", "VEHICLES_FIXED_COST_SECTION",
                  "VEHICLES_UNIT_DISTANCE_COST_SECTION", "VEHICLES_MAX_DURATION_SECTION",
                  "VEHICLES_MAX_DISTANCE_SECTION", "VEHICLES_ALLOWED_CLIENTS_SECTION")  # fmt: skip

#: Sections of PyVRP's dialect for optional visits, read by :mod:`hqts.io.vrplib_visits`
#: (``hqts check`` judges them; ``hqts solve`` refuses them until the search handles them).
VISIT_SECTIONS = ("PRIZE_SECTION", "MUTUALLY_EXCLUSIVE_GROUP_SECTION")

#: Fields that change nothing about the problem: read and ignored. ``NODE_COORD_TYPE`` only
#: as ``TWOD_COORDS`` or ``NO_COORDS`` (3-D coordinates would change the distances).
HARMLESS_SPECS = ("COMMENT", "NODE_COORD_TYPE", "DISPLAY_DATA_TYPE")
HARMLESS_SECTIONS = ("DISPLAY_DATA_SECTION",)

#: Every field the reader accepts; any other specification or section is refused by name
#: (issue 30 item 7): ignoring it would answer another problem than the file's.
HONOURED_FIELDS = (*SPECS, *SECTIONS, "DEPOT_SECTION", _WEIGHTS, *FLEET_SPECS, *FLEET_SECTIONS,
                   *VISIT_SECTIONS, *HARMLESS_SPECS, *HARMLESS_SECTIONS)  # fmt: skip

#: Why a known field of another dialect is refused (the generic reason otherwise).
_REFUSED = {
    "DISTANCE": "CVRPLIB's route-length limit is not supported (its length counts service "
    "times); VEHICLES_MAX_DISTANCE limits a route's travel distance",
    "RELEASE_TIME_SECTION": "release times are not supported yet",
    "BACKHAUL_SECTION": "backhauls (VRPB) are not supported yet",
    "LINEHAUL_SECTION": "backhauls (VRPB) are not supported yet",
    "PICKUP_SECTION": "pickups are not supported yet",
    "PICKUP_AND_DELIVERY_SECTION": "pickup and delivery is not supported yet",
    "VEHICLES_RELOAD_DEPOT_SECTION": "reloading at depots is not supported yet",
    "VEHICLES_MAX_RELOADS": "reloading at depots is not supported yet",
}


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
    #: The lines of the fleet and visit sections (:data:`FLEET_SECTIONS`,
    #: :data:`VISIT_SECTIONS`), read by vrplib_fleet and vrplib_visits.
    raw: dict[str, list[Line]] = field(default_factory=dict)
    section_line: dict[str, int] = field(default_factory=dict)
    depots: list[tuple[int, int]] = field(default_factory=list)
    #: section -> node -> line of its row, so that a duplicate is found in constant time.
    seen: dict[str, dict[int, int]] = field(default_factory=dict)
    #: The numbers of the EDGE_WEIGHT_SECTION, line by line: ``(line, values)``.
    weights: list[tuple[int, list[float]]] = field(default_factory=list)


@dataclass(frozen=True)
class _Header:
    dim: int
    dim_line: int
    capacity: float
    #: The EDGE_WEIGHT_FORMAT of an EXPLICIT matrix, None for coordinates.
    weight_format: str | None = None
    #: TYPE : CVRP: no windows in the file.
    windowless: bool = False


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
        elif current == _WEIGHTS:
            tok.weights.append((ln.number, _weight_row(ln, path)))
        elif current in SECTIONS:
            _data_row(tok, current, ln, path)
        elif current in FLEET_SECTIONS or current in VISIT_SECTIONS:
            tok.raw[current].append(ln)
    return tok


def _refuse(key: str, value: str | None, ln: Line, path: Path) -> None:
    """Refuse a field the reader does not honour, by name (never drop it silently)."""
    if key in HONOURED_FIELDS:
        if key == "NODE_COORD_TYPE" and (value or "").strip().upper() not in (
            "TWOD_COORDS", "NO_COORDS",
        ):  # fmt: skip
            raise InstanceError(f"{(value or '').strip()!r} is not supported; only TWOD_COORDS",
                                path, ln.number, key)  # fmt: skip
        return
    reason = _REFUSED.get(key, "is not a field hqts reads; it is refused rather than ignored, "
                          "since ignoring it would answer another problem")  # fmt: skip
    raise InstanceError(reason, path, ln.number, key)


def _keyword(tok: _Tokens, key: str, value: str | None, ln: Line, path: Path) -> str | None:
    """Record a ``KEY : value`` field or open a section; return the open section or None."""
    if key in tok.specs or key in tok.section_line:
        first = tok.specs[key].line if key in tok.specs else tok.section_line[key]
        raise InstanceError(f"appears twice (first on line {first})", path, ln.number, key)
    _refuse(key, value, ln, path)
    if key.endswith("_SECTION") and not value:
        tok.section_line[key] = ln.number
        tok.sections[key] = []
        if key in FLEET_SECTIONS or key in VISIT_SECTIONS:
            tok.raw[key] = []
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


def _weight_row(ln: Line, path: Path) -> list[float]:
    """The numbers of one EDGE_WEIGHT_SECTION line; each must be finite and not negative."""
    values = [to_float(t, path, ln.number, _WEIGHTS) for t in ln.text.split()]
    for k, v in enumerate(values):
        if v < 0:
            raise InstanceError(
                f"number {k + 1} of the line is {v:g}; travel costs must be >= 0",
                path,
                ln.number,
                _WEIGHTS,
            )
    return values


def _data_row(tok: _Tokens, section: str, ln: Line, path: Path) -> None:
    tokens = ln.text.split()
    width = SECTIONS[section]
    # DEMAND_SECTION: one value per load dimension (more than one makes a fleet instance).
    if len(tokens) != width + 1 and not (section == "DEMAND_SECTION" and len(tokens) > 2):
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
    """TYPE, the edge weights, DIMENSION, CAPACITY and the sections the TYPE requires."""
    specs = tok.specs
    kind = _problem_type(tok, path)
    weight_format = _weight_format(tok, path)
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
    windowless = kind in ROUND_TYPES and "TIME_WINDOW_SECTION" not in tok.section_line
    required = ["DEMAND_SECTION", "DEPOT_SECTION"]
    if weight_format is None:
        required.insert(0, "NODE_COORD_SECTION")
    if not windowless:
        required.insert(-1, "TIME_WINDOW_SECTION")
    for name in required:
        if name not in tok.section_line:
            hint = (
                " (a problem without windows says TYPE : CVRP)"
                if name == "TIME_WINDOW_SECTION" and kind is None
                else ""
            )
            raise InstanceError(f"missing {name}{hint}", path, None, name)
    if "SERVICE_TIME" in specs and "SERVICE_TIME_SECTION" in tok.section_line:
        raise InstanceError(
            "both SERVICE_TIME and SERVICE_TIME_SECTION are given; keep one",
            path,
            tok.section_line["SERVICE_TIME_SECTION"],
            "SERVICE_TIME_SECTION",
        )
    return _Header(dim, dim_spec.line, capacity, weight_format, windowless)


def _problem_type(tok: _Tokens, path: Path) -> str | None:
    """The upper-cased TYPE, or None when the file has no TYPE line (PyVRP reads such files)."""
    spec = tok.specs.get("TYPE")
    if spec is None:
        return None
    known = ACCEPTED_TYPES + FLEET_TYPES + VISIT_TYPES
    if spec.value.upper() not in known:
        raise InstanceError(
            f"unknown TYPE {spec.value!r}; expected {', '.join(known)}",
            path,
            spec.line,
            "TYPE",
        )
    return spec.value.upper()


def _weight_format(tok: _Tokens, path: Path) -> str | None:
    """The EDGE_WEIGHT_FORMAT of an EXPLICIT matrix; None when distances come from coordinates.

    A missing EDGE_WEIGHT_TYPE means EUC_2D (the Solomon files all say it, but older
    generators left it out), unless the file has an EDGE_WEIGHT_SECTION.
    """
    specs = tok.specs
    spec = specs.get("EDGE_WEIGHT_TYPE")
    kind = spec.value.upper() if spec is not None else None
    if kind is None:
        kind = "EXPLICIT" if _WEIGHTS in tok.section_line else "EUC_2D"
    if kind not in EDGE_WEIGHT_TYPES:
        assert spec is not None  # a missing type was replaced by one of EDGE_WEIGHT_TYPES
        raise InstanceError(
            f"unsupported EDGE_WEIGHT_TYPE {spec.value!r}; only {' or '.join(EDGE_WEIGHT_TYPES)}",
            path,
            spec.line,
            "EDGE_WEIGHT_TYPE",
        )
    if kind == "EUC_2D":
        if _WEIGHTS in tok.section_line:
            raise InstanceError(
                "an EDGE_WEIGHT_SECTION needs EDGE_WEIGHT_TYPE : EXPLICIT",
                path,
                tok.section_line[_WEIGHTS],
                _WEIGHTS,
            )
        return None
    where = spec.line if spec is not None else tok.section_line[_WEIGHTS]
    fmt = specs.get("EDGE_WEIGHT_FORMAT")
    if fmt is None:
        raise InstanceError(
            f"an EXPLICIT matrix needs an EDGE_WEIGHT_FORMAT line ({_FORMATS})",
            path,
            where,
            "EDGE_WEIGHT_FORMAT",
        )
    if fmt.value.upper() not in EDGE_WEIGHT_FORMATS:
        raise InstanceError(
            f"unsupported EDGE_WEIGHT_FORMAT {fmt.value!r}; one of {_FORMATS}",
            path,
            fmt.line,
            "EDGE_WEIGHT_FORMAT",
        )
    if _WEIGHTS not in tok.section_line:
        raise InstanceError(f"missing {_WEIGHTS} (EDGE_WEIGHT_TYPE is EXPLICIT)", path, where,
                            _WEIGHTS)  # fmt: skip
    return fmt.value.upper()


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
    check_sections(tok, head.dim, head.dim_line, path)
    return _depot(tok, head.dim, path)


def check_sections(tok: _Tokens, dim: int, dim_line: int, path: Path) -> None:
    """Every node data section (:data:`SECTIONS`) has exactly the ids ``1..dim``."""
    data_sections = [s for s in SECTIONS if s in tok.section_line]
    # When every section agrees on a count that is not DIMENSION, DIMENSION is wrong.
    counts = {len(tok.sections[s]) for s in data_sections}
    if len(counts) == 1 and dim not in counts:
        (count,) = counts
        raise InstanceError(
            f"is {dim}, but every section has {count} rows", path, dim_line, "DIMENSION"
        )
    for s in data_sections:
        for row in tok.sections[s]:
            if not 1 <= row.node <= dim:
                raise InstanceError(
                    f"node {row.node} is outside 1..{dim} (DIMENSION on line {dim_line})",
                    path,
                    row.line,
                    s,
                )
    for s in data_sections:
        rows = tok.sections[s]
        if len(rows) < dim:
            present = {r.node for r in rows}
            # The first five only: DIMENSION may be 10^12 in a file of ten lines.
            missing = list(itertools.islice((k for k in range(1, dim + 1) if k not in present), 5))
            more = ", ..." if dim - len(rows) > len(missing) else ""
            raise InstanceError(
                f"has {len(rows)} rows, but DIMENSION is {dim} "
                f"(missing node {', '.join(map(str, missing))}{more})",
                path,
                tok.section_line[s],
                s,
            )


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


# --- the explicit matrix -------------------------------------------------------------------


def _weight_count(fmt: str, dim: int) -> int:
    """How many numbers an EDGE_WEIGHT_SECTION of ``fmt`` holds for ``dim`` nodes."""
    if fmt == "FULL_MATRIX":
        return dim * dim
    if fmt in ("LOWER_ROW", "UPPER_ROW"):
        return dim * (dim - 1) // 2
    return dim * (dim + 1) // 2  # LOWER_DIAG_ROW, UPPER_DIAG_ROW


def _line_of(tok: _Tokens, k: int) -> int:
    """The line holding the ``k``-th number (0-based) of the EDGE_WEIGHT_SECTION."""
    seen = 0
    for line, values in tok.weights:
        seen += len(values)
        if k < seen:
            return line
    return tok.weights[-1][0] if tok.weights else 0


def _check_weight_count(tok: _Tokens, head: _Header, path: Path) -> None:
    """Too few or too many numbers: say where, and for a full matrix which row is off."""
    fmt, dim = head.weight_format or "", head.dim
    found = sum(len(v) for _, v in tok.weights)
    need = _weight_count(fmt, dim)
    if found == need:
        return
    what = f"{fmt} of DIMENSION {dim} (line {head.dim_line}) needs {need} numbers"
    if fmt == "FULL_MATRIX" and tok.weights and len(tok.weights[0][1]) == dim:
        # One row per line, as every writer does: name the first row that is not ``dim`` long.
        for row, (line, values) in enumerate(tok.weights, start=1):
            if len(values) != dim:
                raise InstanceError(
                    f"row {row} has {len(values)} numbers, not {dim}: the matrix is not "
                    f"{dim} x {dim}",
                    path,
                    line,
                    _WEIGHTS,
                )
        raise InstanceError(
            f"has {len(tok.weights)} rows of {dim}: the matrix is not {dim} x {dim}",
            path,
            tok.weights[dim][0] if len(tok.weights) > dim else tok.section_line[_WEIGHTS],
            _WEIGHTS,
        )
    if found < need:
        raise InstanceError(f"has {found} numbers; {what}", path, tok.section_line[_WEIGHTS],
                            _WEIGHTS)  # fmt: skip
    raise InstanceError(
        f"has {found} numbers; {what} (the first extra number is on this line)",
        path,
        _line_of(tok, need),
        _WEIGHTS,
    )


def _edge_weights(tok: _Tokens, head: _Header, path: Path) -> NDArray[np.float64]:
    """The ``dim x dim`` matrix of the EDGE_WEIGHT_SECTION, rows and columns by node id.

    The numbers are one stream whatever the line breaks (TSPLIB95); negative and non-finite
    numbers were refused line by line, a wrong count or a non-zero diagonal is refused here.
    """
    _check_weight_count(tok, head, path)
    fmt, dim = head.weight_format, head.dim
    flat = np.fromiter((v for _, values in tok.weights for v in values), dtype=np.float64)
    m = np.zeros((dim, dim))
    if fmt == "FULL_MATRIX":
        m[:] = flat.reshape(dim, dim)
        diag_pos = np.arange(dim) * (dim + 1)
    elif fmt == "LOWER_ROW":
        m[np.tril_indices(dim, k=-1)] = flat
        m += m.T
        diag_pos = None
    elif fmt == "UPPER_ROW":
        m[np.triu_indices(dim, k=1)] = flat
        m += m.T
        diag_pos = None
    elif fmt == "LOWER_DIAG_ROW":
        m[np.tril_indices(dim)] = flat
        diag_pos = np.arange(dim) * (np.arange(dim) + 3) // 2  # row i ends on its diagonal
        m = np.tril(m, -1) + np.tril(m, -1).T + np.diag(np.diag(m))
    else:  # UPPER_DIAG_ROW
        m[np.triu_indices(dim)] = flat
        rows = np.arange(dim)
        diag_pos = rows * dim - rows * (rows - 1) // 2  # row i starts on its diagonal
        m = np.triu(m, 1) + np.triu(m, 1).T + np.diag(np.diag(m))
    bad = np.flatnonzero(np.diag(m) != 0)
    if bad.size:
        i = int(bad[0])
        assert diag_pos is not None  # formats without a diagonal leave it 0
        raise InstanceError(
            f"the travel cost from node {i + 1} to itself is {m[i, i]:g}; the diagonal must be 0",
            path,
            _line_of(tok, int(diag_pos[i])),
            _WEIGHTS,
        )
    return m


def no_window_horizon(duration: NDArray[np.float64], service: NDArray[np.float64]) -> float:
    """The depot's due date given to an instance without windows (VRPLIB ``TYPE : CVRP``).

    Every node gets the window ``[0, H]`` with ``H = ceil(sum(service) + N * max(duration)) +
    1`` for ``N`` nodes: a route travels at most ``N`` arcs and serves each customer at most
    once, and nobody waits, so no route, however bad, can end after ``H``. The horizon is finite
    (the search and the checker compare times with it) and never binds.
    """
    return float(math.ceil(float(service.sum()) + len(service) * float(duration.max()))) + 1.0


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

    has = set(by_id)
    lines_map: dict[str, list[int | None]] = {
        "coord": lines_of("NODE_COORD_SECTION") if "NODE_COORD_SECTION" in has else [None] * dim,
        "demand": lines_of("DEMAND_SECTION"),
        "window": lines_of("TIME_WINDOW_SECTION") if not head.windowless else [None] * dim,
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
    coords = None
    if "NODE_COORD_SECTION" in has:
        coords = list(zip(column("NODE_COORD_SECTION", 0), column("NODE_COORD_SECTION", 1),
                          strict=True))  # fmt: skip
    distance = None
    if head.weight_format is not None:
        idx = np.asarray(order) - 1
        distance = _edge_weights(tok, head, path)[np.ix_(idx, idx)]
    windowless = head.windowless
    return Parsed(
        name=name.value if name is not None and name.value else path.stem,
        coords=coords,
        demand=column("DEMAND_SECTION", 0),
        # Placeholders without windows: read_instance sets the horizon (no_window_horizon).
        ready=[0.0] * dim if windowless else column("TIME_WINDOW_SECTION", 0),
        due=[0.0] * dim if windowless else column("TIME_WINDOW_SECTION", 1),
        service=service,
        capacity=head.capacity,
        num_vehicles=vehicles,
        labels=[f"node {node}" for node in order],
        lines=lines_map,
        fields=fields_map,
        distance=distance,
        windowless=windowless,
        # CVRPLIB's CVRP sets (X and others) round to the nearest integer; the VRPTW sets
        # (Solomon, Gehring-Homberger) use DIMACS's truncation to one decimal.
        convention="round" if _problem_type(tok, path) in ROUND_TYPES else "dimacs",
    )


def tokenize(lines: list[Line], path: Path) -> _Tokens:
    """The fields, rows and depots of a VRPLIB file; a field not honoured is refused here."""
    return _tokenize(lines, path)


def fleet_field(tok: _Tokens) -> tuple[str, int | None] | None:
    """The first field that makes the file a real fleet (:mod:`hqts.io.vrplib_fleet` reads it),
    with its line: a fleet ``TYPE``, a fleet field, several depots, or more than one load
    dimension; ``None`` for today's CVRPTW."""
    spec = tok.specs.get("TYPE")
    if spec is not None and spec.value.upper() in FLEET_TYPES:
        return "TYPE", spec.line
    for k in FLEET_SPECS:
        if k in tok.specs:
            return k, tok.specs[k].line
    for k in FLEET_SECTIONS:
        if k in tok.section_line:
            return k, tok.section_line[k]
    if len(tok.depots) > 1:
        return "DEPOT_SECTION", tok.depots[1][1]
    for r in tok.sections.get("DEMAND_SECTION", ()):
        if len(r.values) > 1:
            return "DEMAND_SECTION", r.line
    return None


def visits_field(tok: _Tokens) -> tuple[str, int | None] | None:
    """The first field that makes the file one with optional visits (a visit ``TYPE`` or
    section, :mod:`hqts.io.vrplib_visits`), with its line; ``None`` when every client is
    required."""
    spec = tok.specs.get("TYPE")
    for k in VISIT_SECTIONS:
        if k in tok.section_line:
            return k, tok.section_line[k]
    if spec is not None and spec.value.upper() in VISIT_TYPES:
        return "TYPE", spec.line
    return None


def is_fleet(tok: _Tokens) -> bool:
    """Whether :func:`fleet_field` finds a fleet field."""
    return fleet_field(tok) is not None


def parse_vrplib(lines: list[Line], path: Path) -> Parsed:
    """Parse the numbered lines of a VRPLIB CVRPTW file (one depot, identical vehicles)."""
    return parse_tokens(_tokenize(lines, path), path)


def parse_tokens(tok: _Tokens, path: Path) -> Parsed:
    """The CVRPTW of a tokenized file that :func:`is_fleet` says is not a fleet."""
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
    otherwise a ``SERVICE_TIME_SECTION``. Distances computed from coordinates are written as
    ``EUC_2D`` coordinates; the convention is not part of the format, so read the file back
    with the same ``rounding``. Any other distance matrix (an instance without coordinates,
    or with a matrix of its own) is written as ``EDGE_WEIGHT_TYPE : EXPLICIT``,
    ``EDGE_WEIGHT_FORMAT : FULL_MATRIX``, every number as Python prints it (no digit lost),
    with the coordinates beside it when there are any.

    Parameters
    ----------
    path
        Where to write (replaced whole, atomically).
    instance
        The instance; node 0 is written as node 1, the depot.

    Raises
    ------
    ValueError
        When travel time differs from distance: VRPLIB has one matrix, which is both
        (write the problem as VROOM JSON, :func:`hqts.io.vroom.write_vroom`, instead).
    OSError
        When the file cannot be written; a previous file is then left as it was.
    """
    if instance.fleet is not None:
        # hqts.io.write_instance writes fleets (hqts.io.vrplib_fleet builds on this module).
        raise ValueError(f"{instance.name}: a fleet instance is written by hqts.io.write_instance")
    if not instance.timed_by_distance and not np.array_equal(instance.duration, instance.distance):
        raise ValueError(
            f"{instance.name}: travel time differs from distance, and a VRPLIB file holds one "
            "matrix; write it as VROOM JSON instead"
        )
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
    data.update(_edge_data(instance))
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


def _edge_data(instance: Instance) -> dict[str, object]:
    """``EDGE_WEIGHT_*`` fields, the matrix and the coordinates, in the order VRPLIB wants.

    The coordinates stand for the distances only when they give back exactly the instance's
    matrix under its rounding; otherwise the matrix is written out.
    """
    coords = instance.coords
    out: dict[str, object] = {}
    derived = coords is not None and np.array_equal(
        instance.distance, distance_matrix(coords, instance.rounding)
    )
    if derived:
        out["EDGE_WEIGHT_TYPE"] = "EUC_2D"
    else:
        out["EDGE_WEIGHT_TYPE"] = "EXPLICIT"
        out["EDGE_WEIGHT_FORMAT"] = "FULL_MATRIX"
    if coords is not None:
        out["NODE_COORD_SECTION"] = [[_plain(x), _plain(y)] for x, y in coords]
    if not derived:
        out["EDGE_WEIGHT_SECTION"] = [[_plain(v) for v in row] for row in instance.distance]
    return out
