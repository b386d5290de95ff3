"""Instance and solution files written by hand, in layouts found in the wild.

Used by the tests that check that hqts reads by node id (rows in any order) and that
``hqts check`` agrees with a plain re-simulation. Nothing here uses hqts: the files are
rendered from plain lists, the way another program would write them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Plain:
    """A CVRPTW instance as plain lists; index 0 is the depot, index ``c`` customer ``c``."""

    name: str
    xy: list[tuple[float, float]]
    demand: list[float]
    ready: list[float]
    due: list[float]
    service: list[float]
    capacity: float
    vehicles: int


def num(v: float) -> str:
    """A number as another program would print it, without losing digits."""
    v = float(v)
    return str(int(v)) if v.is_integer() else repr(v)


def from_arrays(
    name: str, xy: object, demand: object, ready: object, due: object, service: object,
    capacity: float, vehicles: int,
) -> Plain:  # fmt: skip
    """A :class:`Plain` from array-likes (e.g. the fields of a generated instance)."""

    def floats(a: object) -> list[float]:
        return [float(v) for v in a]  # type: ignore[attr-defined]

    pairs = [(float(x), float(y)) for x, y in xy]  # type: ignore[attr-defined]
    return Plain(name, pairs, floats(demand), floats(ready), floats(due), floats(service),
                 float(capacity), int(vehicles))  # fmt: skip


def vrplib_text(p: Plain, order: Sequence[Sequence[int]] | None = None) -> str:
    """VRPLIB CVRPTW text; ``order[s]`` lists the nodes (0-based) of section ``s`` by row.

    Node ``i`` gets VRPLIB id ``i + 1`` (the depot is 1) whatever row it is written on.
    """
    n1 = len(p.xy)
    rows = [list(o) for o in order] if order is not None else [list(range(n1))] * 4
    out = [
        f"NAME : {p.name}", "TYPE : CVRPTW", f"DIMENSION : {n1}", f"VEHICLES : {p.vehicles}",
        f"CAPACITY : {num(p.capacity)}", "EDGE_WEIGHT_TYPE : EUC_2D", "NODE_COORD_SECTION",
    ]  # fmt: skip
    out += [f"{i + 1} {num(p.xy[i][0])} {num(p.xy[i][1])}" for i in rows[0]]
    out.append("DEMAND_SECTION")
    out += [f"{i + 1} {num(p.demand[i])}" for i in rows[1]]
    out.append("TIME_WINDOW_SECTION")
    out += [f"{i + 1} {num(p.ready[i])} {num(p.due[i])}" for i in rows[2]]
    out.append("SERVICE_TIME_SECTION")
    out += [f"{i + 1} {num(p.service[i])}" for i in rows[3]]
    out += ["DEPOT_SECTION", "1", "-1", "EOF", ""]
    return "\n".join(out)


def solomon_text(p: Plain, order: Sequence[int] | None = None) -> str:
    """Solomon ``.txt`` text; ``order`` lists the customer numbers (0 = depot) by row."""
    rows = list(order) if order is not None else list(range(len(p.xy)))
    out = [
        p.name, "", "VEHICLE", "NUMBER     CAPACITY", f"  {p.vehicles}   {num(p.capacity)}", "",
        "CUSTOMER",
        "CUST NO.  XCOORD.   YCOORD.    DEMAND   READY TIME  DUE DATE   SERVICE   TIME", "",
    ]  # fmt: skip
    out += [
        f"{i:5d} {num(p.xy[i][0]):>10} {num(p.xy[i][1]):>10} {num(p.demand[i]):>10} "
        f"{num(p.ready[i]):>10} {num(p.due[i]):>10} {num(p.service[i]):>10}"
        for i in rows
    ]
    return "\n".join(out) + "\n"


def dimacs_tenths(a: tuple[float, float], b: tuple[float, float]) -> int:
    """DIMACS distance in whole tenths: Euclidean distance truncated to one decimal."""
    return math.floor(10 * math.hypot(a[0] - b[0], a[1] - b[1]) + 1e-7)


@dataclass(frozen=True)
class Verdict:
    """What a plain re-simulation says about a solution."""

    feasible: bool
    tenths: int  # total distance in tenths (DIMACS), exact


def simulate(p: Plain, routes: Sequence[Sequence[int]]) -> Verdict:
    """Re-simulate ``routes`` (customer numbers) from scratch: Solomon's rules, DIMACS times.

    Service must start by ``due``, a vehicle waits until ``ready``, returns by the depot's
    due date, carries at most ``capacity``; every customer exactly once; at most
    ``vehicles`` non-empty routes.
    """
    n = len(p.xy) - 1
    visits = sorted(c for r in routes for c in r)
    ok = visits == list(range(1, n + 1))
    used = [r for r in routes if r]
    ok = ok and len(used) <= p.vehicles
    total = 0
    for r in used:
        t = p.ready[0]
        prev = 0
        load = 0.0
        for c in (*r, 0):
            d = dimacs_tenths(p.xy[prev], p.xy[c])
            total += d
            t += d / 10
            if c:
                t = max(t, p.ready[c])
                if t > p.due[c] + 1e-6:
                    ok = False
                load += p.demand[c]
                t += p.service[c]
            elif t > p.due[0] + 1e-6:
                ok = False
            prev = c
        if load > p.capacity + 1e-6:
            ok = False
    return Verdict(ok, total)


def sol_text(
    routes: Sequence[Sequence[int]],
    labels: Sequence[int],
    bom: bool = False,
    crlf: bool = False,
    cost: float | None = None,
) -> bytes:
    """A ``.sol`` file: route ``k`` of ``routes`` is written as ``Route #labels[k]``."""
    lines = [
        f"Route #{lab}: {' '.join(map(str, r))}" for lab, r in zip(labels, routes, strict=True)
    ]
    if cost is not None:
        lines.append(f"Cost {cost:g}")
    text = ("\r\n" if crlf else "\n").join(lines) + ("\r\n" if crlf else "\n")
    return (b"\xef\xbb\xbf" if bom else b"") + text.encode()
