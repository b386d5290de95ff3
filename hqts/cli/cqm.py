"""``hqts cqm``: work with the models themselves (``hqts cqm export`` writes an LP file)."""

from __future__ import annotations

import argparse

from hqts.base.atomic import atomic_path
from hqts.base.errors import InputError
from hqts.cli.common import add_rounding, parse_customers, writable


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    from hqts.routing.registry import MODELS

    p = sub.add_parser(
        "cqm",
        help="build the CQM models (export to an LP file)",
        description="Build the CQM models of paper §III.",
    )
    cmds = p.add_subparsers(dest="cqm_command", metavar="ACTION", required=True)
    e = cmds.add_parser(
        "export",
        help="write a model as a CPLEX-LP file, for inspection",
        description="Write the model of one route (tsptw-*) or of a small CVRPTW (cvrptw) as "
        "an LP file (dimod.lp.dump); every variable and constraint keeps its label.",
    )
    e.add_argument("instance", help="CVRPTW instance or TSPTW benchmark file")
    e.add_argument("--customers", metavar="C1,C2,...", help="the stops / customers")
    e.add_argument(
        "--first", type=int, metavar="N", help="the customers 1..N (instead of --customers)"
    )
    e.add_argument(
        "--formulation",
        choices=MODELS,
        default="tsptw-arrival",
        help="model (default tsptw-arrival)",
    )
    e.add_argument(
        "--num-vehicles",
        type=int,
        metavar="K",
        help="cvrptw: vehicles (default min(fleet, customers))",
    )
    e.add_argument("-o", "--output", required=True, metavar="FILE.lp", help="the LP file to write")
    add_rounding(e)
    e.set_defaults(func=run_export)


def run_export(args: argparse.Namespace) -> int:
    import dimod

    from hqts.cqm.models import build_cvrptw_cqm, build_tsptw_cqm
    from hqts.io import looks_like_tsptw, read_instance, read_tsptw

    out = writable(args.output, "--output")
    tsptw = looks_like_tsptw(args.instance)
    instance = read_tsptw(args.instance) if tsptw else read_instance(args.instance, args.rounding)
    n = instance.num_customers
    if args.customers and args.first is not None:
        raise InputError("give --customers or --first, not both")
    if args.customers:
        stops = parse_customers(args.customers)
    elif args.first is not None:
        if not 1 <= args.first <= n:
            raise InputError(f"--first {args.first}: expected 1..{n}")
        stops = list(range(1, args.first + 1))
    elif tsptw:
        stops = list(range(1, n + 1))
    else:
        raise InputError("which customers? give --customers C1,C2,... or --first N")
    if args.formulation == "cvrptw":
        cqm = build_cvrptw_cqm(instance, stops, args.num_vehicles)
    else:
        cqm = build_tsptw_cqm(instance, stops, args.formulation)
    try:
        # Atomically: a failed write (a full disk) keeps the previous file whole.
        with atomic_path(out) as tmp, tmp.open("w", encoding="utf-8") as fh:
            dimod.lp.dump(cqm, fh)
    except OSError as exc:
        raise InputError(f"cannot write ({exc.strerror or exc})", out, None, "--output") from None
    print(
        f"wrote {out}: {args.formulation}, {len(stops)} customers, "
        f"{len(cqm.variables)} variables, {len(cqm.constraints)} constraints"
    )
    return 0
