"""Reading an instance whatever its layout: VRPLIB, Solomon's text or VROOM JSON, told by content.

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
from numpy.typing import NDArray

from hqts.errors import InstanceError
from hqts.instance import ROUNDINGS, Instance, Rounding, distance_matrix
from hqts.io._common import HEADER_RE, Parsed, read_lines
from hqts.io.solomon import parse_solomon
from hqts.io.vrplib import no_window_horizon, parse_vrplib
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


#: ``rounding`` of :func:`read_instance`: a convention, or ``"auto"`` (the file's own).
ReadRounding = Literal["auto", "dimacs", "exact", "round"]
READ_ROUNDINGS: tuple[ReadRounding, ...] = ("auto", *ROUNDINGS)


def read_instance(path: str | Path, rounding: ReadRounding = "auto") -> Instance:
    """Read and validate a CVRPTW instance: VRPLIB, Solomon's layout or a VROOM JSON problem.

    Parameters
    ----------
    path
        The instance file; its layout is recognised from its content.
    rounding
        Distance convention for distances computed from coordinates, see
        :func:`hqts.instance.distance_matrix`. ``"auto"`` (the default) takes the convention
        of the file's benchmark set: ``"dimacs"`` for a CVRPTW (Solomon, Gehring-Homberger),
        ``"round"`` for a VRPLIB ``TYPE : CVRP`` (CVRPLIB's X set). The feasibility checks
        (a customer must be servable on a route of its own) use it too. An explicit matrix
        (VRPLIB ``EXPLICIT``, VROOM JSON) is taken as given, whatever ``rounding`` says; see
        :func:`matrix_convention` for how its totals are shown.

    Returns
    -------
    Instance
        The depot is node 0, the customers follow by increasing node id (not row order).

    Raises
    ------
    InstanceError
        For a missing, unreadable, empty or binary file, an unknown layout, a missing field or
        section, a malformed or duplicate row, a matrix of the wrong size, with a negative or
        non-finite entry or a non-zero diagonal, windows outside the depot's horizon, or data
        that make the problem impossible (``ready > due``, negative demand, demand above
        capacity, a customer that cannot be served even alone). The error gives the file, the
        1-based line (for JSON, the JSON path as the field) whenever they exist.
    """
    if rounding not in READ_ROUNDINGS:
        raise ValueError(f"unknown rounding {rounding!r}; choose from {READ_ROUNDINGS}")
    p = Path(path)
    lines = read_lines(p)
    if lines[0].text.startswith(("{", "[")):
        from hqts.io.vroom import read_vroom

        return read_vroom(p).instance
    fmt = detect_format([ln.text for ln in lines])
    if fmt is None:
        raise InstanceError(
            "neither a VRPLIB instance ('KEY : value' lines and *_SECTION blocks), a "
            "Solomon instance (VEHICLE and CUSTOMER blocks) nor a VROOM JSON problem",
            p,
            lines[0].number,
        )
    parsed = parse_vrplib(lines, p) if fmt == "vrplib" else parse_solomon(lines, p)
    if len(parsed.demand) < 2:
        key = "DIMENSION" if fmt == "vrplib" else "CUSTOMER"
        where = next((ln.number for ln in lines if ln.text.strip().upper().startswith(key)), None)
        raise InstanceError("no customers: the instance has only the depot", p, where, key)
    instance = _build(parsed, parsed.convention if rounding == "auto" else rounding, p)
    _check_horizon(instance, parsed, p)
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


def matrix_convention(matrix: NDArray[np.float64]) -> Rounding:
    """How the totals of an explicit matrix are summed and shown: ``"dimacs"`` or ``"exact"``.

    The matrix itself is never rounded; the label only decides how totals are summed and
    shown (:func:`hqts.evaluation.exact_sum`, :func:`hqts.evaluation.round_cost`), since the
    search never reads it. A matrix whose entries are all whole tenths (DIMACS distances
    written out, or integers) has totals that are whole tenths, so it is labelled
    ``"dimacs"``: its totals are snapped to the tenth and shown with one decimal, exactly as
    for the coordinate file it may come from (R101 as a matrix then reports 1637.7 and a gap
    of 0.00 % to its best-known 1637.7, as the EUC_2D file does). Any other matrix is
    ``"exact"``: totals by ``math.fsum``, shown to 4 decimals.
    """
    tenths = matrix * 10.0
    return "dimacs" if bool(np.all(np.abs(tenths - np.rint(tenths)) <= 1e-6)) else "exact"


def _build(parsed: Parsed, rounding: Rounding, path: Path) -> Instance:
    """The Instance of a parsed file; distances from the matrix or from the coordinates."""
    coords = None if parsed.coords is None else np.asarray(parsed.coords, dtype=np.float64)
    distance = parsed.distance
    if distance is not None:
        rounding = matrix_convention(distance)
    elif coords is not None:
        distance = distance_matrix(coords, rounding)
    assert distance is not None  # a parser gives coordinates or a matrix
    distance.setflags(write=False)  # ours alone: the Instance takes it without a copy
    service = np.asarray(parsed.service, dtype=np.float64)
    ready = np.asarray(parsed.ready, dtype=np.float64)
    due = np.asarray(parsed.due, dtype=np.float64)
    if parsed.windowless:
        due = np.full_like(due, no_window_horizon(distance, service))
    return Instance(
        name=parsed.name,
        coords=coords,
        demand=np.asarray(parsed.demand, dtype=np.float64),
        ready=ready,
        due=due,
        service=service,
        capacity=parsed.capacity,
        num_vehicles=_fleet(parsed, path),
        rounding=rounding,
        distance=distance,
        source=path,
    )


def _fleet(parsed: Parsed, path: Path) -> int:
    """The file's fleet, capped at one vehicle per customer.

    No solution uses more routes than there are customers, and a count such as
    ``VEHICLES : 999999999999`` in a ten-line file must not size anything: every per-vehicle
    table (the vehicle ids of a VROOM answer, the CQM's ``x_{i}_{j}_{k}``) is built for at most
    ``n`` vehicles.
    """
    customers = len(parsed.demand) - 1
    if parsed.num_vehicles > customers:
        logger.info(
            "%s: %d vehicles for %d customers: the fleet is capped at %d (one route per "
            "customer at most)",
            path,
            parsed.num_vehicles,
            customers,
            customers,
        )
        return customers
    return parsed.num_vehicles


def _check_horizon(instance: Instance, parsed: Parsed, path: Path) -> None:
    """Every window lies within the depot's ``[ready, due]``, the planning horizon.

    A window that opens before the depot does or closes after the vehicles must be back is
    a data error (a shifted column, a depot row of another file), not a choice; none of the
    176 Solomon and Gehring-Homberger files has one.
    """
    lo, hi = instance.ready[0], instance.due[0]
    outside = np.flatnonzero((instance.ready < lo) | (instance.due > hi))
    if outside.size:
        i = int(outside[0])
        raise InstanceError(
            f"{parsed.labels[i]}'s window [{instance.ready[i]:g}, {instance.due[i]:g}] is outside "
            f"the depot's horizon [{lo:g}, {hi:g}]",
            path,
            parsed.lines["window"][i],
            parsed.fields["window"],
        )
