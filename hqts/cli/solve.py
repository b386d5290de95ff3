"""``hqts solve``: solve one CVRPTW instance with the HQTS pipeline."""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hqts.check.evaluation import check_solution, round_cost
from hqts.cli.argtypes import count, nonneg_count, seconds, seed
from hqts.cli.common import (
    add_objective,
    add_rounding,
    bks_value,
    demo_path,
    format_gap,
    plan_outputs,
    terminate_as_interrupt,
    with_objective,
    write_json,
    write_outputs,
)
from hqts.cli.leap_options import add_leap_options, leap_router_options
from hqts.cli.text import echo
from hqts.io import read_solution, write_solution
from hqts.io.bks import find_bks, gap_pct
from hqts.model.routes import Routes
from hqts.pipeline.result import result_to_dict
from hqts.pipeline.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement
from hqts.routing.registry import FORMULATIONS as FORMULATION_CHOICES
from hqts.routing.registry import ROUTERS as ROUTER_CHOICES
from hqts.routing.registry import SAMPLERS as SAMPLER_CHOICES

if TYPE_CHECKING:
    from hqts.cli.reserve import WriteEstimate

logger = logging.getLogger(__name__)

#: Time limit when no stopping option is given: the demo answers in a few seconds.
DEFAULT_TIME_LIMIT = 5.0

#: A warm-up longer than this compiled the kernels (about 40 s) and is not charged to the
#: time limit; a shorter one loaded them from numba's cache (0.4-2 s measured on a busy
#: 2-core machine) and is, so that the command still returns within the limit.
COMPILED_AFTER_S = 5.0

#: Seconds of the time limit kept for what follows the search: results and exit.
EXIT_MARGIN_S = 0.5


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "solve",
        help="solve a CVRPTW instance (default: the bundled demo instance)",
        description="Solve a CVRPTW instance (VRPLIB or Solomon .txt) with HQTS. A real fleet "
        "(several depots, vehicle types) is solved when the installed search solves fleets, "
        "every output then naming each route's vehicle (--sol vehicle-aligned); else it is "
        "refused with one line, exit 2. Optional visits (PCVRPTW prizes, GVRP groups, "
        "several windows per client) are solved: the cost is distance + uncollected prizes, "
        "and --sol lists the clients left out (Unserved).",
    )
    p.add_argument("instance", nargs="?", help="instance file (default: bundled demo)")
    p.add_argument(
        "--time-limit",
        type=seconds,
        metavar="S",
        help=f"wall-clock seconds for everything (default {DEFAULT_TIME_LIMIT:g} when no "
        "other stopping option is given)",
    )
    p.add_argument("--iterations", type=nonneg_count, metavar="N", help="stop after N iterations")
    p.add_argument(
        "--no-improvement",
        type=nonneg_count,
        metavar="N",
        help="stop after N iterations without a better solution",
    )
    p.add_argument(
        "--seed",
        type=seed,
        default=0,
        help="random seed, an integer >= 0 (default 0); a negative seed is refused (exit 2)",
    )
    p.add_argument(
        "--initial",
        metavar="FILE.sol",
        help="warm start from this solution (a fleet's: vehicle-aligned, Route #k = vehicle k)",
    )
    p.add_argument(
        "--bks",
        type=bks_value,
        metavar="VALUE|FILE.sol",
        help="best-known distance for the gap: a finite number > 0, or a .sol with a Cost line",
    )
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    p.add_argument("--sol", metavar="FILE", help="write the best solution as a VRPLIB .sol")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="write a PNG of the routes (skipped, with a message, without coordinates)",
    )
    p.add_argument(
        "--vroom-json",
        metavar="FILE",
        help="write the best solution in VROOM's output layout (steps with arrival, waiting, "
        "load; a VROOM problem's job and vehicle ids)",
    )
    p.add_argument(
        "--html",
        metavar="FILE.html",
        help="write an HTML report: map, timelines, tables (needs hqts[report])",
    )
    p.add_argument(
        "--router",
        choices=ROUTER_CHOICES,
        default="classical",
        help="routing-phase router (default classical)",
    )
    p.add_argument(
        "--formulation",
        choices=FORMULATION_CHOICES,
        help="CQM model for --router cqm (default tsptw-arrival)",
    )
    p.add_argument(
        "--sampler",
        choices=SAMPLER_CHOICES,
        help="solver of the router's model: highs|leap for cqm (leap-sim: a latency double "
        "of Leap for measurements, marked SIMULATED), anneal|qpu for qubo",
    )
    p.add_argument(
        "--fallback",
        choices=("highs",),
        help="with --sampler leap: solve locally when the cloud cannot be reached",
    )
    add_leap_options(p)
    p.add_argument(
        "--workers",
        type=count,
        default=1,
        metavar="N",
        help="search with N processes that exchange their best solutions every "
        "4000 iterations (for the crossover); the answer is a function of the seed, N and "
        "--iterations (per worker). 1 (default) is the single-process search. Classical "
        "router, no fleets, no --no-improvement",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="run the --workers searches on this Dask cluster (default N: one per cluster "
        "worker); a worker lost mid-run is reported, and the others finish the run",
    )
    p.add_argument("--quiet", action="store_true", help="no progress line")
    add_rounding(p)
    add_objective(p)
    p.set_defaults(func=run)


def _parallel(args: argparse.Namespace) -> bool:
    """Whether ``--workers``/``--scheduler`` ask for the parallel search."""
    return getattr(args, "workers", 1) != 1 or getattr(args, "scheduler", None) is not None


def _time_limit(args: argparse.Namespace) -> float | None:
    """``--time-limit``, or the default one when no stopping option is given."""
    if args.time_limit is None and args.iterations is None and args.no_improvement is None:
        return DEFAULT_TIME_LIMIT
    return args.time_limit  # type: ignore[no-any-return]


def _stop(args: argparse.Namespace, started_at: float, reserve_s: float = 0.0):  # type: ignore[no-untyped-def]
    criteria: list = []  # type: ignore[type-arg]
    limit = _time_limit(args)
    if limit is not None:
        # Leave a margin for checking the results and building the JSON document (0.1-0.3
        # s at 5,000 customers) and for the interpreter's exit (about 0.35 s measured,
        # mostly numba's teardown), plus what the requested files are expected to take
        # (``reserve_s``, see hqts.cli.reserve), so that the command returns within the limit.
        budget = max(0.0, limit - EXIT_MARGIN_S - reserve_s)
        criteria.append(MaxRuntime(budget, started_at=started_at))
    if args.iterations is not None:
        criteria.append(MaxIterations(args.iterations))
    if args.no_improvement is not None:
        criteria.append(NoImprovement(args.no_improvement))
    return criteria[0] if len(criteria) == 1 else MultipleCriteria(criteria)


def _make_router(args: argparse.Namespace, time_limit: float | None):  # type: ignore[no-untyped-def]
    leap_given = any(v is not None for v in leap_router_options(args).values())
    if (
        args.router == "classical"
        and args.formulation is None
        and args.sampler is None
        and args.fallback is None  # else make_router refuses it, as it refuses --sampler
    ):
        if leap_given:
            from hqts.base.errors import InputError

            raise InputError(
                "--leap-mode, --leap-concurrency, --leap-budget and --sim-latency are for "
                "--router cqm with --sampler leap or leap-sim"
            )
        from hqts.routing.classical import ClassicalRouter

        return ClassicalRouter()
    from hqts.routing.registry import make_router

    if args.sampler in ("leap", "qpu") or (args.router == "nl" and args.fallback is None):
        # Fail before the search, not at the first routing call minutes later.
        from hqts.cqm.samplers.cloud import require_token

        require_token()
    return make_router(
        router=args.router,
        formulation=args.formulation,
        sampler=args.sampler,
        fallback=args.fallback,
        time_limit_s=time_limit,
        **leap_router_options(args),
    )


def run(args: argparse.Namespace) -> int:
    """``hqts solve``: SIGTERM (a batch scheduler, ``timeout``) ends the search as Ctrl-C does."""
    with terminate_as_interrupt():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    started = getattr(args, "started_at", None) or time.perf_counter()
    from rich.console import Console

    from hqts.cli.solve_fleet import check_solvable, solver_accepts_fleet
    from hqts.io.instance import load_problem
    from hqts.pipeline.solver import solve

    console = Console(stderr=True)
    path = args.instance or str(demo_path())
    outputs = _plan_outputs(args, path)
    # VRPLIB, Solomon or a VROOM JSON problem, told by content; a VROOM problem keeps its
    # job and vehicle ids for --vroom-json. Read before the kernels are compiled, so that a
    # bad file is reported at once, not after the one-time compile. A fleet is read only
    # when the installed solve solves fleets; else it is refused, naming its field.
    # Optional visits (prizes, groups; a VROOM job of several windows as copies) are read too.
    problem = load_problem(path, rounding=args.rounding, fleet=solver_accepts_fleet(), visits=None)
    if problem.instance.fleet is not None:
        check_solvable(args, problem.instance, path)
    problem = with_objective(problem, args.objective)
    parallel = _parallel(args)
    if parallel:
        from hqts.cli.solve_workers import refuse_unsupported

        refuse_unsupported(args, problem.instance, path)
    # The router too: an option that does nothing (--fallback with the classical router) or
    # a missing token is refused before the compile, not after it.
    router = _make_router(args, None)
    try:
        started += _warm_up(console, problem.instance.fleet is not None, _visits(problem))
        early = False
    except KeyboardInterrupt:
        early = True  # Ctrl-C while compiling: return the start, as a later Ctrl-C would
    instance = problem.instance
    bks = find_bks(path, args.bks)
    estimates = [] if early else _rehearse(args, outputs, instance, started)
    reserve = sum(e.estimate_s for e in estimates)
    stop = MaxIterations(0) if early else _stop(args, started, reserve)
    initial = _warm_start(args.initial, problem, console) if args.initial else None
    live, callback = _live_line(args, console, instance, bks)
    try:
        if parallel:
            from hqts.cli.solve_workers import solve_parallel

            result = solve_parallel(args, instance, stop, router, initial, callback)
        else:
            result = solve(
                instance, stop, seed=args.seed, router=router, initial=initial, progress=callback
            )
    except ValueError as exc:
        from hqts.cli.solve_fleet import as_refusal

        raise as_refusal(exc, path) from None
    finally:
        if live is not None:
            live.stop()
    if early:
        result = dataclasses.replace(result, interrupted=True)
    limit = _time_limit(args)
    if limit is not None and not early and not result.interrupted and result.iterations == 0 \
            and args.iterations != 0:  # fmt: skip
        from hqts.cli.reserve import too_short_message

        print(too_short_message(limit, time.perf_counter() - started, estimates), file=sys.stderr)
    distance = round_cost(instance, result.distance)
    fleet = None if _visits(problem) else _fleet_report(instance, result)
    if _visits(problem):
        from hqts.cli.solve_visits import visits_gap

        gap = visits_gap(instance, distance, bks) if result.feasible else None
    elif fleet is None:
        gap = gap_pct(distance, bks) if result.feasible else None
    else:
        from hqts.cli.solve_fleet import fleet_gap

        gap = fleet_gap(instance, fleet, bks)
    # The files come first, the summary after: a closed pipe or a full stdout
    # (``| head -c1``, ``> /dev/full``) then loses no file.
    t_write = time.perf_counter()
    writers = _writers(args, path, problem, router, result, distance, gap, bks)
    written = write_outputs([(opt, p, writers[opt]) for opt, p in outputs.items()])
    if estimates:
        logger.info(
            "results and files took %.2f s; %.2f s were kept for them",
            time.perf_counter() - t_write, sum(e.estimate_s for e in estimates))  # fmt: skip
    if result.parallel is not None:
        from hqts.cli.solve_workers import report_lost

        report_lost(result)
    if _visits(problem):
        from hqts.cli.leap_options import leap_summary
        from hqts.cli.solve_visits import print_summary as print_visits
        from hqts.cli.solve_visits import visits_report

        report = visits_report(instance, result)
        print_visits(instance, result, report, gap, bks, leap_summary(router))
    elif fleet is None:
        _print_summary(result, instance.name, distance, gap, bks, instance.objective, router)
    else:
        from hqts.cli.leap_options import leap_summary
        from hqts.cli.solve_fleet import print_summary

        print_summary(instance, result, fleet, gap, bks, leap_summary(router))
    if not written:
        return 2
    return 0 if result.feasible else 1


def _plan_outputs(args: argparse.Namespace, path: str) -> dict[str, Path]:
    """Check every output before the run, so that a long solve is never lost to a typo in
    a path (or to two options naming the same file)."""
    outputs = plan_outputs(
        [
            ("--json", args.json),
            ("--sol", args.sol),
            ("--plot", args.plot),
            ("--html", args.html),
            ("--vroom-json", args.vroom_json),
        ],  # fmt: skip
        inputs=_inputs(args, path),
    )
    if "--plot" in outputs:
        from hqts.io.plot import plot_format

        plot_format(outputs["--plot"])
    if "--html" in outputs:
        from hqts.report.page import require_plotly

        require_plotly()
    return outputs


def _rehearse(
    args: argparse.Namespace, outputs: dict[str, Path], instance: Any, started: float
) -> list[WriteEstimate]:
    """Under a time limit, rehearse the requested writers (:mod:`hqts.cli.reserve`) to
    know how much of the limit to keep for them."""
    limit = _time_limit(args)
    if limit is None or not outputs:
        return []
    if time.perf_counter() - started >= limit - EXIT_MARGIN_S:
        return []  # no time is left to search: a rehearsal would only make the run longer
    from hqts.cli.reserve import rehearse

    suffixes = {opt: p.suffix for opt, p in outputs.items()}
    deadline = started + limit - EXIT_MARGIN_S
    estimates = rehearse(list(outputs), suffixes, instance, _writers, args, deadline)
    for e in estimates:
        logger.info(
            "%s: rehearsed in %.2f s cold, %.2f s warm; %.2f s kept for it",
            e.option, e.cold_s, e.warm_s, e.estimate_s)  # fmt: skip
    return estimates


def _inputs(args: argparse.Namespace, path: str) -> list[str | Path]:
    """Every file the run reads: the instance, ``--initial``, and the best-known solution
    (``--bks FILE`` or the ``.sol`` beside the instance that :func:`find_bks` reads)."""
    from hqts.io.bks import bks_path

    files: list[str | Path] = [path]
    if args.initial:
        files.append(args.initial)
    if args.bks is None:
        files.append(bks_path(path))
    else:
        try:
            float(args.bks)
        except ValueError:
            files.append(args.bks)
    return files


def _visits(problem: Any) -> bool:
    """Whether the instance has optional visits (prizes, groups, several windows)."""
    from hqts.cli.solve_visits import has_visits

    return has_visits(problem.instance)


def _warm_up(console: Any, fleet: bool = False, visits: bool = False) -> float:
    """Compile or load the kernels; return the seconds not to count against the limit."""
    from hqts.pipeline.warmup import warmup

    compile_s = warmup(fleet or visits)
    if visits:
        from hqts.pipeline.warmup_visits import warmup_visits

        compile_s += warmup_visits()
    if compile_s <= COMPILED_AFTER_S:
        return 0.0
    # A one-time cost after installation; later runs load the kernels from the cache.
    console.print(
        f"compiled the search kernels in {compile_s:.1f} s (once after installation; "
        "not counted in the time limit)",
        highlight=False,
    )
    return compile_s


def _warm_start(path: str, problem: Any, console: Any) -> Routes:
    """The routes of ``--initial`` (a ``.sol`` or a VROOM answer), saying whether they are
    feasible (and why not). On a fleet instance, the vehicle-aligned routes: one per
    vehicle, empties included (:func:`hqts.cli.solve_fleet.warm_start`)."""
    from hqts.io.vroom import is_json_answer, read_vroom_solution

    instance = problem.instance
    if instance.fleet is not None:
        from hqts.cli.solve_fleet import warm_start

        return tuple(warm_start(path, problem, console))
    if is_json_answer(path):
        sol = read_vroom_solution(path, problem)
    else:
        sol = read_solution(path, instance)
    report = check_solution(instance, sol.routes)
    if report.feasible:
        echo(
            f"warm start: feasible, distance {round_cost(instance, report.distance)}, "
            f"{report.num_routes} routes",
            console,
        )
    else:
        echo(f"warm start {path} is infeasible; repairing it:", console)
        for v in report.violations:
            echo(f"  - {v}", console)
    return sol.routes


def _live_line(
    args: argparse.Namespace, console: Any, instance: Any, bks: float | None
) -> tuple[Any, Any]:
    """On a terminal, a live line (iteration, time, best, gap, routes) and its callback."""
    if args.quiet or not console.is_terminal:
        return None, None
    from rich.live import Live
    from rich.text import Text

    from hqts.pipeline.solver import Progress

    live = Live(Text("starting..."), console=console, refresh_per_second=8, transient=True)
    live.start()

    def callback(p: Progress) -> None:
        shown = round_cost(instance, p.best_distance) if p.feasible else None
        best = f"{shown}" if shown is not None else "none feasible yet"
        gap = gap_pct(shown, bks) if shown is not None else None
        gtxt = f"  gap {format_gap(gap)}%" if gap is not None else ""
        live.update(
            Text(
                f"iter {p.iteration:>8}  {p.elapsed_s:6.1f}s  best {best}{gtxt}"
                f"  routes {p.num_routes}"
            )
        )

    return live, callback


def _print_summary(
    result: Any,
    name: str,
    distance: float,
    gap: float | None,
    bks: float | None,
    objective: str = "distance",
    router: Any = None,
) -> None:
    from rich.console import Console

    from hqts.cli.leap_options import leap_summary

    status = "feasible" if result.feasible else "INFEASIBLE"
    gtxt = f"  gap {format_gap(gap)}% (BKS {bks:g})" if gap is not None and bks else ""
    note = "  (interrupted)" if result.interrupted else ""
    if getattr(result, "parallel", None) is not None:
        from hqts.cli.solve_workers import summary_note

        note = summary_note(result) + note
    echo(
        f"{name}: {objective} {distance}  "
        f"routes {result.num_routes}  {status}{gtxt}  "
        f"{result.runtime_s:.1f}s  {result.iterations} iterations  router {result.router}{note}"
        f"{leap_summary(router)}",
        Console(),
    )


def _fleet_report(instance: Any, result: Any) -> Any:
    """The fleet checker's report of a fleet result, or ``None`` on today's CVRPTW.

    Raises
    ------
    HQTSError
        A fleet result that does not say which vehicle drives each route.
    """
    if instance.fleet is None:
        return None
    from hqts.pipeline.result_fleet import fleet_report

    if len(result.vehicles) != len(result.routes):
        from hqts.base.errors import HQTSError

        raise HQTSError(
            f"solve returned {len(result.routes)} routes of a fleet instance but "
            f"{len(result.vehicles)} vehicles (Result.vehicles)"
        )
    return fleet_report(instance, result)


def _result_doc(
    args: argparse.Namespace,
    path: str,
    problem: Any,
    router: Any,
    result: Any,
    gap: float | None,
    bks: float | None,
) -> dict[str, object]:
    """The ``--json`` document (also what ``--html`` draws)."""
    from hqts.routing.usage import leap_report, sampler_report

    instance = problem.instance
    run_facts: dict[str, object] = {
        "rounding": instance.rounding,
        "source": str(path),
        "time_limit_s": args.time_limit,
        "formulation": getattr(router, "formulation", None),
        # What ran, not what was asked for: a fallback is counted and explained.
        **sampler_report(router, result.stats.calls),
        **leap_report(router),
    }
    if instance.visits is not None and not instance.visits.is_trivial:
        from hqts.check.evaluation import schedules
        from hqts.cli.solve_visits import doc_fields, visits_report

        extra: dict[str, object] = {
            **doc_fields(instance, visits_report(instance, result)),
            **run_facts,
        }
        extra["schedules"] = schedules(instance, result.routes)
    elif instance.fleet is None:
        totals = check_solution(instance, result.routes)
        extra = {
            # "distance" is the total distance, "cost" what was minimised (the same number
            # unless the objective is duration).
            "objective": instance.objective,
            "cost": round(result.distance, 6),
            "distance": round(totals.distance, 6),
            "duration": round(totals.duration, 6),
            **run_facts,
        }
        from hqts.check.evaluation import schedules

        extra["schedules"] = schedules(instance, result.routes)
    else:
        # The costs, per route and in parts, and the schedules come from the fleet checker
        # (result_to_dict with the instance: hqts.pipeline.result_fleet.fleet_fields).
        extra = {"objective": "cost", **run_facts}
    from hqts.io.vroom import is_json

    if is_json(path):
        # A VROOM problem: the routes again, by job id (``routes`` are node numbers).
        d = problem.num_depots
        extra["job_routes"] = [[problem.job_ids[c - d] for c in r] for r in result.routes]
    return result_to_dict(result, bks, gap, extra, instance)


def _writers(
    args: argparse.Namespace,
    path: str,
    problem: Any,
    router: Any,
    result: Any,
    distance: float,
    gap: float | None,
    bks: float | None,
) -> dict[str, Callable[[Path], None]]:
    """One writer per output option; each writes its file atomically."""
    instance = problem.instance
    doc = _result_doc(args, path, problem, router, result, gap, bks)

    def write_sol(target: Path) -> None:
        if instance.visits is not None and not instance.visits.is_trivial:
            from hqts.cli.solve_visits import write_sol as write_visits_sol

            write_visits_sol(target, instance, result, distance)
            return
        if instance.fleet is not None:
            from hqts.cli.solve_fleet import write_sol as write_fleet_sol

            write_fleet_sol(target, instance, result, distance)
            return
        write_solution(target, result.routes, distance)

    def write_doc(target: Path) -> None:
        write_json(target, doc)

    def write_html(target: Path) -> None:
        from hqts.report import write_solve_html

        write_solve_html(target, doc, instance)

    def write_vroom(target: Path) -> None:
        from hqts.io.vroom import vroom_solution

        if instance.fleet is not None:
            from hqts.cli.solve_fleet import vroom_answer

            write_json(target, vroom_answer(problem, _fleet_report(instance, result), result))
            return
        answer = vroom_solution(problem, result.routes, result.feasible)
        answer["summary"]["computing_times"] = {"solving": round(1000 * result.runtime_s)}
        write_json(target, answer)

    def write_plot(target: Path) -> None:
        from hqts.io.plot import plot_routes

        if not instance.has_coordinates:
            # Not a failure: the other outputs are written and the exit code is the verdict's.
            echo(f"hqts: {target}: --plot: skipped: {instance.name} has no coordinates "
                 "(only matrices), so there is no map to draw", stderr=True)  # fmt: skip
            return

        title = f"{instance.name}: distance {distance}, {result.num_routes} routes"
        if gap is not None and bks:
            title += f", gap {format_gap(gap)}% to BKS {bks:g}"
        if not result.feasible:
            title += " (INFEASIBLE)"
        plot_routes(instance, result.routes, target, title)

    return {"--sol": write_sol, "--json": write_doc, "--plot": write_plot, "--html": write_html,
            "--vroom-json": write_vroom}  # fmt: skip
