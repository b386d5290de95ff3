"""``hqts generate``: write a random Solomon-style instance (and its feasible plan)."""

from __future__ import annotations

import argparse
import logging

import numpy as np

from hqts.errors import InputError
from hqts.evaluation import check_solution, round_cost
from hqts.generator import KINDS, WINDOWS, generate_instance
from hqts.instance import ROUNDINGS
from hqts.instance_io import write_instance
from hqts.solution import write_solution

logger = logging.getLogger(__name__)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value >= 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``generate`` sub-command."""
    p = subparsers.add_parser(
        "generate",
        help="generate a feasible random CVRPTW instance",
        description=(
            "Generate a Solomon-style CVRPTW instance whose time windows are built around a "
            "feasible plan, and write it as VRPLIB (optionally the plan as a .sol file)."
        ),
    )
    p.add_argument(
        "--customers", type=_positive_int, required=True, metavar="N", help="number of customers"
    )
    p.add_argument("--kind", choices=KINDS, default="mixed", help="customer layout (mixed)")
    p.add_argument("--windows", choices=WINDOWS, default="tight", help="window width (tight)")
    p.add_argument("--capacity", type=_positive_float, default=200.0, help="vehicle capacity")
    p.add_argument("--seed", type=int, default=0, help="random seed (0)")
    p.add_argument("--name", default=None, help="instance NAME (default HQTS-<K><N>-s<seed>)")
    p.add_argument(
        "--rounding", choices=ROUNDINGS, default="dimacs", help="distances for the plan's Cost"
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT.vrp", help="instance file")
    p.add_argument("--plan", default=None, metavar="OUT.sol", help="also write the plan")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Generate, write, and report; returns the exit code."""
    letter = {"random": "R", "clustered": "C", "mixed": "M"}[args.kind]
    name = args.name or f"HQTS-{letter}{args.customers}-s{args.seed}"
    generated = generate_instance(
        args.customers,
        kind=args.kind,
        windows=args.windows,
        capacity=args.capacity,
        rng=np.random.default_rng(args.seed),
        name=name,
        rounding=args.rounding,
    )
    try:
        write_instance(args.output, generated.instance)
        logger.info("wrote %s", args.output)
        if args.plan:
            report = check_solution(generated.instance, generated.plan)
            cost = round_cost(generated.instance, report.distance)
            write_solution(args.plan, generated.plan, cost)
            logger.info("wrote %s (%d routes, cost %g)", args.plan, len(generated.plan), cost)
    except OSError as exc:
        raise InputError(f"cannot write ({exc.strerror or exc})", exc.filename) from None
    return 0
