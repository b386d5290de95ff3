"""PyVRP's VRPLIB dialect for real fleets: several depots, vehicle types, route limits, costs.

As in ``../shared/instances/{mdvrptw,hfvrp,sdvrptw}`` and PyVRP's "supported VRPLIB fields"
page (PyVRP's ``pyvrp/read.py`` is the reference reader)::

    TYPE : MDVRPTW                       (or HFVRP, SDVRPTW; or a CVRPTW with fleet fields)
    VEHICLES : 40
    CAPACITY : 200                       (or CAPACITY_SECTION: vehicle, one value per dimension)
    VEHICLES_MAX_DURATION : 450          (or a VEHICLES_MAX_DURATION_SECTION, one per vehicle)
    VEHICLES_MAX_DISTANCE : 900          (likewise)
    DEMAND_SECTION                       node, one value per load dimension
    VEHICLES_DEPOT_SECTION               vehicle, its depot's node id (start and end)
    VEHICLES_FIXED_COST_SECTION          vehicle, cost of using it    (or VEHICLES_FIXED_COST :)
    VEHICLES_UNIT_DISTANCE_COST_SECTION  vehicle, cost per distance   (or ..._COST :)
    VEHICLES_ALLOWED_CLIENTS_SECTION     vehicle, the client node ids it may serve
    DEPOT_SECTION                        the depots: nodes 1 .. d, the first nodes

A depot's ``TIME_WINDOW_SECTION`` row is its opening window; without the section nothing
has a window. Vehicles are listed one by one; consecutive vehicles with the same data make
one :class:`~hqts.model.fleet.VehicleType`, so vehicle ``k`` of the file is vehicle ``k`` of the
instance (the vehicle-aligned ``.sol``).

Rounding (``rounding="auto"``): the fleet ``TYPE``s use PyVRP's ``round_func="exact"``, the
convention of their best-known solutions: every distance, time and fixed cost is multiplied by
1000 and rounded to an integer (``Fleet.scale = 1000``; unit distance costs stay as they are),
so that totals are exact and equal the ``.sol`` files' ``Cost`` lines. Any other rounding
keeps the file's units (``scale = 1``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hqts.base.errors import InstanceError
from hqts.io._common import to_float, to_int
from hqts.io.vrplib import (
    FLEET_TYPES,
    ROUND_TYPES,
    _edge_weights,
    _Header,
    _Tokens,
    _weight_format,
    check_sections,
)
from hqts.model.fleet import INF, Depot, VehicleType, find_fleet_problem, fleet_fields
from hqts.model.instance import Instance, distance_matrix

#: The scale of PyVRP's ``round_func="exact"``: values x 1000, rounded to integers.
EXACT_SCALE = 1000


@dataclass(frozen=True)
class _PerVehicle:
    """One value list per vehicle (0-based), with the line that gave it."""

    values: list[tuple[float, ...]]
    lines: list[int]
    field: str


def pyvrp_euclidean(coords: NDArray[np.float64]) -> NDArray[np.float64]:
    """Euclidean distances computed as the :mod:`vrplib` package does (PyVRP's reader).

    ``sqrt(|a|^2 + |b|^2 - 2 a.b)`` differs from ``sqrt(dx^2 + dy^2)`` in the last bits; the
    same formula keeps ``round(1000 d)`` equal to PyVRP's on every arc, so that a route at a
    limit is judged as PyVRP (and the best-known solutions) judge it.
    """
    sq = (coords**2).sum(axis=1)
    d2 = np.add.outer(sq, sq) - 2 * (coords @ coords.T)
    np.fill_diagonal(d2, 0)
    return np.sqrt(d2)


def _dimension(tok: _Tokens, path: Path) -> tuple[int, int]:
    spec = tok.specs.get("DIMENSION")
    if spec is None:
        raise InstanceError("missing DIMENSION", path, None, "DIMENSION")
    dim = to_int(spec.value, path, spec.line, "DIMENSION")
    if dim < 2:
        raise InstanceError(f"is {dim}; need a depot and a client", path, spec.line, "DIMENSION")
    return dim, spec.line


def _depots(tok: _Tokens, dim: int, path: Path) -> int:
    """The number of depots; they must be nodes ``1 .. d`` (PyVRP's dialect). Without a
    DEPOT_SECTION node 1 is the depot, as PyVRP reads it (the sdvrptw files have none)."""
    if "DEPOT_SECTION" not in tok.section_line:
        return 1
    if not tok.depots:
        raise InstanceError(
            "lists no depot", path, tok.section_line["DEPOT_SECTION"], "DEPOT_SECTION"
        )
    for k, (node, line) in enumerate(tok.depots, start=1):
        if node != k:
            raise InstanceError(
                f"depot {node} is listed as depot {k}: the depots must be nodes 1..d, the "
                "first nodes, in order (PyVRP's dialect)",
                path,
                line,
                "DEPOT_SECTION",
            )
    d = len(tok.depots)
    if d >= dim:
        raise InstanceError(
            f"lists {d} depots, but DIMENSION is {dim}: no client left",
            path,
            tok.depots[-1][1],
            "DEPOT_SECTION",
        )
    return d


def _num_vehicles(tok: _Tokens, dim: int, d: int, path: Path) -> int:
    spec = tok.specs.get("VEHICLES")
    if spec is None:
        return dim - d  # PyVRP: one vehicle per client
    v = to_int(spec.value, path, spec.line, "VEHICLES")
    # The fleet is listed vehicle by vehicle: a count beyond the file's size is a typo.
    if not 1 <= v <= 10 * dim + 1000:
        raise InstanceError(
            f"must be in 1..{10 * dim + 1000}, got {v}", path, spec.line, "VEHICLES"
        )
    return v


def _per_vehicle(
    tok: _Tokens, base: str, v: int, path: Path, width: int | None
) -> _PerVehicle | None:
    """``base : x`` (every vehicle) or ``base_SECTION`` rows ``vehicle x ...``; None if absent.

    ``width`` is the number of values per row (``None``: any number, the allowed clients).
    """
    sec = f"{base}_SECTION"
    spec = tok.specs.get(base)
    if spec is not None and sec in tok.section_line:
        raise InstanceError(
            f"both {base} and {sec} are given; keep one", path, tok.section_line[sec], sec
        )
    if spec is not None:
        vals = tuple(to_float(t, path, spec.line, base) for t in spec.value.split())
        if not vals or (width is not None and len(vals) != width):
            raise InstanceError(
                f"expected {width} value(s), got {len(vals)}", path, spec.line, base
            )
        return _PerVehicle([vals] * v, [spec.line] * v, base)
    if sec not in tok.section_line:
        return None
    rows: dict[int, tuple[tuple[float, ...], int]] = {}
    for ln in tok.raw.get(sec, []):
        parts = ln.text.split()
        vid = to_int(parts[0], path, ln.number, sec)
        if not 1 <= vid <= v:
            raise InstanceError(f"vehicle {vid} is outside 1..{v} (VEHICLES)", path, ln.number, sec)
        if vid in rows:
            raise InstanceError(
                f"vehicle {vid} appears twice (first on line {rows[vid][1]})", path, ln.number, sec
            )
        vals = tuple(to_float(t, path, ln.number, sec) for t in parts[1:])
        if width is not None and len(vals) != width:
            raise InstanceError(
                f"expected a vehicle id and {width} value(s), found {len(vals)} after the id",
                path,
                ln.number,
                sec,
            )
        rows[vid] = (vals, ln.number)
    if len(rows) != v:
        missing = [k for k in range(1, v + 1) if k not in rows][:5]
        raise InstanceError(
            f"has {len(rows)} rows, but VEHICLES is {v} (missing vehicle "
            f"{', '.join(map(str, missing))})",
            path,
            tok.section_line[sec],
            sec,
        )
    return _PerVehicle(
        [rows[k][0] for k in range(1, v + 1)], [rows[k][1] for k in range(1, v + 1)], sec
    )


def _nonneg(pv: _PerVehicle | None, path: Path, what: str) -> None:
    if pv is None:
        return
    for vals, line in zip(pv.values, pv.lines, strict=True):
        for x in vals:
            if x < 0:
                raise InstanceError(
                    f"{what} {x:g} is negative; it must be >= 0", path, line, pv.field
                )


def _column(tok: _Tokens, section: str, dim: int) -> tuple[list[tuple[float, ...]], list[int]]:
    by_id = {r.node: r for r in tok.sections.get(section, [])}
    return [by_id[k].values for k in range(1, dim + 1)], [by_id[k].line for k in range(1, dim + 1)]


@dataclass
class _Nodes:
    """Per-node data in file units, node ``i`` (0-based) = VRPLIB node ``i + 1``."""

    demand: NDArray[np.float64]
    ready: NDArray[np.float64]
    due: NDArray[np.float64]
    service: NDArray[np.float64]
    demand_lines: list[int | None]
    window_lines: list[int | None]
    service_lines: list[int | None]


def _nodes(tok: _Tokens, dim: int, d: int, path: Path) -> _Nodes:
    """Demand (one column per dimension), windows and service times, checked row by row."""
    none: list[int | None] = [None] * dim
    if "DEMAND_SECTION" in tok.section_line:
        rows, dl = _column(tok, "DEMAND_SECTION", dim)
        width = len(rows[0])
        for vals, line in zip(rows, dl, strict=True):
            if len(vals) != width:
                raise InstanceError(
                    f"has {len(vals)} values; the first row has {width} (one per load dimension)",
                    path,
                    line,
                    "DEMAND_SECTION",
                )
            if min(vals) < 0:
                raise InstanceError("a demand is negative", path, line, "DEMAND_SECTION")
        demand = np.array(rows, dtype=np.float64)
        demand_lines: list[int | None] = list(dl)
    else:
        demand, demand_lines = np.zeros((dim, 1)), none
    if "TIME_WINDOW_SECTION" in tok.section_line:
        rows, wl = _column(tok, "TIME_WINDOW_SECTION", dim)
        win = np.array(rows, dtype=np.float64)
        for (a, b), line in zip(rows, wl, strict=True):
            if a > b:
                raise InstanceError(
                    f"the window [{a:g}, {b:g}] closes before it opens",
                    path,
                    line,
                    "TIME_WINDOW_SECTION",
                )
        ready, due, window_lines = win[:, 0], win[:, 1], list[int | None](wl)
    else:
        ready, due, window_lines = np.zeros(dim), np.full(dim, INF), none
    spec = tok.specs.get("SERVICE_TIME")
    if spec is not None and "SERVICE_TIME_SECTION" in tok.section_line:
        raise InstanceError(
            "both SERVICE_TIME and SERVICE_TIME_SECTION are given; keep one",
            path,
            tok.section_line["SERVICE_TIME_SECTION"],
            "SERVICE_TIME_SECTION",
        )
    if "SERVICE_TIME_SECTION" in tok.section_line:
        rows, sl = _column(tok, "SERVICE_TIME_SECTION", dim)
        service, service_lines = np.array([r[0] for r in rows]), list[int | None](sl)
    elif spec is not None:
        value = to_float(spec.value, path, spec.line, "SERVICE_TIME")
        service = np.full(dim, value)
        service[:d] = 0.0
        service_lines = [spec.line] * dim
    else:
        service, service_lines = np.zeros(dim), none
    for i in range(dim):
        if service[i] < 0 or (i < d and service[i] != 0):
            raise InstanceError(
                f"node {i + 1}'s service time {service[i]:g} must be >= 0 (0 at a depot)",
                path,
                service_lines[i],
                "SERVICE_TIME",
            )
    return _Nodes(demand, ready, due, service, demand_lines, window_lines, service_lines)


def _capacities(
    tok: _Tokens, v: int, dims: int, nodes: _Nodes, path: Path
) -> list[tuple[float, ...]]:
    pv = _per_vehicle(tok, "CAPACITY", v, path, None)
    if pv is None:
        return [(INF,) * dims] * v
    _nonneg(pv, path, "capacity")
    for vals, line in zip(pv.values, pv.lines, strict=True):
        if len(vals) != dims:
            # The first row that needs a dimension this vehicle lacks says where it is wrong.
            over = [i for i in range(len(nodes.demand)) if nodes.demand[i, len(vals) :].any()]
            where = nodes.demand_lines[over[0]] if over else nodes.demand_lines[0]
            raise InstanceError(
                f"the demand has {dims} load dimension(s), but {pv.field} gives {len(vals)} "
                f"(line {line}): a demand dimension no vehicle has"
                if dims > len(vals)
                else f"gives {len(vals)} load dimension(s), but the demand has {dims}",
                path,
                where if dims > len(vals) else line,
                "DEMAND_SECTION" if dims > len(vals) else pv.field,
            )
    return pv.values


def _vehicle_depots(tok: _Tokens, v: int, d: int, path: Path) -> list[int]:
    pv = _per_vehicle(tok, "VEHICLES_DEPOT", v, path, 1)
    if pv is None:
        return [0] * v
    out = []
    for (x,), line in zip(pv.values, pv.lines, strict=True):
        if x != int(x) or not 1 <= x <= d:
            raise InstanceError(
                f"depot {x:g} is not a depot (DEPOT_SECTION lists 1..{d})", path, line, pv.field
            )
        out.append(int(x) - 1)
    return out


def _allowed(tok: _Tokens, v: int, dim: int, d: int, path: Path) -> list[frozenset[int] | None]:
    pv = _per_vehicle(tok, "VEHICLES_ALLOWED_CLIENTS", v, path, None)
    if pv is None:
        return [None] * v
    out: list[frozenset[int] | None] = []
    for vals, line in zip(pv.values, pv.lines, strict=True):
        nodes = set()
        for x in vals:
            if x != int(x) or not 1 <= x <= dim:
                raise InstanceError(f"{x:g} is not a node (1..{dim})", path, line, pv.field)
            if x <= d:
                raise InstanceError(f"node {int(x)} is a depot, not a client", path, line, pv.field)
            nodes.add(int(x) - 1)
        # Every client listed is the same as no list: keep None, today's default.
        out.append(None if len(nodes) == dim - d else frozenset(nodes))
    return out


def _scaled(x: float, scale: int) -> float:
    return x if scale == 1 or x == INF else float(np.round(scale * x))


def _vehicle_types(
    tok: _Tokens, v: int, dim: int, d: int, nodes: _Nodes, scale: int, path: Path
) -> list[VehicleType]:
    """One type per run of consecutive vehicles with the same data, in file order."""
    dims = nodes.demand.shape[1]
    caps = _capacities(tok, v, dims, nodes, path)
    depots = _vehicle_depots(tok, v, d, path)
    allowed = _allowed(tok, v, dim, d, path)
    scalar: dict[str, list[float]] = {}
    for base, default, scaled in (
        ("VEHICLES_FIXED_COST", 0.0, True),
        ("VEHICLES_UNIT_DISTANCE_COST", 1.0, False),  # PyVRP leaves unit costs unscaled
        ("VEHICLES_MAX_DURATION", INF, True),
        ("VEHICLES_MAX_DISTANCE", INF, True),
    ):
        pv = _per_vehicle(tok, base, v, path, 1)
        _nonneg(pv, path, "value")
        vals = [default] * v if pv is None else [x[0] for x in pv.values]
        scalar[base] = [_scaled(x, scale) if scaled else x for x in vals]
    types: list[VehicleType] = []
    for k in range(v):
        vt = VehicleType(
            num_available=1,
            capacity=caps[k],
            start_depot=depots[k],
            end_depot=depots[k],
            fixed_cost=scalar["VEHICLES_FIXED_COST"][k],
            unit_distance_cost=scalar["VEHICLES_UNIT_DISTANCE_COST"][k],
            max_duration=scalar["VEHICLES_MAX_DURATION"][k],
            max_distance=scalar["VEHICLES_MAX_DISTANCE"][k],
            allowed_clients=allowed[k],
        )
        last = types[-1] if types else None
        if last is not None and _same_but_count(last, vt):
            types[-1] = VehicleType(**{**last.__dict__, "num_available": last.num_available + 1})
        else:
            types.append(vt)
    return types


def _same_but_count(a: VehicleType, b: VehicleType) -> bool:
    return {**a.__dict__, "num_available": 0} == {**b.__dict__, "num_available": 0}


def _matrix(
    tok: _Tokens,
    dim: int,
    dim_line: int,
    coords: NDArray[np.float64] | None,
    scale: int,
    rounding: str,
    path: Path,
) -> NDArray[np.float64]:
    fmt = _weight_format(tok, path)
    if fmt is not None:
        m = _edge_weights(tok, _Header(dim, dim_line, 0.0, fmt), path)
        return np.round(scale * m) if scale != 1 else m
    assert coords is not None
    if scale != 1:
        return np.round(scale * pyvrp_euclidean(coords))
    return distance_matrix(coords, rounding)  # type: ignore[arg-type]


def _convention(kind: str | None, rounding: str) -> tuple[int, str]:
    """``(scale, rounding)``: PyVRP's exact for the fleet TYPEs under ``auto``, else as today."""
    if rounding != "auto":
        return 1, rounding
    if kind in FLEET_TYPES:
        return EXACT_SCALE, "exact"
    return 1, "round" if kind in ROUND_TYPES else "dimacs"


def read_fleet(tok: _Tokens, path: Path, rounding: str = "auto") -> Instance:
    """The fleet instance of a tokenized VRPLIB file (:func:`hqts.io.vrplib.is_fleet`).

    Raises
    ------
    InstanceError
        With file, line and field: a section of the wrong length, a vehicle at a node that is
        not a depot, a depot in an allowed-clients list, a negative cost, duration or
        distance, a demand dimension no vehicle has, a client no vehicle may serve.
    """
    spec = tok.specs.get("TYPE")
    kind = spec.value.upper() if spec is not None else None
    dim, dim_line = _dimension(tok, path)
    d = _depots(tok, dim, path)
    fmt = _weight_format(tok, path)
    if fmt is None and "NODE_COORD_SECTION" not in tok.section_line:
        raise InstanceError("missing NODE_COORD_SECTION", path, None, "NODE_COORD_SECTION")
    check_sections(tok, dim, dim_line, path)
    nodes = _nodes(tok, dim, d, path)
    v = _num_vehicles(tok, dim, d, path)
    scale, conv = _convention(kind, rounding)
    types = _vehicle_types(tok, v, dim, d, nodes, scale, path)
    coords = None
    if "NODE_COORD_SECTION" in tok.section_line:
        coords = np.array(_column(tok, "NODE_COORD_SECTION", dim)[0], dtype=np.float64)
    distance = _matrix(tok, dim, dim_line, coords, scale, conv, path)
    distance.setflags(write=False)
    sc = np.vectorize(lambda x: _scaled(float(x), scale), otypes=[np.float64])
    ready, due, service = sc(nodes.ready), sc(nodes.due), sc(nodes.service)
    depots = [Depot(float(ready[i]), float(due[i])) for i in range(d)]
    _cross_check(tok, types, depots, nodes, scale, path)
    name = tok.specs.get("NAME")
    return Instance(
        **fleet_fields(  # type: ignore[arg-type]
            distance=distance,
            duration=None,
            demand=nodes.demand,
            ready=ready,
            due=due,
            service=service,
            vehicle_types=types,
            num_depots=d,
            depots=depots,
            name=name.value if name is not None and name.value else path.stem,
            coords=coords,
            scale=scale,
            kind=kind or "",
            source=path,
            rounding=conv if fmt is None else "exact",
        )
    )


def _cross_check(
    tok: _Tokens,
    types: list[VehicleType],
    depots: list[Depot],
    nodes: _Nodes,
    scale: int,
    path: Path,
) -> None:
    """Problems that involve several fields, reported at the line that makes them so."""
    from hqts.model.fleet import Fleet

    fleet = Fleet(tuple(depots), tuple(types), nodes.demand, scale=scale)
    problem = find_fleet_problem(fleet, len(nodes.demand), label=lambda i: f"node {i + 1}")
    if problem is None:
        return
    field, message, node = problem
    if field == "allowed_clients":
        sec = "VEHICLES_ALLOWED_CLIENTS_SECTION"
        raise InstanceError(message, path, tok.section_line.get(sec), sec)
    if field == "demand":
        line = nodes.demand_lines[node] if node is not None else None
        raise InstanceError(message, path, line, "DEMAND_SECTION")
    line = nodes.window_lines[node] if node is not None else None
    raise InstanceError(message, path, line, "TIME_WINDOW_SECTION")


# --- writing -------------------------------------------------------------------------------


def _unscaled(x: float, scale: int) -> str:
    """A value in the file's units: ``x / scale`` written so that reading gives ``x`` back."""
    v = float(x) / scale if scale != 1 else float(x)
    return str(int(v)) if v.is_integer() else repr(v)


def _refuse_unwritable(instance: Instance) -> None:
    """VRPLIB has no field for these; write VROOM JSON or keep the instance in Python."""
    fleet = instance.fleet
    assert fleet is not None
    for t, vt in enumerate(fleet.vehicle_types):
        what = None
        if vt.end_depot != vt.start_depot:
            what = "an end depot other than the start depot (or an open route)"
        elif vt.tw_early != 0.0 or vt.tw_late != INF:
            what = "a shift window"
        elif vt.unit_duration_cost != 0.0:
            what = "a cost per unit of duration"
        elif vt.max_travel_time != INF or vt.unit_travel_cost != 0.0:
            what = "a maximum travel time or a cost per unit of travel time"
        if what is not None:
            raise ValueError(
                f"{instance.name}: vehicle type {t + 1} has {what}, which PyVRP's "
                "VRPLIB dialect cannot express"
            )
    if not instance.timed_by_distance and not np.array_equal(instance.duration, instance.distance):
        raise ValueError(
            f"{instance.name}: travel time differs from distance, and a VRPLIB file "
            "holds one matrix"
        )
    due = instance.due
    if np.isinf(due).any() and not (np.isinf(due).all() and not instance.ready.any()):
        raise ValueError(f"{instance.name}: some nodes have windows and others none")


def _per_vehicle_lines(instance: Instance) -> list[str]:
    """The vehicle fields, as one header when every vehicle agrees, else as a section."""
    fleet = instance.fleet
    assert fleet is not None
    sc = fleet.scale
    per = [fleet.vehicle_types[t] for t in fleet.vehicle_types_per_vehicle()]
    out: list[str] = []
    fields = (
        ("CAPACITY", lambda vt: " ".join(_unscaled(c, 1) for c in vt.capacity), "inf"),
        ("VEHICLES_DEPOT", lambda vt: str(vt.start_depot + 1), None),
        ("VEHICLES_FIXED_COST", lambda vt: _unscaled(vt.fixed_cost, sc), "0"),
        ("VEHICLES_UNIT_DISTANCE_COST", lambda vt: _unscaled(vt.unit_distance_cost, 1), "1"),
        ("VEHICLES_MAX_DURATION", lambda vt: _inf_or(vt.max_duration, sc), "inf"),
        ("VEHICLES_MAX_DISTANCE", lambda vt: _inf_or(vt.max_distance, sc), "inf"),
    )
    sections: list[str] = []
    for key, value, default in fields:
        vals = [value(vt) for vt in per]
        if all(v == default for v in vals) or (key == "VEHICLES_DEPOT" and fleet.num_depots == 1):
            continue
        if "inf" in " ".join(vals).split():
            raise ValueError(f"{instance.name}: {key} is unlimited for some vehicles only")
        if len(set(vals)) == 1 and key != "VEHICLES_DEPOT":
            out.append(f"{key}: {vals[0]}")
        else:
            sections.append(f"{key}_SECTION")
            sections.extend(f"{k + 1}\t{v.replace(' ', chr(9))}" for k, v in enumerate(vals))
    if any(vt.allowed_clients is not None for vt in per):
        sections.append("VEHICLES_ALLOWED_CLIENTS_SECTION")
        everyone = range(fleet.num_depots, instance.num_nodes)
        for k, vt in enumerate(per):
            nodes = everyone if vt.allowed_clients is None else sorted(vt.allowed_clients)
            sections.append("\t".join([str(k + 1), *(str(c + 1) for c in nodes)]))
    return out + ["@SECTIONS"] + sections


def _inf_or(x: float, scale: int) -> str:
    return "inf" if x == INF else _unscaled(x, scale)


def _node_lines(instance: Instance) -> list[str]:
    """Coordinates or matrix, demand, windows and service times, by node id (depots first)."""
    fleet = instance.fleet
    assert fleet is not None
    sc = fleet.scale
    out: list[str] = []
    coords = instance.coords
    derived = coords is not None and np.array_equal(instance.distance, _expected(instance))
    out.append(f"EDGE_WEIGHT_TYPE: {'EUC_2D' if derived else 'EXPLICIT'}")
    if not derived:
        out.append("EDGE_WEIGHT_FORMAT: FULL_MATRIX")
    if coords is not None:
        out.append("NODE_COORD_SECTION")
        out.extend(
            f"{i + 1}\t{_unscaled(x, 1)}\t{_unscaled(y, 1)}" for i, (x, y) in enumerate(coords)
        )
    if not derived:
        out.append("EDGE_WEIGHT_SECTION")
        out.extend("\t".join(_unscaled(v, sc) for v in row) for row in instance.distance)
    out.append("DEMAND_SECTION")
    out.extend(
        "\t".join([str(i + 1), *(_unscaled(q, 1) for q in row)])
        for i, row in enumerate(fleet.demand)
    )
    if not np.isinf(instance.due).all():
        out.append("TIME_WINDOW_SECTION")
        out.extend(
            f"{i + 1}\t{_unscaled(a, sc)}\t{_unscaled(b, sc)}"
            for i, (a, b) in enumerate(zip(instance.ready, instance.due, strict=True))
        )
    if instance.service.any():
        out.append("SERVICE_TIME_SECTION")
        out.extend(f"{i + 1}\t{_unscaled(s, sc)}" for i, s in enumerate(instance.service))
    return out


def _expected(instance: Instance) -> NDArray[np.float64]:
    """The matrix the reader makes from the coordinates, under the instance's convention."""
    fleet = instance.fleet
    assert fleet is not None and instance.coords is not None
    if fleet.scale != 1:
        return np.round(fleet.scale * pyvrp_euclidean(instance.coords))
    # What the reader makes of the coordinates under ``auto`` for this TYPE.
    return distance_matrix(instance.coords, _convention(fleet.kind or None, "auto")[1])  # type: ignore[arg-type]


def write_fleet_instance(path: str | Path, instance: Instance) -> None:
    """Write a fleet instance in PyVRP's VRPLIB dialect; :func:`read_fleet` reads it back equal.

    The ``TYPE`` is the instance's own (``Fleet.kind``), none for an instance built in Python
    (read back with ``Fleet.scale = 1``); values are written in the file's units (divided by
    ``Fleet.scale``). The matrix is written as ``EXPLICIT`` unless the coordinates give it.

    Raises
    ------
    ValueError
        For what the dialect cannot express: an end depot other than the start (or an open
        route), a shift window, a unit duration cost, travel times apart from distances,
        some vehicles unlimited in a field where others are limited.
    """
    from hqts.base.atomic import atomic_path

    fleet = instance.fleet
    assert fleet is not None
    _refuse_unwritable(instance)
    kind = fleet.kind
    if (kind in FLEET_TYPES) != (fleet.scale == EXACT_SCALE) or fleet.scale not in (1, EXACT_SCALE):
        raise ValueError(
            f"{instance.name}: TYPE {kind or '(none)'} is read with scale "
            f"{EXACT_SCALE if kind in FLEET_TYPES else 1}, not {fleet.scale}"
        )
    head, sections = _split(_per_vehicle_lines(instance))
    lines = [
        f"NAME: {instance.name}",
        # No TYPE line for an instance built in Python (kind ""): PyVRP reads such files too.
        *([f"TYPE: {kind}"] if kind else []),
        f"DIMENSION: {instance.num_nodes}",
        f"VEHICLES: {fleet.num_vehicles}",
        *head,
        *_node_lines(instance),
        *sections,
        "DEPOT_SECTION",
        *(str(i + 1) for i in range(fleet.num_depots)),
        "-1",
        "EOF",
    ]
    with atomic_path(path) as tmp:
        Path(tmp).write_text("\n".join(lines) + "\n", encoding="utf-8")


def _split(lines: list[str]) -> tuple[list[str], list[str]]:
    k = lines.index("@SECTIONS")
    return lines[:k], lines[k + 1 :]
