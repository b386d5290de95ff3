"""Bench runs on real fleets (issue 28, item 5): every answer re-checked, gaps in the BKS's units.

A fleet instance (``read_instance(path, fleet=True)`` gives it a
:class:`~hqts.model.fleet.Fleet`: PyVRP's VRPLIB dialect of ``../shared/instances/{mdvrptw,
hfvrp,sdvrptw}``, or a VROOM JSON fleet) is run by

* ``hqts``: the public :func:`hqts.pipeline.solver.solve`, whose :attr:`Result.vehicles
  <hqts.pipeline.result.Result.vehicles>` says which vehicle drives each route (a ``solve``
  without a fleet search returns none: the row is an error, the sweep goes on);
* ``pyvrp``, ``ortools``, ``vroom``: :mod:`hqts.baselines.fleet`.

Every answer is judged by :func:`hqts.check.fleet.check_fleet_solution`, vehicle-aligned; an
answer it finds infeasible is reported infeasible, with no gap. The gap is computed in the
units of the instance's best-known solution (:func:`bks_of`): the ``.sol``'s ``Cost`` line is
either in PyVRP's units (``round_func="exact"``: x 1000, the instance's own) or, for 29 of the
hfvrp files, in Pessoa et al.'s (costs / 100, unrounded distances;
:func:`hqts.check.fleet.source_cost`), and the answer's cost is taken in the same units.

Families of the summary (:func:`fleet_family`): ``MDVRPTW``, the five HFVRP kinds ``HVRP``,
``HD``, ``FSMFD``, ``FSMF``, ``FSMD`` (from the file name), ``SDVRPTW``, ``VROOM``.
"""

from __future__ import annotations

import json
import logging
import math
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hqts.io.bks import bks_path, gap_pct
from hqts.model.instance import Instance

if TYPE_CHECKING:
    from hqts.check.fleet import FleetCheckReport
    from hqts.experiments.runs import RunRow, RunSpec

logger = logging.getLogger(__name__)

#: The HFVRP kinds of Pessoa et al. (2018), as the file names end (``X101-FSMFD``).
HFVRP_KINDS = ("HVRP", "HD", "FSMFD", "FSMF", "FSMD")

#: Family rows of the fleet summary, in order.
FLEET_FAMILIES = ("MDVRPTW", *HFVRP_KINDS, "SDVRPTW", "VROOM")


def fleet_family(name: str, instance: Instance) -> str:
    """The summary family of a fleet instance: its ``TYPE``, or the HFVRP kind of its name."""
    fleet = instance.fleet
    kind = (fleet.kind if fleet is not None else "") or "FLEET"
    if kind == "HFVRP":
        suffix = Path(name).stem.rsplit("-", 1)[-1].upper()
        return suffix if suffix in HFVRP_KINDS else kind
    return kind


@dataclass(frozen=True)
class FleetBKS:
    """The best-known cost of an instance and its units.

    Attributes
    ----------
    cost
        The ``.sol``'s ``Cost`` line (``None``: no ``.sol`` or no Cost line).
    units
        ``"pyvrp"`` (the instance's units, ``Fleet.scale``), ``"source"`` (the source
        paper's, :func:`hqts.check.fleet.source_cost`) or ``"instance"`` when there is no BKS.
    routes
        Vehicles the BKS uses.
    """

    cost: float | None
    units: str
    routes: int | None = None


def bks_of(path: str | Path, instance: Instance) -> FleetBKS:
    """The BKS beside ``path``, its units found by recomputing its routes' cost
    (:func:`hqts.check.fleet.cost_line_agrees`): a Cost line that matches neither is taken
    in the instance's units, with a warning."""
    from hqts.check.fleet import check_fleet_solution, cost_line_agrees
    from hqts.io import read_solution
    from hqts.io.solution_fleet import vehicle_routes

    sol_path = bks_path(path)
    if not sol_path.is_file():
        return FleetBKS(None, "instance")
    sol = read_solution(sol_path, instance)
    if sol.cost is None:
        return FleetBKS(None, "instance")
    report = check_fleet_solution(instance, vehicle_routes(sol, instance))
    units = cost_line_agrees(instance, report, sol.cost)
    if units is None:
        logger.warning("%s: Cost %g is not the cost of its routes (%g)", sol_path, sol.cost,
                       report.cost)  # fmt: skip
        units = "pyvrp"
    return FleetBKS(float(sol.cost), units, report.num_routes)


def cost_in(units: str, instance: Instance, report: FleetCheckReport) -> float:
    """The answer's cost in ``units`` (see :class:`FleetBKS`)."""
    if units == "source":
        from hqts.check.fleet import source_cost

        src = source_cost(instance, report)
        assert src is not None, "source units need an instance with source units"
        return src
    return float(report.cost)


def on_vehicles(
    output: tuple[list[list[int]] | None, float, dict[str, Any]], instance: Instance
) -> tuple[list[tuple[int, ...]], float, dict[str, Any]]:
    """hqts's run on a fleet (:func:`hqts.experiments.runs.execute` passes its ``hqts``
    solver's output): its routes placed on the vehicles of ``Result.vehicles``
    (``info["vehicles"]``).

    Raises
    ------
    RuntimeError
        When ``solve`` gave no vehicle per route (a ``solve`` without a fleet search).
    """
    routes, runtime, info = output
    vehicles = info.pop("vehicles", None)
    routes = routes or []
    fleet = instance.fleet
    assert fleet is not None
    if not vehicles or len(vehicles) != len(routes):
        raise RuntimeError(
            "hqts.solve gave no vehicle per route (Result.vehicles is empty): this hqts "
            "has no fleet search, its routes cannot be put on the fleet's vehicles"
        )
    aligned: list[tuple[int, ...]] = [()] * fleet.num_vehicles
    for v, r in zip(vehicles, routes, strict=True):
        aligned[int(v)] = tuple(int(c) for c in r)
    return aligned, runtime, info


def solve_fleet(
    spec: RunSpec, instance: Instance
) -> tuple[list[tuple[int, ...]] | None, float, dict[str, Any]]:
    """The solver of ``spec`` on a fleet: hqts, or a fleet baseline of
    :mod:`hqts.baselines.fleet` (``path`` = the instance file, which PyVRP and VROOM read)."""
    if spec.solver == "hqts":
        raise ValueError("hqts's run on a fleet is given by the caller (hqts.experiments.runs)")
    from hqts.baselines.fleet import get_fleet_baseline

    ans = get_fleet_baseline(spec.solver)(instance, spec.time_limit, spec.seed, path=spec.instance)
    return (list(ans.routes) if ans.found else None), ans.runtime_s, dict(ans.info)


#: What runs a spec on a fleet: ``(spec, instance) -> (vehicle-aligned routes or None,
#: seconds, info)``.
FleetRun = Callable[
    ["RunSpec", Instance], tuple[list[tuple[int, ...]] | None, float, dict[str, Any]]
]


def execute_fleet(
    spec: RunSpec, instance: Instance, row: RunRow, t0: float, run: FleetRun | None = None
) -> RunRow:
    """Run ``spec`` on the fleet ``instance`` and judge the answer (module docstring).

    The row's ``distance`` and ``bks`` are in the BKS's units (``info["units"]``), its
    ``routes`` the vehicles used, its ``solution`` the non-empty routes with
    ``info["vehicles"]`` the vehicle (0-based) of each; ``info`` also holds the cost in the
    instance's units and its parts (fixed, distance, duration) and the family. ``run``
    replaces the solver of ``spec`` (default: :func:`solve_fleet`), e.g. to judge a given
    answer as the bench judges any.
    """
    from hqts.check.fleet import check_fleet_solution

    family = fleet_family(spec.name, instance)
    try:
        bks = bks_of(spec.instance, instance)
    except Exception as exc:  # noqa: BLE001 - a bad .sol must not stop the run
        logger.warning("%s: cannot read the BKS: %s", spec.name, exc)
        bks = FleetBKS(None, "instance")
    row.bks = bks.cost
    base: dict[str, Any] = {"family": family, "units": bks.units, "bks_routes": bks.routes}
    try:
        routes, runtime, info = (run or solve_fleet)(spec, instance)
    except Exception as exc:  # noqa: BLE001 - recorded in the row, the sweep goes on
        row.runtime_s = time.perf_counter() - t0
        row.error = f"{type(exc).__name__}: {exc}".replace("\n", " ")[:500]
        row.info = json.dumps(base, separators=(",", ":"))
        logger.debug("run %s failed:\n%s", spec, traceback.format_exc())
        return row
    row.runtime_s = runtime
    # A fleet's history is in the instance's units, its BKS maybe in others: the anytime
    # columns stay "not recorded" (hqts.experiments.anytime).
    info.pop("anytime_trace", None)
    if routes is None:
        row.error = "no solution found"
        row.info = json.dumps({**info, **base}, default=str, separators=(",", ":"))
        return row
    report = check_fleet_solution(instance, routes)
    cost = cost_in(bks.units, instance, report) if bks.units != "instance" else report.cost
    used = [k for k, r in enumerate(routes) if r]
    row.distance = cost
    row.routes = len(used)
    row.feasible = report.feasible
    row.solution = "|".join(" ".join(map(str, r)) for r in routes if r)  # as format_solution
    row.gap_pct = gap_pct(cost, bks.cost) if report.feasible else None
    parts = {
        "cost": report.cost,
        "fixed_cost": report.fixed_cost,
        "distance_cost": report.distance_cost,
        "duration_cost": report.duration_cost,
    }
    extra: dict[str, Any] = {**base, "vehicles": used}
    extra["instance_units"] = {k: _num(v) for k, v in parts.items()}
    if report.violations:
        extra["violations"] = list(report.violations[:5])
    row.info = json.dumps({**info, **extra}, default=str, separators=(",", ":"))
    return row


def _num(value: float) -> float | int:
    v = float(value)
    return int(v) if math.isfinite(v) and v.is_integer() else v
