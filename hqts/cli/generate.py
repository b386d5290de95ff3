"""``hqts generate``: write a random Solomon-style instance (and its feasible plan)."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from hqts.cli.common import plan_outputs, seed_value, write_outputs
from hqts.evaluation import check_solution, round_cost
from hqts.generator import KINDS, WINDOWS, generate_instance
from hqts.instance import ROUNDINGS
from hqts.io import write_instance, write_solution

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
    p.add_argument(
        "--seed",
        type=seed_value,
        default=0,
        help="random seed, an integer >= 0 (default 0); a negative seed is refused (exit 2)",
    )
    p.add_argument("--name", default=None, help="instance NAME (default HQTS-<K><N>-s<seed>)")
    p.add_argument(
        "--rounding", choices=ROUNDINGS, default="dimacs", help="distances for the plan's Cost"
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT.vrp", help="instance file")
    p.add_argument("--plan", default=None, metavar="OUT.sol", help="also write the plan")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Generate, write, and report; returns the exit code."""
    # Both files are checked before either is written: a bad --plan path must not leave
    # an instance without its plan.
    outputs = plan_outputs([("--output", args.output), ("--plan", args.plan)])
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

    def write_plan(target: Path) -> None:
        report = check_solution(generated.instance, generated.plan)
        cost = round_cost(generated.instance, report.distance)
        write_solution(target, generated.plan, cost)
        logger.info("wrote %s (%d routes, cost %g)", target, len(generated.plan), cost)

    writers = {"--output": lambda target: write_instance(target, generated.instance),
               "--plan": write_plan}  # fmt: skip
    if not write_outputs([(opt, p, writers[opt]) for opt, p in outputs.items()]):
        return 2
    return 0
