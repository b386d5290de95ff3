"""``hqts solve`` on an instance with optional visits: prizes, groups, several windows.

The search (:mod:`hqts.pipeline.solver_visits`) decides which optional clients to serve and
which member of each group; what is shown comes from the independent checker
(:func:`hqts.check.visits.check_visits_solution`): the cost is the routes' distance plus the
prizes of the clients left out (PyVRP's objective, the BKS's units of ``pcvrptw/``), the
``.sol`` gets an ``Unserved:`` line (and ``Windows #k`` lines for several windows per client).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hqts.check.evaluation import round_cost
from hqts.check.visits import VisitsCheckReport, check_visits_solution, pyvrp_units
from hqts.cli.text import echo
from hqts.io.bks import gap_pct
from hqts.io.solution import write_solution
from hqts.model.instance import Instance


def has_visits(instance: Instance) -> bool:
    """Whether ``instance`` has prizes, groups or several windows per client."""
    return instance.visits is not None and not instance.visits.is_trivial


def visits_report(instance: Instance, result: Any) -> VisitsCheckReport:
    """The checker's report of a result's routes."""
    return check_visits_solution(instance, result.routes)


def visits_gap(instance: Instance, cost: float, bks: float | None) -> float | None:
    """The gap to ``bks`` in the units the BKS is in: PyVRP's (``pcvrptw/``'s ``Cost``,
    x10 under DIMACS) or the instance's, whichever is nearer (as ``hqts check`` reads a
    ``Cost`` line, :func:`hqts.check.visits.cost_line_agrees`)."""
    if bks is None:
        return None
    gaps = [
        g for g in (gap_pct(cost, bks), gap_pct(pyvrp_units(instance, cost), bks)) if g is not None
    ]
    return min(gaps, key=lambda g: abs(g)) if gaps else None


def doc_fields(instance: Instance, report: VisitsCheckReport) -> dict[str, object]:
    """What the ``--json`` document adds for optional visits."""
    return {
        "objective": "distance + uncollected prizes",
        "cost": round(report.cost, 6),
        "distance": round(report.route_cost, 6),
        "uncollected_prizes": round(report.uncollected, 6),
        "collected_prizes": round(report.collected, 6),
        "unserved": list(report.missing),
        "cost_pyvrp_units": pyvrp_units(instance, report.cost),
        "violations": list(report.violations),
    }


def write_sol(target: Path, instance: Instance, result: Any, cost: float) -> None:
    """The ``.sol``: routes, ``Unserved:`` (and ``Windows #k``) lines, ``Cost``."""
    write_solution(target, result.routes, cost, instance)


def print_summary(
    instance: Instance, result: Any, report: VisitsCheckReport, gap: float | None,
    bks: float | None, extra: str = "",
) -> None:  # fmt: skip
    """One line: cost (distance + uncollected prizes), served and left out, verdict."""
    from rich.console import Console

    status = "feasible" if result.feasible else "INFEASIBLE"
    gtxt = f"  gap {gap:.2f}% (BKS {bks:g})" if gap is not None and bks else ""
    note = "  (interrupted)" if result.interrupted else ""
    served = sum(len(r) for r in result.routes)
    echo(
        f"{instance.name}: cost {round_cost(instance, report.cost)} = distance "
        f"{round_cost(instance, report.route_cost)} + uncollected prizes "
        f"{round_cost(instance, report.uncollected)}  routes {result.num_routes}  "
        f"served {served}, left out {len(report.missing)}  {status}{gtxt}  "
        f"{result.runtime_s:.1f}s  {result.iterations} iterations  router {result.router}"
        f"{note}{extra}",
        Console(),
    )
    if not result.feasible:
        for v in report.violations[:5]:
            echo(f"  - {v}", stderr=True)
