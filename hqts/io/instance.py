"""Reading an instance whatever its layout: VRPLIB, Solomon's text or VROOM JSON, told by content.

The depot always becomes node 0 of the :class:`~hqts.model.instance.Instance` and the customers
follow **by increasing node id, whatever the order of the rows**, which is the numbering of
the VRPLIB ``.sol`` files: with the depot as VRPLIB node 1, customer ``c`` is node ``c + 1``;
in Solomon's layout customer ``c`` is ``CUST NO. c``. Every problem ends in
:class:`~hqts.base.errors.InstanceError` carrying the path, the 1-based line and the field.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from hqts.base.errors import InstanceError
from hqts.io._common import FLEET_REFUSAL as FLEET_REFUSAL
from hqts.io._common import HEADER_RE, Parsed, ReadRounding, matrix_convention, read_lines
from hqts.io._common import READ_ROUNDINGS as READ_ROUNDINGS
from hqts.io.solomon import parse_solomon
from hqts.io.vrplib import (
    _Tokens,
    fleet_field,
    no_window_horizon,
    parse_tokens,
    tokenize,
    visits_field,
)
from hqts.model.instance import Instance, Rounding, distance_matrix
from hqts.model.validation import find_problem

if TYPE_CHECKING:
    from hqts.io.vroom import VroomProblem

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


#: Why an instance with optional visits is refused where every client must be served.
VISITS_REFUSAL = (
    "optional clients with prizes or mutually exclusive groups (PyVRP's PCVRPTW and GVRP) "
    "are not handled by the search yet; `hqts check` judges a solution of it"
)


def read_instance(
    path: str | Path,
    rounding: ReadRounding = "auto",
    *,
    fleet: bool = False,
    visits: bool = False,
) -> Instance:
    """Read and validate a CVRPTW instance: VRPLIB, Solomon's layout or a VROOM JSON problem.

    Parameters
    ----------
    path
        The instance file; its layout is recognised from its content.
    rounding
        Distance convention for distances computed from coordinates, see
        :func:`hqts.model.instance.distance_matrix`. ``"auto"`` (the default) takes the convention
        of the file's benchmark set: ``"dimacs"`` for a CVRPTW (Solomon, Gehring-Homberger),
        ``"round"`` for a VRPLIB ``TYPE : CVRP`` (CVRPLIB's X set). The feasibility checks
        (a customer must be servable on a route of its own) use it too. An explicit matrix
        (VRPLIB ``EXPLICIT``, VROOM JSON) is taken as given, whatever ``rounding`` says; see
        :func:`matrix_convention` for how its totals are shown.
    fleet
        Accept a real fleet (:mod:`hqts.io.vrplib_fleet`: several depots, vehicle types,
        route limits, costs per vehicle, site dependence), returned with its
        :class:`~hqts.model.fleet.Fleet`. By default such a file is refused (:data:`FLEET_REFUSAL`),
        naming the field that makes it one, so that code that handles only one depot and
        identical vehicles never drops a field silently.
    visits
        Accept optional visits (:mod:`hqts.io.vrplib_visits`: a ``PRIZE_SECTION``, a
        ``MUTUALLY_EXCLUSIVE_GROUP_SECTION``, ``TYPE : PCVRPTW`` or ``GVRP``), returned with
        their :class:`~hqts.model.visits.Visits`. By default refused (:data:`VISITS_REFUSAL`),
        naming the field, as a fleet is.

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
        from hqts.io.vroom_fleet import read_vroom_problem

        # visits: a job of several windows is read as copies (every job stays required).
        return read_vroom_problem(p, fleet=fleet, visits=None if visits else False).instance
    fmt = detect_format([ln.text for ln in lines])
    if fmt is None:
        raise InstanceError(
            "neither a VRPLIB instance ('KEY : value' lines and *_SECTION blocks), a "
            "Solomon instance (VEHICLE and CUSTOMER blocks) nor a VROOM JSON problem",
            p,
            lines[0].number,
        )
    if fmt == "vrplib":
        tok = tokenize(lines, p)
        dialect, optional = _pyvrp_dialect(tok, p, rounding, fleet=fleet, visits=visits)
        if dialect is not None:
            return dialect
        parsed = parse_tokens(tok, p)
    else:
        parsed = parse_solomon(lines, p)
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
    if fmt == "vrplib":
        instance = _with_visits(instance, tok, p, optional, fleet=False)
    logger.debug(
        "read %s (%s): %d customers, %d vehicles of capacity %g",
        p,
        fmt,
        instance.num_customers,
        instance.num_vehicles,
        instance.capacity,
    )
    return instance


def _pyvrp_dialect(
    tok: _Tokens, path: Path, rounding: ReadRounding, *, fleet: bool, visits: bool
) -> tuple[Instance | None, tuple[str, int | None] | None]:
    """A fleet instance (with its visits) if the file is one, and the visit field if any.

    Refuses, naming the field, a fleet without ``fleet`` (:data:`FLEET_REFUSAL`) and optional
    visits without ``visits`` (:data:`VISITS_REFUSAL`).
    """
    optional = visits_field(tok)
    if optional is not None and not visits:
        raise InstanceError(VISITS_REFUSAL, path, optional[1], optional[0])
    found = fleet_field(tok)
    if found is None:
        return None, optional
    # Vehicle types, several depots, route limits: PyVRP's dialect.
    if not fleet:
        raise InstanceError(FLEET_REFUSAL, path, found[1], found[0])
    from hqts.io.vrplib_fleet import read_fleet

    return _with_visits(read_fleet(tok, path, rounding), tok, path, optional, fleet=True), optional


def _with_visits(
    instance: Instance,
    tok: _Tokens,
    path: Path,
    optional: tuple[str, int | None] | None,
    *,
    fleet: bool,
) -> Instance:
    """``instance`` with the :class:`~hqts.model.visits.Visits` of its file, if it has any."""
    if optional is None:
        return instance
    import dataclasses

    from hqts.io.vrplib_visits import node_index, read_visits

    index = node_index(tok, fleet)
    found = read_visits(tok, path, index, instance.num_depots)
    if instance.fleet is not None and instance.fleet.scale != 1:
        # Prizes are costs: scaled and rounded as the fleet's distances and fixed costs are
        # (PyVRP's round_func applies to prizes too).
        prize = np.round(instance.fleet.scale * found.prize)
        found = dataclasses.replace(found, prize=prize)
    from hqts.model.windows import infer_copies

    # A required group of one client's copies, one window each, is a client of several
    # windows (hqts generate --windows 2 writes them so): the answer names client and window.
    return infer_copies(dataclasses.replace(instance, visits=found))


def write_instance(path: str | Path, instance: Instance) -> None:
    """Write ``instance`` as a VRPLIB file that :func:`read_instance` reads back as it was.

    Today's problem goes through :func:`hqts.io.vrplib.write_instance`; a real fleet through
    :func:`hqts.io.vrplib_fleet.write_fleet_instance` (PyVRP's dialect), so that neither
    writer needs the other.

    Raises
    ------
    ValueError
        When the instance holds what VRPLIB cannot say (see the two writers).
    OSError
        When the file cannot be written; a previous file is then left as it was.
    """
    if instance.visits is not None:
        from hqts.io.vrplib_visits import write_visits_instance

        write_visits_instance(path, instance)
        return
    if instance.fleet is not None:
        from hqts.io.vrplib_fleet import write_fleet_instance

        write_fleet_instance(path, instance)
        return
    from hqts.io.vrplib import write_instance as write_vrplib

    write_vrplib(path, instance)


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


def load_problem(
    path: str | Path,
    rounding: ReadRounding = "auto",
    *,
    fleet: bool = False,
    visits: bool | None = False,
) -> VroomProblem:
    """Any instance file as a :class:`VroomProblem`: a VROOM JSON problem keeps its names,
    another layout (:func:`hqts.io.read_instance`) is named by customer number (by client
    node index with a fleet). ``fleet`` accepts a real fleet, a VROOM one
    (:mod:`hqts.io.vroom_fleet`) or PyVRP's VRPLIB dialect (:mod:`hqts.io.vrplib_fleet`),
    refused by default (:data:`FLEET_REFUSAL`); ``visits`` reads a VROOM problem's jobs as
    optional (``None``: when a job has several windows, see
    :func:`hqts.io.vroom_fleet.read_vroom_problem`); for another layout, ``True`` or ``None``
    reads optional visits (``read_instance(visits=True)``)."""
    from hqts.io.vroom import VroomProblem, is_json
    from hqts.io.vroom_fleet import read_vroom_problem

    if is_json(path):
        return read_vroom_problem(path, fleet=fleet, visits=visits)
    # visits=None (solve): VRPLIB prizes and groups are read (the search serves them).
    return VroomProblem.from_instance(
        read_instance(path, rounding, fleet=fleet, visits=visits is not False)
    )
