"""The independent checker for optional visits (:mod:`hqts.model.visits`): who is served.

The routes are judged as without visits, by :func:`hqts.check.evaluation.check_solution` (or
:func:`hqts.check.fleet.check_fleet_solution` with a fleet), except that a client left out is
no violation by itself. On top of that:

* every required client is served (once: a duplicate stays a violation);
* a required group has exactly one member served, an optional group at most one;
* the prize accounting: ``cost = routes' cost + uncollected prizes``, the prizes of every
  client left out (PyVRP's ``CostEvaluator``: distance cost + fixed costs + uncollected
  prizes, without penalties).

Each broken rule is one sentence that names the client or group.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

from hqts.check.records import CheckReport
from hqts.model.instance import Instance


@dataclass(frozen=True)
class VisitsCheckReport(CheckReport):
    """A solution of an instance with optional visits.

    ``cost`` is ``route_cost + uncollected``; ``missing`` lists every client left out,
    ``unserved_required`` those of them that had to be served.

    Attributes
    ----------
    base
        The routes' own verdict (:class:`CheckReport`, or a fleet's report).
    route_cost
        The routes' cost (distance, or the fleet's costs).
    uncollected
        The prizes of the clients left out.
    collected
        The prizes of the clients served.
    unserved_required
        Required clients left out.
    group_counts
        Per group, how many of its members are served.
    """

    base: CheckReport | None = None
    route_cost: float = 0.0
    uncollected: float = 0.0
    collected: float = 0.0
    unserved_required: tuple[int, ...] = ()
    group_counts: tuple[int, ...] = ()


def _missing_sentence(instance: Instance, missing: Sequence[int]) -> str:
    """The sentence the base checker writes for clients not visited (dropped here)."""
    if instance.fleet is not None:
        return f"{len(missing)} clients not visited: {list(missing)}"
    return f"{len(missing)} customers not visited: {list(missing)}"


def _shown(clients: Sequence[int], limit: int = 10) -> str:
    head = ", ".join(map(str, clients[:limit]))
    return head + (f", ... ({len(clients)} in all)" if len(clients) > limit else "")


def check_visits_solution(
    instance: Instance,
    routes: Sequence[Sequence[int]],
    unserved: Sequence[int] | None = None,
) -> VisitsCheckReport:
    """Check a solution of an instance with :class:`~hqts.model.visits.Visits`.

    Parameters
    ----------
    instance
        With ``visits``; with a fleet too, ``routes[k]`` is vehicle ``k``'s route.
    routes
        Client node indices per route, no depot.
    unserved
        The clients a ``.sol``'s ``Unserved:`` line says are left out, or ``None``; when given
        it must be exactly the clients on no route.

    Returns
    -------
    VisitsCheckReport
        ``violations``: the routes' own (windows, load, limits, duplicates, unknown nodes),
        then one sentence per required client left out and per broken group rule.
    """
    from hqts.check.evaluation import check_solution

    visits = instance.visits
    assert visits is not None, "check_visits_solution needs an instance with visits"
    # The routes judged as without visits; only "not visited" is dropped from its verdict.
    base = check_solution(dataclasses.replace(instance, visits=None), routes)
    dropped = _missing_sentence(instance, base.missing) if base.missing else None
    violations = [v for v in base.violations if v != dropped]
    served = {int(c) for r in routes for c in r if 0 <= int(c) < instance.num_nodes}
    d = instance.num_depots
    left = tuple(c for c in range(d, instance.num_nodes) if c not in served)
    need = tuple(c for c in left if visits.required[c])
    if need:
        violations.append(f"{len(need)} required clients not served: {_shown(list(need))}")
    counts = []
    for g, grp in enumerate(visits.groups, start=1):
        on = [c for c in grp.clients if c in served]
        counts.append(len(on))
        rule = "exactly one" if grp.required else "at most one"
        if len(on) > 1:
            violations.append(
                f"group {g} ({_shown(list(grp.clients))}): clients {_shown(on)} are all "
                f"served; {rule} may be"
            )
        elif not on and grp.required:
            violations.append(
                f"group {g} ({_shown(list(grp.clients))}): no client served; exactly one must be"
            )
    if unserved is not None and set(map(int, unserved)) != set(left):
        extra = sorted(set(map(int, unserved)) - set(left))
        absent = sorted(set(left) - set(map(int, unserved)))
        said = []
        if extra:
            said.append(f"lists {_shown(extra)}, which a route serves")
        if absent:
            said.append(f"omits {_shown(absent)}, which no route serves")
        violations.append(f"the Unserved line {' and '.join(said)}")
    uncollected = math.fsum(float(visits.prize[c]) for c in left)
    collected = math.fsum(float(visits.prize[c]) for c in served if c >= d)
    return VisitsCheckReport(
        routes=base.routes,
        distance=base.distance,
        cost=base.cost + uncollected,
        duration=base.duration,
        missing=left,
        duplicated=base.duplicated,
        unknown=base.unknown,
        too_many_routes=base.too_many_routes,
        violations=tuple(violations),
        base=base,
        route_cost=base.cost,
        uncollected=uncollected,
        collected=collected,
        unserved_required=need,
        group_counts=tuple(counts),
    )


#: PyVRP's integer units of a rounding convention: ``round_func="dimacs"`` multiplies every
#: distance, time and prize by 10 (and truncates); ``round`` and a fleet's ``exact`` (already
#: scaled when read, ``Fleet.scale``) leave the instance's values as they are.
PYVRP_FACTOR = {"dimacs": 10}


def pyvrp_units(instance: Instance, value: float) -> float:
    """``value`` in PyVRP's units for the instance's rounding: the best-known files' ``Cost``."""
    factor = 1 if instance.fleet is not None else PYVRP_FACTOR.get(instance.rounding, 1)
    scaled = value * factor
    near = round(scaled)
    return float(near) if abs(scaled - near) <= 1e-6 * max(1.0, abs(scaled)) else scaled


def cost_line_agrees(instance: Instance, report: VisitsCheckReport, value: float) -> str | None:
    """``"pyvrp"`` when a ``.sol``'s ``Cost`` is the cost in PyVRP's units, ``"instance"``
    when it is in the instance's, else ``None``."""
    if abs(pyvrp_units(instance, report.cost) - value) <= 1e-6 * max(1.0, abs(value)):
        return "pyvrp"
    if abs(report.cost - value) <= 1e-6 * max(1.0, abs(value)):
        return "instance"
    return None
