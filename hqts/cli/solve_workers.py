"""``hqts solve --workers N`` and ``--scheduler ADDRESS``: the parallel search's options.

The search itself is :mod:`hqts.pipeline.workers`. This module refuses, before the kernels
are compiled, what the parallel search does not support (one line, exit 2), runs it, and
says in the summary and on stderr how many workers ran and whether one was lost.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Sequence
from typing import Any

from hqts.base.errors import InputError
from hqts.cli.text import echo
from hqts.model.instance import Instance
from hqts.pipeline.result import Result

#: Most local worker processes taken: a typo (``--workers 1000``) must not start a thousand.
MAX_LOCAL_WORKERS = max(64, os.cpu_count() or 1)


def refuse_unsupported(args: argparse.Namespace, instance: Instance, path: str) -> None:
    """Refuse ``--workers``/``--scheduler`` with what the parallel search does not honour.

    Raises
    ------
    InputError
        A fleet instance, a router other than the classical one, ``--no-improvement``, or
        more local workers than :data:`MAX_LOCAL_WORKERS`.
    """
    option = "--workers" if args.scheduler is None else "--scheduler"
    if instance.fleet is not None:
        raise InputError(
            "a fleet instance is searched in one process only; drop the option", path, None, option
        )
    from hqts.cli.solve_visits import has_visits

    if has_visits(instance):
        raise InputError(
            "optional visits (prizes, groups, several windows) are searched in one process "
            "only; drop the option",
            path, None, option,
        )  # fmt: skip
    if args.router != "classical" or args.sampler or args.formulation or args.fallback:
        raise InputError(
            "the parallel search routes with the classical router only; drop --router, "
            "--sampler, --formulation and --fallback, or the option",
            None, None, option,
        )  # fmt: skip
    if args.no_improvement is not None:
        raise InputError(
            "the parallel search stops on --time-limit or --iterations only, not "
            "--no-improvement",
            None, None, option,
        )  # fmt: skip
    if args.scheduler is None and args.workers > MAX_LOCAL_WORKERS:
        raise InputError(
            f"at most {MAX_LOCAL_WORKERS} local worker processes, got {args.workers}; "
            "use --scheduler for more",
            None, None, "--workers",
        )  # fmt: skip


def solve_parallel(
    args: argparse.Namespace,
    instance: Instance,
    stop: Any,
    router: Any,
    initial: Sequence[Sequence[int]] | None,
    progress: Any,
) -> Result:
    """Run :func:`hqts.pipeline.workers.solve_parallel` with the command's options."""
    from hqts.pipeline.workers import solve_parallel as run

    workers = None if (args.scheduler is not None and args.workers == 1) else args.workers
    try:
        return run(instance, stop, args.seed, workers, args.scheduler, router, initial, progress)
    except ValueError as exc:  # what unsupported() says, should a check above miss it
        raise InputError(str(exc), None, None, "--workers") from None


def summary_note(result: Result) -> str:
    """``  workers 2`` (``  workers 2 (1 lost)``) for the summary line."""
    par = result.parallel
    if par is None:
        return ""
    where = f" on {par.scheduler}" if par.scheduler else ""
    lost = f" ({len(par.lost)} lost)" if par.lost else ""
    return f"  workers {par.workers}{where}{lost}"


def report_lost(result: Result) -> None:
    """One stderr line per lost worker: which, why, and what the answer is made of."""
    par = result.parallel
    if par is None:
        return
    for i, why in sorted(par.lost.items()):
        seen = par.best_distances[i] if i < len(par.best_distances) else math.inf
        last = f"its last report ({seen:g}) still counted" if math.isfinite(seen) else (
            "it reported no feasible solution"
        )  # fmt: skip
        echo(
            f"hqts: lost worker {i} of {par.workers}: {why}; the others finished the run, {last}",
            stderr=True,
        )
