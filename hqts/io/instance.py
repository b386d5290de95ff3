"""Reading an instance whatever its layout: VRPLIB or Solomon's text, told by content.

The depot always becomes node 0 of the :class:`~hqts.instance.Instance` and the customers
follow **by increasing node id, whatever the order of the rows**, which is the numbering of
the VRPLIB ``.sol`` files: with the depot as VRPLIB node 1, customer ``c`` is node ``c + 1``;
in Solomon's layout customer ``c`` is ``CUST NO. c``. Every problem ends in
:class:`~hqts.errors.InstanceError` carrying the path, the 1-based line and the field.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import numpy as np

from hqts.errors import InstanceError
from hqts.instance import ROUNDINGS, Instance, Rounding
from hqts.io._common import HEADER_RE, read_lines
from hqts.io.solomon import parse_solomon
from hqts.io.vrplib import parse_vrplib
from hqts.validation import find_problem

logger = logging.getLogger(__name__)

InstanceFormat = Literal["vrplib", "solomon"]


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
        m = HEADER_RE.match(text)
        if m and (m.group(2) is not None or up.endswith("_SECTION")):
            return "vrplib"
        if up == "VEHICLE" or up == "CUSTOMER" or up.startswith("CUST NO"):
            return "solomon"
    return None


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
    lines = read_lines(p)
    fmt = detect_format([ln.text for ln in lines])
    if fmt is None:
        raise InstanceError(
            "neither a VRPLIB instance ('KEY : value' lines and *_SECTION blocks) nor a "
            "Solomon instance (VEHICLE and CUSTOMER blocks)",
            p,
            lines[0].number,
        )
    parsed = parse_vrplib(lines, p) if fmt == "vrplib" else parse_solomon(lines, p)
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
