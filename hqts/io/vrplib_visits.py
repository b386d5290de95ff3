"""PyVRP's VRPLIB dialect for optional visits: ``PRIZE_SECTION`` and mutually exclusive groups.

As in ``../shared/instances/pcvrptw`` (``TYPE : PCVRPTW``) and ``gvrp`` (``TYPE : GVRP``), read
as PyVRP 0.14's ``pyvrp/read.py`` reads them::

    PRIZE_SECTION                      node, its prize (0 at the depot)
    MUTUALLY_EXCLUSIVE_GROUP_SECTION   group id, then the node ids of its clients

A client is required when its prize is 0 and it is in no group (PyVRP: "we interpret a
zero-prize client as required in the benchmark instances"); every group of the file is a
required group (exactly one member served). A group of one client is no choice: as PyVRP does,
it is dropped and its client stays required. Prizes are in the file's units; PCVRPTW uses the
DIMACS convention like the Gehring-Homberger files it comes from, GVRP rounds distances to the
nearest integer (``round``). The other fields (coordinates, demand, windows, a fleet) are read
by :mod:`hqts.io.vrplib` or :mod:`hqts.io.vrplib_fleet`; this module adds :class:`Visits`.
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from hqts.base.errors import InstanceError
from hqts.io._common import to_float, to_int
from hqts.io.vrplib import VISIT_TYPES, _Tokens
from hqts.model.instance import Instance
from hqts.model.visits import ClientGroup, Visits, find_visits_problem

PRIZE = "PRIZE_SECTION"
GROUP = "MUTUALLY_EXCLUSIVE_GROUP_SECTION"


def _prizes(tok: _Tokens, index: dict[int, int], depots: set[int], path: Path) -> np.ndarray:
    """One prize per node, by instance node index; a missing, extra or bad row is refused."""
    dim = len(index)
    prize = np.zeros(dim)
    if PRIZE not in tok.section_line:
        return prize
    seen: dict[int, int] = {}
    for ln in tok.raw[PRIZE]:
        parts = ln.text.split()
        if len(parts) != 2:
            raise InstanceError(
                f"expected a node id and 1 value, found {len(parts) - 1} values after the id",
                path, ln.number, PRIZE,
            )  # fmt: skip
        node = to_int(parts[0], path, ln.number, PRIZE)
        value = to_float(parts[1], path, ln.number, PRIZE)
        if node not in index:
            raise InstanceError(f"node {node} is outside 1..{dim} (DIMENSION)", path, ln.number,
                                PRIZE)  # fmt: skip
        if node in seen:
            raise InstanceError(f"node {node} appears twice (first on line {seen[node]})", path,
                                ln.number, PRIZE)  # fmt: skip
        if value < 0:
            raise InstanceError(f"node {node}'s prize {value:g} is negative; it must be >= 0",
                                path, ln.number, PRIZE)  # fmt: skip
        if node in depots and value != 0:
            raise InstanceError(f"depot {node} has prize {value:g}; a depot's prize is 0", path,
                                ln.number, PRIZE)  # fmt: skip
        seen[node] = ln.number
        prize[index[node]] = value
    if len(seen) != dim:
        missing = [k for k in sorted(index) if k not in seen][:5]
        raise InstanceError(
            f"has {len(seen)} rows, but DIMENSION is {dim} (missing node "
            f"{', '.join(map(str, missing))})",
            path, tok.section_line[PRIZE], PRIZE,
        )  # fmt: skip
    return prize


def _groups(
    tok: _Tokens, index: dict[int, int], depots: set[int], path: Path
) -> tuple[ClientGroup, ...]:
    """The groups of two or more clients (PyVRP drops smaller ones), checked row by row."""
    if GROUP not in tok.section_line:
        return ()
    dim = len(index)
    member_of: dict[int, int] = {}
    ids: dict[int, int] = {}
    out: list[ClientGroup] = []
    for ln in tok.raw[GROUP]:
        parts = [to_int(t, path, ln.number, GROUP) for t in ln.text.split()]
        gid, members = parts[0], parts[1:]
        if gid in ids:
            raise InstanceError(f"group {gid} appears twice (first on line {ids[gid]})", path,
                                ln.number, GROUP)  # fmt: skip
        ids[gid] = ln.number
        if not members:
            raise InstanceError(f"group {gid} lists no client", path, ln.number, GROUP)
        for node in members:
            if node not in index:
                raise InstanceError(f"group {gid}: node {node} is outside 1..{dim} (DIMENSION)",
                                    path, ln.number, GROUP)  # fmt: skip
            if node in depots:
                raise InstanceError(f"group {gid}: node {node} is a depot; a group holds "
                                    "clients only", path, ln.number, GROUP)  # fmt: skip
            if node in member_of:
                first = member_of[node]
                where = (
                    "twice in it" if first == ln.number else f"also in the group on line {first}"
                )
                raise InstanceError(f"group {gid}: client {node} is {where}; a client is in at "
                                    "most one group", path, ln.number, GROUP)  # fmt: skip
            member_of[node] = ln.number
        if len(members) > 1:
            out.append(ClientGroup(tuple(index[m] for m in members), required=True))
    return tuple(out)


def read_visits(tok: _Tokens, path: Path, index: dict[int, int], num_depots: int) -> Visits:
    """The :class:`Visits` of a tokenized file.

    Parameters
    ----------
    tok, path
        The file (:func:`hqts.io.vrplib.tokenize`).
    index
        VRPLIB node id -> instance node index (the depots first).
    num_depots
        The depots are instance nodes ``0 .. num_depots - 1``.

    Raises
    ------
    InstanceError
        With file, line and field: a negative prize or one at a depot, a prize row missing or
        twice, a group with a depot, a client in two groups, a node outside ``1..DIMENSION``.
    """
    depots = {k for k, i in index.items() if i < num_depots}
    prize = _prizes(tok, index, depots, path)
    groups = _groups(tok, index, depots, path)
    members = {c for g in groups for c in g.clients}
    required = np.array(
        [i < num_depots or (prize[i] == 0 and i not in members) for i in range(len(index))]
    )
    spec = tok.specs.get("TYPE")
    kind = spec.value.upper() if spec is not None and spec.value.upper() in VISIT_TYPES else ""
    visits = Visits(prize, required, groups, kind)
    problem = find_visits_problem(visits, len(index), num_depots)
    if problem is not None:  # the row checks above catch each of these first
        raise InstanceError(problem[1], path, tok.section_line.get(PRIZE), problem[0])
    return visits


def node_index(tok: _Tokens, fleet: bool) -> dict[int, int]:
    """VRPLIB node id -> instance node index: ``id - 1`` with a fleet (depots first), else
    the depot first and the clients by increasing id (:mod:`hqts.io.vrplib`'s order)."""
    dim = int(tok.specs["DIMENSION"].value)
    depot = 1 if fleet or not tok.depots else tok.depots[0][0]
    order = [depot] + [k for k in range(1, dim + 1) if k != depot]
    return {k: i for i, k in enumerate(order)}


# --- writing -------------------------------------------------------------------------------


def _plain(x: float) -> str:
    v = float(x)
    return str(int(v)) if v.is_integer() else repr(v)


def visit_lines(instance: Instance) -> list[str]:
    """The ``PRIZE_SECTION`` and ``MUTUALLY_EXCLUSIVE_GROUP_SECTION`` of ``instance``.

    Raises
    ------
    ValueError
        For what PyVRP's dialect cannot say: an optional client without a prize, a required
        one with a prize (the dialect reads prize 0 as required), an optional group.
    """
    v = instance.visits
    assert v is not None
    members = v.group_of()
    d = instance.num_depots
    for c in range(d, instance.num_nodes):
        reads_required = v.prize[c] == 0 and c not in members
        if bool(v.required[c]) != reads_required:
            raise ValueError(
                f"{instance.name}: client {c} is {'required' if v.required[c] else 'optional'} "
                f"with prize {v.prize[c]:g}{' in a group' if c in members else ''}; PyVRP's "
                "VRPLIB dialect reads a client as required exactly when its prize is 0 and it "
                "is in no group"
            )
    out: list[str] = []
    # In the file's units: a fleet's exact convention scaled the prizes with the distances.
    sc = 1 if instance.fleet is None else instance.fleet.scale
    if v.prize.any():
        out.append(PRIZE)
        out.extend(f"{i + 1}\t{_plain(p / sc)}" for i, p in enumerate(v.prize))
    if v.groups:
        out.append(GROUP)
        for g, grp in enumerate(v.groups, start=1):
            if not grp.required:
                raise ValueError(
                    f"{instance.name}: group {g} is optional (at most one served); PyVRP's "
                    "VRPLIB dialect has required groups only"
                )
            out.append("\t".join([str(g), *(str(c + 1) for c in grp.clients)]))
    return out


def write_visits_instance(path: str | Path, instance: Instance) -> None:
    """Write ``instance`` with its visits; :func:`hqts.io.read_instance` reads it back equal.

    The rest of the file is what :func:`hqts.io.write_instance` writes for the instance without
    visits (today's layout or the fleet dialect); the visit sections go before
    ``DEPOT_SECTION`` and ``TYPE`` is the visits' own (``Visits.kind``) when it has one.
    """
    from hqts.base.atomic import atomic_path
    from hqts.io.vrplib import write_instance as write_plain
    from hqts.io.vrplib_fleet import write_fleet_instance

    v = instance.visits
    assert v is not None
    extra = visit_lines(instance)
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base.vrp"
        # The two writers of hqts.io.write_instance, called here so as not to import it back.
        write = write_plain if instance.fleet is None else write_fleet_instance
        write(base, dataclasses.replace(instance, visits=None))
        lines = base.read_text(encoding="utf-8").splitlines()
    if v.kind:
        typed = [k for k, ln in enumerate(lines) if ln.split(":")[0].strip().upper() == "TYPE"]
        if typed:
            lines[typed[0]] = f"TYPE: {v.kind}"
        else:
            lines.insert(1, f"TYPE: {v.kind}")
    at = lines.index("DEPOT_SECTION")
    lines[at:at] = extra
    with atomic_path(path) as tmp_path:
        Path(tmp_path).write_text("\n".join(lines) + "\n", encoding="utf-8")
