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


def bks_value(text: str) -> str:
    """``--bks``: a path, or a best-known distance that is finite and > 0."""
    try:
        v = float(text)
    except ValueError:
        return text  # a .sol file; read later, with line-numbered errors
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return text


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


def file_identity(path: str | Path) -> set[object]:
    """What makes two paths one file: the resolved path and, for an existing file, its
    device and inode (so that symbolic links, ``..`` and hard links all compare equal)."""
    keys: set[object] = {os.path.realpath(path)}
    with contextlib.suppress(OSError, ValueError):
        st = os.stat(path)
        keys.add((st.st_dev, st.st_ino))
    return keys


def refuse_inputs(
    outputs: Sequence[tuple[str, str | Path | None]], inputs: Sequence[str | Path | None]
) -> None:
    """Refuse an output that is one of the command's input files.

    Every command that writes files calls this (through :func:`plan_outputs`) before any
    work, so that an output never replaces what the run read: the instance, a ``--bks`` or
    ``--initial`` solution, the best-known ``.sol`` found beside the instance, a result
    JSON, a bench's instances.

    Raises
    ------
    InputError
        ``FILE: OPTION: is an input of this command (INPUT); writing it would destroy it``.
    """
    read: dict[object, Path] = {}
    for src in inputs:
        # Only a file that exists is read (the .sol beside an instance may be absent).
        if src is not None and str(src) != "" and os.path.exists(src):
            for key in file_identity(src):
                read.setdefault(key, Path(src))
    for option, path in outputs:
        if path is None or str(path) == "":
            continue
        hit = next((read[k] for k in file_identity(path) if k in read), None)
        if hit is not None:
            same = "" if os.path.realpath(hit) == os.path.realpath(path) else f" ({hit})"
            raise InputError(f"is an input of this command{same}; writing it would destroy it",
                             path, None, option)  # fmt: skip


def output_folder(path: str | Path, option: str = "--out") -> Path:
    """Create the output folder ``path`` (and its parents) now, before any run.

    Raises
    ------
    InputError
        When ``path`` is a file, or cannot be created or written (``/proc/x``, read-only),
        naming the folder and the option.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError("is a file; give a folder (it is created if needed)", p, None, option)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder ({exc.strerror or exc})", p, None,
                         option) from None  # fmt: skip
    if not os.access(p, os.W_OK | os.X_OK):
        raise InputError("cannot write in this folder (permission denied)", p, None, option)
    return p


def plan_outputs(
    outputs: Sequence[tuple[str, str | Path | None]], inputs: Sequence[str | Path | None] = ()
) -> dict[str, Path]:
    """Check, before any work, every output file a command was asked to write.

    Parameters
    ----------
    outputs
        ``(option, path)`` pairs, e.g. ``("--sol", args.sol)``; a ``None`` path is skipped.
    inputs
        Files the command reads: an output must not replace one of them, whether named by
        the same path, through a symbolic link or as a hard link (:func:`refuse_inputs`).

    Returns
    -------
    dict
        Option to path, for the outputs that were given.

    Raises
    ------
    InputError
        When a path cannot be written, is an input, or two options name the same file (the
        second write would destroy the first).
    """
    refuse_inputs(outputs, inputs)
    planned: dict[str, Path] = {}
    seen: dict[object, str] = {}
    for option, path in outputs:
        if path is None or str(path) == "":
            continue
        p = Path(path)
        keys = file_identity(p)
        twin = next((seen[k] for k in keys if k in seen), None)
        if twin is not None:
            raise InputError(f"{twin} and {option} name the same file", p)
        seen.update(dict.fromkeys(keys, option))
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
    """A gap for the terminal: :func:`hqts.io.bks.format_gap`."""
    from hqts.io.bks import format_gap as gap_text

    return gap_text(gap)
