"""VROOM (Vehicle Routing Open-source Optimization Machine) as a CVRPTW baseline, via pyvroom.

The instance goes to :class:`vroom.Input` as integers (:func:`hqts.baselines.integer_data`;
×10, exact, under the DIMACS convention), on one routing profile:

* a *costs* matrix, :attr:`hqts.model.instance.Instance.cost` (distance, or duration when that is
  the objective). With a costs matrix VROOM ignores the vehicles' ``per_hour`` and
  ``per_km`` and minimises that matrix's total, nothing else (no fixed cost per vehicle);
* a *durations* matrix, :attr:`~hqts.model.instance.Instance.duration`, on which the schedule and
  the windows are computed. Both may be asymmetric (row = from);
* one job per customer: location = node, ``default_service`` = service time,
  ``delivery`` = demand, one time window ``[ready, due]`` on the *start* of service, as in
  VROOM's definition;
* ``num_vehicles`` explicit vehicles (at most one per customer): VROOM has no fleet size of
  its own, only the vehicles it is given. Each starts and ends at the depot (location 0),
  carries the capacity and works within the depot's window ``[ready_0, due_0]``, so it is
  back by the depot's due date.

VROOM does not fail on a problem it cannot serve whole: it leaves jobs *unassigned* and
returns the rest. Such an answer is still judged by the checker, which then reports the
missing customers and calls it infeasible; ``info["unassigned"]`` lists them.

VROOM has no random seed and, run without ``timeout``, stops on its own once its local
search from every start has converged; how long that takes depends on the instance and the
exploration level, not on the bench's time limit. ``runtime_s`` is the time it actually took,
so it can be compared with the limit the others had.

References
----------
VROOM, https://github.com/VROOM-Project/vroom (1.15), and its Python binding pyvroom,
https://github.com/VROOM-Project/pyvroom; the problem and answer layouts are in VROOM's
``docs/API.md``.
"""

from __future__ import annotations

import time
from datetime import timedelta
from typing import Any

from hqts.base.errors import SolverUnavailableError
from hqts.baselines import BaselineResult, IntegerData, integer_data, judged
from hqts.model.instance import Instance

#: VROOM's default exploration level, its most thorough (levels run 0 to 5).
EXPLORATION_LEVEL = 5

#: The routing profile all vehicles share (any name: the matrices are given for it).
PROFILE = "car"


def build_input(instance: Instance, data: IntegerData | None = None) -> Any:
    """The :class:`vroom.Input` of an instance.

    Parameters
    ----------
    instance
        The problem (node 0 = depot).
    data
        Its integer form; default :func:`hqts.baselines.integer_data` of ``instance``.

    Raises
    ------
    SolverUnavailableError
        When ``pyvroom`` is not installed.
    """
    vroom = _import_vroom()
    d = integer_data(instance) if data is None else data
    problem = vroom.Input()
    problem.set_durations_matrix(PROFILE, d.duration)
    problem.set_costs_matrix(PROFILE, d.cost)
    depot_window = vroom.TimeWindow(int(d.ready[0]), int(d.due[0]))
    problem.add_vehicle(
        [
            vroom.Vehicle(
                k,
                start=0,
                end=0,
                profile=PROFILE,
                capacity=[d.capacity],
                time_window=depot_window,
            )
            for k in range(d.num_vehicles)
        ]
    )
    problem.add_job(
        [
            vroom.Job(
                i,  # job id = customer number = node index
                location=i,
                default_service=int(d.service[i]),
                delivery=[int(d.demand[i])],
                time_windows=[vroom.TimeWindow(int(d.ready[i]), int(d.due[i]))],
            )
            for i in range(1, instance.num_nodes)
        ]
    )
    return problem


def solve_vroom(
    instance: Instance,
    time_limit_s: float,
    seed: int = 0,
    exploration_level: int = EXPLORATION_LEVEL,
    apply_limit: bool = False,
) -> BaselineResult:
    """Solve a CVRPTW instance with VROOM, on one thread.

    Parameters
    ----------
    instance
        The problem (node 0 = depot).
    time_limit_s
        The bench's limit. By default it is only recorded: VROOM is run as it is meant to
        be, to its own end, and ``runtime_s`` says how long that took. With ``apply_limit``
        it is passed as pyvroom's ``timeout`` (which stops the search at the limit).
    seed
        Recorded only: VROOM has no random seed, and on one thread it repeats exactly.
    exploration_level
        VROOM's ``exploration_level``, 0 to 5 (default :data:`EXPLORATION_LEVEL`): how many
        starting solutions it builds and how deep its local search goes.
    apply_limit
        Stop VROOM at ``time_limit_s`` (pyvroom's ``timeout``).

    Returns
    -------
    BaselineResult
        Distance and feasibility per :func:`hqts.check.evaluation.check_solution`; ``info`` holds
        ``objective`` (VROOM's own total of the cost matrix, unscaled), ``exploration_level``,
        ``threads``, ``timeout_s`` (``None`` when none was set), ``unassigned`` (customers
        VROOM left out), VROOM's own ``computing_ms`` and the integer factors.

    Raises
    ------
    SolverUnavailableError
        When ``pyvroom`` is not installed.
    ValueError
        For an exploration level outside 0..5.
    """
    if not 0 <= int(exploration_level) <= 5:
        raise ValueError(f"exploration_level must be 0..5, got {exploration_level}")
    t0 = time.perf_counter()
    ints = integer_data(instance)
    problem = build_input(instance, ints)
    timeout = timedelta(seconds=time_limit_s) if apply_limit else None
    solution = problem.solve(
        exploration_level=int(exploration_level), nb_threads=1, timeout=timeout
    )
    answer = solution.to_dict()
    runtime = time.perf_counter() - t0
    routes = _routes(answer)
    summary = answer.get("summary", {})
    info: dict[str, Any] = {
        "objective": float(summary.get("cost", 0)) / ints.cost_scale,
        "exploration_level": int(exploration_level),
        "threads": 1,
        "timeout_s": time_limit_s if apply_limit else None,
        "unassigned": sorted(int(u["id"]) for u in answer.get("unassigned", [])),
        "computing_ms": dict(summary.get("computing_times", {})),
        "seed_used": False,
        **ints.info(),
    }
    # A partial answer is still an answer, judged as such: the checker names the customers
    # it misses. Only an answer without a single route counts as none found.
    return judged("vroom", instance, routes or None, runtime, info)


def _routes(answer: dict[str, Any]) -> list[list[int]]:
    """The customers of each non-empty route of VROOM's answer, in visiting order."""
    routes = []
    for route in answer.get("routes", []):
        stops = [int(step["id"]) for step in route.get("steps", []) if step.get("type") == "job"]
        if stops:
            routes.append(stops)
    return routes


def _import_vroom() -> Any:
    try:
        import vroom
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SolverUnavailableError(
            "pyvroom is not installed (pip install 'hqts[baselines]')"
        ) from exc
    return vroom
