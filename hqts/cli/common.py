"""Helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from hqts.base import jsonio
from hqts.base.atomic import check_writable
from hqts.base.errors import InputError, Terminated


def demo_path() -> Path:
    """The bundled demo instance (made by ``hqts generate``; see README)."""
    from hqts.model.generator import demo_instance_path

    return demo_instance_path()


def add_rounding(p: argparse.ArgumentParser) -> None:
    """``--rounding`` for commands that read a CVRPTW/CVRP instance: ``auto`` by default.

    ``auto`` follows the file's benchmark set (:func:`hqts.io.read_instance`): DIMACS for a
    CVRPTW, nearest integer for a VRPLIB ``TYPE : CVRP`` (CVRPLIB X); an explicit matrix is
    taken as given.
    """
    from hqts.io.instance import READ_ROUNDINGS

    p.add_argument(
        "--rounding",
        choices=READ_ROUNDINGS,
        default="auto",
        help="distances from coordinates: auto = the file's convention (default: dimacs for "
        "CVRPTW, round for TYPE : CVRP), dimacs = truncated to one decimal, exact = double "
        "precision, round = nearest integer; explicit matrices are taken as given",
    )


def add_objective(p: argparse.ArgumentParser) -> None:
    """``--objective``: minimise (or judge) total distance or total travel time."""
    p.add_argument(
        "--objective",
        choices=("distance", "duration"),
        help="total distance or total travel time (default: the instance's own; distance, "
        "unless a VROOM problem says otherwise)",
    )


def with_objective(problem: Any, objective: str | None) -> Any:
    """``problem`` (a :class:`hqts.io.vroom.VroomProblem`) with ``objective``, if one is given."""
    import dataclasses

    if not objective or objective == problem.instance.objective:
        return problem
    instance = dataclasses.replace(problem.instance, objective=objective)
    return dataclasses.replace(problem, instance=instance)


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return v


def bks_value(text: str) -> str:
    """``--bks``: a path, or a best-known distance that is finite and > 0."""
    try:
        v = float(text)
    except ValueError:
        return text  # a .sol file; read later, with line-numbered errors
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return text


def nonneg_int(text: str) -> int:
    """An integer >= 0 (``--iterations``, ``--seed``: numpy's generators take no negative seed)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return v


seed_value = nonneg_int


def parse_customers(text: str) -> list[int]:
    """``--customers 5,3,7``: the customer numbers, in order.

    Raises
    ------
    InputError
        When a token is not an integer.
    """
    try:
        return [int(t) for t in text.replace(" ", "").split(",") if t]
    except ValueError:
        raise InputError(f"--customers {text!r}: expected integers like 5,3,7") from None


def write_json(path: str | Path, doc: object) -> None:
    """Write ``doc`` as strict JSON (no NaN/Infinity), atomically; see :mod:`hqts.base.jsonio`.

    Raises
    ------
    InputError
        When the file cannot be written (the previous file, if any, is kept).
    """
    try:
        jsonio.write_json(path, doc)
    except OSError as exc:
        raise InputError(f"cannot write ({exc.strerror or exc})", path) from None


def writable(path: str | Path, option: str | None = None) -> Path:
    """Fail early (before a long run) when an output file cannot be written.

    Raises
    ------
    InputError
        Naming the file, the option and why (see :func:`hqts.base.atomic.check_writable`).
    """
    p = Path(path)
    problem = check_writable(p)
    if problem is not None:
        raise InputError(f"cannot write: {problem}", p, None, option)
    return p


def plan_outputs(
    outputs: Sequence[tuple[str, str | Path | None]], inputs: Sequence[str | Path] = ()
) -> dict[str, Path]:
    """Check, before any work, every output file a command was asked to write.

    Parameters
    ----------
    outputs
        ``(option, path)`` pairs, e.g. ``("--sol", args.sol)``; a ``None`` path is skipped.
    inputs
        Files the command reads (the instance): an output must not replace one of them.

    Returns
    -------
    dict
        Option to path, for the outputs that were given.

    Raises
    ------
    InputError
        When a path cannot be written, or two options name the same file (the second write
        would destroy the first).
    """
    planned: dict[str, Path] = {}
    seen: dict[str, str] = {}
    read = {os.path.realpath(p) for p in inputs}
    for option, path in outputs:
        if path is None or str(path) == "":
            continue
        p = Path(path)
        key = os.path.realpath(p)
        if key in seen:
            raise InputError(f"{seen[key]} and {option} name the same file", p)
        if key in read:
            raise InputError("is an input of this command; writing it would destroy it", p,
                             None, option)  # fmt: skip
        seen[key] = option
        writable(p, option)
        planned[option] = p
    return planned


def write_outputs(writers: Sequence[tuple[str, Path, Callable[[Path], object]]]) -> bool:
    """Write every output; one that fails does not stop the others.

    Parameters
    ----------
    writers
        ``(option, path, write)`` triples; ``write(path)`` writes one file and raises
        :class:`OSError` (or :class:`~hqts.base.errors.InputError`) when it cannot.

    Returns
    -------
    bool
        True when every file was written. Each failure printed one line
        ``hqts: FILE: OPTION: cannot write (reason)`` on stderr.
    """
    ok = True
    for option, path, write in writers:
        try:
            write(path)
        except OSError as exc:
            reason = exc.strerror or str(exc)
            print(f"hqts: {InputError(f'cannot write ({reason})', path, None, option)}",
                  file=sys.stderr)  # fmt: skip
            ok = False
        except InputError as exc:
            print(f"hqts: {exc}", file=sys.stderr)
            ok = False
    return ok


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`~hqts.base.errors.Terminated` (a KeyboardInterrupt).

    Batch schedulers and ``timeout`` end a job with SIGTERM, whose default kills the process
    on the spot and loses the run. As a KeyboardInterrupt it ends the search as Ctrl-C does:
    the best solution is still reported and written. Outside the main thread (where no
    handler can be set) the block runs unchanged.
    """

    def handler(signum: int, frame: object) -> None:
        raise Terminated(signum)

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def format_gap(gap: float) -> str:
    """A gap in percent with two decimals, never ``-0.00`` (a tie with the BKS is 0.00)."""
    # round() first, then + 0.0: -0.0 + 0.0 is +0.0, and -0.004 rounds to -0.0.
    return f"{round(gap, 2) + 0.0:.2f}"
