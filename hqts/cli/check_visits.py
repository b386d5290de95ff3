"""``hqts check`` on an instance with optional visits: who is served, groups, prizes.

Called by :mod:`hqts.cli.check` when the instance has :class:`~hqts.model.visits.Visits`
(PyVRP's PCVRPTW and GVRP files); the routes are judged by
:func:`hqts.check.visits.check_visits_solution`, with a fleet as vehicle-aligned routes.
"""

from __future__ import annotations

import argparse
from typing import Any

from hqts.base.errors import InputError
from hqts.check.visits import VisitsCheckReport
from hqts.cli.text import print_verdict
from hqts.model.instance import Instance


def _n(value: float) -> str:
    v = float(value)
    return str(int(round(v))) if abs(v - round(v)) < 1e-9 else f"{v:.1f}"


def report_doc(
    instance: Instance, report: VisitsCheckReport, agrees: str | None, cost_line: float | None
) -> dict[str, Any]:
    """The ``--json`` document: the verdict, the cost parts and who is left out."""
    from hqts.check.visits import pyvrp_units

    visits = instance.visits
    assert visits is not None
    return {
        "instance": instance.name,
        "type": visits.kind,
        "feasible": report.feasible,
        "cost": report.cost,
        "cost_pyvrp_units": pyvrp_units(instance, report.cost),
        "route_cost": report.route_cost,
        "distance": report.distance,
        "uncollected_prizes": report.uncollected,
        "collected_prizes": report.collected,
        "unserved": list(report.missing),
        "unserved_required": list(report.unserved_required),
        "groups": [
            {"group": g + 1, "clients": list(grp.clients), "required": grp.required, "served": k}
            for g, (grp, k) in enumerate(zip(visits.groups, report.group_counts, strict=True))
        ],
        "routes": [
            {
                "clients": list(r.customers),
                "distance": r.distance,
                "load": r.load,
                "feasible": r.feasible,
            }
            for r in report.routes
        ],  # fmt: skip
        "cost_line": cost_line,
        "cost_line_agrees": agrees,
        "violations": list(report.violations),
    }


def run_visits(args: argparse.Namespace, instance: Instance) -> int:
    """``hqts check`` of a ``.sol`` against an instance with optional visits."""
    from rich.console import Console

    from hqts.check.visits import check_visits_solution, cost_line_agrees, pyvrp_units
    from hqts.cli.common import write_json
    from hqts.io import read_solution
    from hqts.io.vroom import is_json

    if args.objective is not None:
        raise InputError(
            "an instance with optional visits minimises distance + uncollected prizes; "
            "--objective does not apply", args.instance, None, "--objective",
        )  # fmt: skip
    if is_json(args.solution):
        raise InputError(
            "an instance with optional visits is checked against a .sol; a VROOM answer "
            "is not read for it yet", args.solution,
        )  # fmt: skip
    if args.route is not None:
        raise InputError(
            "--route is not supported for an instance with optional visits yet; use --json",
            args.solution, None, "--route",
        )  # fmt: skip
    out = Console(highlight=False, markup=False, soft_wrap=True)
    sol = read_solution(args.solution, instance)
    routes: Any = sol.routes
    if instance.fleet is not None:
        from hqts.io.solution_fleet import vehicle_routes

        routes = vehicle_routes(sol, instance)
    report = check_visits_solution(instance, routes, sol.unserved)
    # One line per route (no stop-by-stop schedule here yet: `--json` has the routes).
    for k, rep in enumerate(report.routes, start=1):
        out.print(
            f"Route {k}: {len(rep.customers)} stops  distance {_n(rep.distance)}  "
            f"load {_n(rep.load)}  " + ("ok" if rep.feasible else "INFEASIBLE")
        )
    visits = instance.visits
    assert visits is not None
    if not args.summary:
        shown = " ".join(map(str, report.missing)) or "(none)"
        out.print(f"Unserved ({len(report.missing)}): {shown}")
    served = instance.num_customers - len(report.missing)
    kept = sum(1 for k in report.group_counts if k)
    out.print(
        f"Cost {_n(report.cost)} = routes {_n(report.route_cost)} + uncollected prizes "
        f"{_n(report.uncollected)}  (PyVRP's units: {_n(pyvrp_units(instance, report.cost))})  "
        f"routes {report.num_routes}  clients served {served}/{instance.num_customers}  "
        f"groups served {kept}/{len(visits.groups)}"
    )
    agrees = None if sol.cost is None else cost_line_agrees(instance, report, sol.cost)
    if sol.cost is not None and agrees is None:
        out.print(
            f"note: the file's Cost line says {_n(sol.cost)}, recomputed {_n(report.cost)} "
            f"({_n(pyvrp_units(instance, report.cost))} in PyVRP's units)"
        )
    if getattr(args, "json", None):
        write_json(args.json, report_doc(instance, report, agrees, sol.cost))
    return print_verdict(out, report.feasible, report.violations)
