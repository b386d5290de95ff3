"""PyVRP on an instance with optional visits (issue 29): prizes (PCVRPTW) and groups (GVRP).

``pyvrp.read`` of the very VRPLIB file, with the ``round_func`` of its ``TYPE``
(:data:`PYVRP_VISITS_ROUNDING`: the units of the shared best-known solutions), then
``pyvrp.solve``. The answer is judged again by hqts's checker
(:func:`hqts.check.visits.check_visits_solution`) on hqts's reading of the file: cost and
verdict are the checker's, PyVRP's own figure is kept in ``info``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hqts.base.errors import SolverUnavailableError
from hqts.baselines.fleet import ModelDoesNotFit, file_type
from hqts.check.visits import VisitsCheckReport, check_visits_solution
from hqts.model.instance import Instance

#: ``round_func`` per VRPLIB ``TYPE`` (``../shared/instances/README.md``).
PYVRP_VISITS_ROUNDING = {"PCVRPTW": "dimacs", "GVRP": "round"}


@dataclass(frozen=True)
class VisitsAnswer:
    """A baseline's answer on an instance with visits, as the checker judges it.

    Attributes
    ----------
    solver
        ``"pyvrp"``.
    routes
        Client nodes per route (no depot); ``()`` when nothing was found.
    report
        The checker's report (``None``: nothing found).
    runtime_s
        Wall-clock seconds, reading included.
    info
        PyVRP's own cost (``pyvrp_cost``, its units), feasibility, iterations, rounding.
    """

    solver: str
    routes: tuple[tuple[int, ...], ...]
    report: VisitsCheckReport | None
    runtime_s: float
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return self.report is not None and self.report.feasible


def solve_pyvrp_visits(
    instance: Instance, time_limit_s: float, seed: int = 0, path: str | Path | None = None
) -> VisitsAnswer:
    """Solve the file ``path`` (read by hqts as ``instance``, with visits) with PyVRP.

    Raises
    ------
    ModelDoesNotFit
        For a file PyVRP does not read this way (no path, a VROOM problem, several depots).
    SolverUnavailableError
        When ``pyvrp`` is not installed.
    """
    if path is None or str(path).lower().endswith(".json"):
        raise ModelDoesNotFit("PyVRP's visits baseline reads the VRPLIB file itself")
    if instance.num_depots != 1:
        raise ModelDoesNotFit("PyVRP's visits baseline maps clients of one depot only")
    try:
        import pyvrp
        from pyvrp.stop import MaxRuntime
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SolverUnavailableError(
            "PyVRP is not installed (pip install 'hqts[baselines]')"
        ) from exc
    t0 = time.perf_counter()
    rounding = PYVRP_VISITS_ROUNDING.get(file_type(path) or "", "dimacs")
    data = pyvrp.read(str(path), round_func=rounding)
    left = max(0.001, time_limit_s - (time.perf_counter() - t0))
    res = pyvrp.solve(data, MaxRuntime(left), seed=int(seed), display=False)
    best = res.best
    info: dict[str, Any] = {
        "round_func": rounding,
        "pyvrp_cost": int(best.distance_cost() + best.uncollected_prizes()),
        "pyvrp_feasible": bool(best.is_feasible()),
        "iterations": int(res.num_iterations),
    }
    # Client activity k is client k, node k + 1 (the depot is node 0).
    routes = tuple(
        tuple(int(a.idx) + 1 for a in route if a.type == pyvrp.ActivityType.CLIENT)
        for route in best.routes()
    )
    report = check_visits_solution(instance, routes)
    return VisitsAnswer("pyvrp", routes, report, time.perf_counter() - t0, info)
