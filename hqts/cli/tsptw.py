"""``hqts tsptw``: solve one TSPTW (one route) with any router, then Fix-Route.

The instance is a CVRPTW file (VRPLIB / Solomon; pick the stops with ``--customers`` or
``--from-sol FILE --route K``) or a TSPTW benchmark file (López-Ibáñez & Blum layout, detected
by content; all customers are the stops by default). Exit code 0 when the final route keeps
every time window, 1 when it does not, 2 for bad input or a missing token.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from hqts.base.errors import InputError
from hqts.cli.argtypes import seconds, seed
from hqts.cli.common import (
    add_rounding,
    parse_customers,
    plan_outputs,
    write_json,
    write_outputs,
)
from hqts.cli.text import echo
from hqts.io import SolutionFile
from hqts.model.instance import Instance
from hqts.routing.registry import FALLBACKS, FORMULATIONS, ROUTERS, SAMPLERS


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "tsptw",
        help="solve one route (TSPTW) with a router, then Fix-Route "
        "(exit 0 feasible, 1 not, 2 bad input)",
        description="Order the stops of one route with the chosen router, repair it with "
        "Fix-Route (paper Algorithm 1) and print its schedule.",
    )
    p.add_argument("instance", help="CVRPTW instance (.vrp / Solomon) or TSPTW benchmark file")
    p.add_argument(
        "--customers",
        metavar="C1,C2,...",
        help="the stops, in their starting order (default for TSPTW files: all)",
    )
    p.add_argument(
        "--from-sol", metavar="FILE.sol", help="take the stops from a route of this .sol"
    )
    p.add_argument(
        "--route",
        type=int,
        default=1,
        metavar="K",
        help="which route of --from-sol: the one labelled 'Route #K' (in a file without "
        "labels, the K-th route; default 1)",
    )
    p.add_argument(
        "--router",
        choices=ROUTERS,
        default="classical",
        help="classical (default), cqm, qubo or nl (Leap hybrid NL solver, needs a token)",
    )
    p.add_argument("--formulation", choices=FORMULATIONS, help="cqm model (default tsptw-arrival)")
    p.add_argument(
        "--sampler",
        choices=SAMPLERS,
        help="cqm: highs (default) or leap; qubo: anneal (default) or qpu; nl: nl",
    )
    p.add_argument(
        "--fallback",
        choices=FALLBACKS,
        help="cqm/leap, nl: solve locally (nl: the tsptw-arrival CQM) if Leap is unreachable "
        "(nl: or no token is set); the result says so",
    )
    p.add_argument(
        "--time-limit",
        type=seconds,
        metavar="S",
        help="seconds for the router and Fix-Route together (Fix-Route returns the best "
        "route it has when the time is up)",
    )
    p.add_argument(
        "--seed",
        type=seed,
        default=0,
        help="random seed, an integer >= 0 (default 0); a negative seed is refused (exit 2)",
    )
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    add_rounding(p)
    p.set_defaults(func=run)


def _load(args: argparse.Namespace) -> tuple[Instance, list[int]]:
    from hqts.io import looks_like_tsptw, read_instance, read_solution, read_tsptw

    tsptw = looks_like_tsptw(args.instance)
    instance = read_tsptw(args.instance) if tsptw else read_instance(args.instance, args.rounding)
    n = instance.num_customers
    if args.customers and args.from_sol:
        raise InputError("give --customers or --from-sol, not both")
    if args.customers:
        stops = parse_customers(args.customers)
    elif args.from_sol:
        sol = read_solution(args.from_sol, instance)
        stops = list(_route_of(sol, args.route))
    elif tsptw:
        stops = list(range(1, n + 1))
    else:
        raise InputError("which stops? give --customers C1,C2,... or --from-sol FILE --route K")
    if not stops:
        raise InputError("no stops given")
    bad = [c for c in stops if not 1 <= c <= n]
    if bad:
        raise InputError(f"--customers: {bad} not in 1..{n}")
    if len(set(stops)) != len(stops):
        raise InputError(
            f"--customers: repeated stops {sorted({c for c in stops if stops.count(c) > 1})}"
        )
    return instance, stops


def _route_of(sol: SolutionFile, k: int) -> tuple[int, ...]:
    """The route labelled ``Route #k``; a file without labels counts its route lines."""
    route = sol.route_labelled(k)
    if route is not None:
        return route
    labels = sorted(x for x in sol.labels if x is not None)
    if labels:
        shown = ", ".join(map(str, labels[:10])) + (", ..." if len(labels) > 10 else "")
        raise InputError(f"--route {k}: no 'Route #{k}' line; the file has Route #{shown}",
                         sol.path)  # fmt: skip
    if not 1 <= k <= len(sol.routes):
        raise InputError(f"--route {k}: the file has routes 1..{len(sol.routes)}", sol.path)
    return sol.routes[k - 1]


def run(args: argparse.Namespace) -> int:

    from hqts.check.evaluation import evaluate_route, round_cost
    from hqts.routing.registry import make_router
    from hqts.routing.repair import fix_route

    inputs = [args.instance, *([args.from_sol] if args.from_sol else [])]
    outputs = plan_outputs([("--json", args.json)], inputs=inputs)
    instance, stops = _load(args)
    router = make_router(
        args.router, args.formulation, args.sampler, args.fallback, args.time_limit
    )
    rng = np.random.default_rng(args.seed)
    started = time.perf_counter()
    result = router.route(instance, stops, rng, args.time_limit)
    # --time-limit bounds the command, not only the router: Fix-Route gets what is left and
    # returns the best route it has when it runs out (issue #30, item 13).
    deadline = None if args.time_limit is None else started + args.time_limit
    outcome = fix_route(instance, result.route, stops, deadline=deadline)
    runtime = time.perf_counter() - started
    report = evaluate_route(instance, outcome.route)
    cost = round_cost(instance, report.distance)
    feasible = report.time_feasible

    def write_doc(target: Path) -> None:
        write_json(
            target,
            {
                "instance": instance.name,
                "stops": stops,
                "route": list(outcome.route),
                "distance": cost,
                "feasible": feasible,
                "runtime_s": runtime,
                "router_time_s": result.solve_time_s,
                "router": result.router,
                "formulation": result.formulation,
                "sampler": result.sampler,
                "feasible_before_repair": outcome.feasible_before,
                "repair_step": outcome.step,
                "repair_timed_out": outcome.timed_out,
                "routed": list(result.route),
                "info": _jsonable(result.info),
                "seed": args.seed,
            },
        )

    # The file first, the table after: a closed pipe or a full stdout then loses nothing.
    written = write_outputs([(opt, p, write_doc) for opt, p in outputs.items()])
    _show(instance, stops, result, outcome, report, runtime)
    if not written:
        return 2
    return 0 if feasible else 1


def _show(instance: Instance, stops: list[int], result: Any, outcome: Any, report: Any,
          runtime: float) -> None:  # fmt: skip
    """Print the route, its schedule table and the verdict."""
    from rich.console import Console
    from rich.table import Table

    from hqts.check.evaluation import round_cost

    cost = round_cost(instance, report.distance)
    feasible = report.time_feasible
    out = Console(highlight=False)
    label = result.router + "".join(f"/{x}" for x in (result.formulation, result.sampler) if x)
    if result.info.get("fallback_used"):
        label += f" (fell back from {result.info.get('requested_sampler')})"
    echo(f"{instance.name}: {len(stops)} stops, router {label}", out)
    out.print(
        f"router {result.solve_time_s:.3f}s, status {result.info.get('status', '-')}, "
        f"feasible before repair: {'yes' if outcome.feasible_before else 'no'}, "
        f"repair: {outcome.step}" + (" (stopped at the time limit)" if outcome.timed_out else "")
    )
    table = Table(box=None, pad_edge=False, show_edge=False)
    for col in ("stop", "ready", "due", "arrival", "wait", "start", "late"):
        table.add_column(col, justify="right")
    for s in report.stops:
        table.add_row(
            str(s.customer) if s.customer else "depot",
            f"{instance.ready[s.customer]:g}", f"{instance.due[s.customer]:g}",
            f"{s.arrival:.1f}", f"{s.wait:.1f}", f"{s.start:.1f}",
            f"{s.lateness:.1f}" if s.lateness > 0 else "",
        )  # fmt: skip
    out.print(table)
    out.print(f"route {' '.join(map(str, outcome.route))}")
    out.print(f"distance {cost}  feasible {'yes' if feasible else 'NO'}  time {runtime:.3f}s")


def _jsonable(info: dict[str, object]) -> dict[str, object]:
    """Router info with anything JSON cannot hold turned into a string."""
    out: dict[str, object] = {}
    for k, v in info.items():
        if v is None or isinstance(v, bool | int | float | str):
            out[k] = v
        elif isinstance(v, np.generic):
            out[k] = v.item()
        else:
            out[k] = str(v)
    return out
