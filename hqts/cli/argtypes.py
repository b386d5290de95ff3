"""Validated ``argparse`` types, shared by every sub-command.

Each refuses a bad value while the command line is parsed: argparse then prints one
``hqts SUB: error: argument --OPT: ...`` line and exits with code 2, before any file is read
or written. The bounds are those that every consumer can take:

* :func:`seconds`: finite, > 0 and at most :data:`MAX_SECONDS`. ``inf`` or ``1e10`` reached
  ``threading``'s and ``subprocess``'s waits, which raise :class:`OverflowError` past
  ``threading.TIMEOUT_MAX`` (about 9.2e9 s); the bench's kill timeout is twice the limit.
* :func:`seed`: an integer in ``0 .. MAX_SEED``: numpy takes no negative seed, and PyVRP's
  and OR-Tools' seeds are 32-bit.
* :func:`count` (>= 1) and :func:`nonneg_count` (>= 0): integers.
* :func:`seed_list`: ``--seeds 1,2,3`` or ``1-5``, each a :func:`seed`, at most
  :data:`MAX_SEEDS` of them.
* :func:`positive_number`: a finite number > 0 (a capacity).
"""

from __future__ import annotations

import argparse
import math
import re

__all__ = [
    "MAX_SECONDS",
    "MAX_SEED",
    "MAX_SEEDS",
    "count",
    "nonneg_count",
    "positive_number",
    "seconds",
    "seed",
    "seed_list",
]

#: Longest time limit or timeout taken: 10 million seconds, about 116 days.
MAX_SECONDS = 1e7

#: Largest seed: every solver's seed is at least a 32-bit unsigned integer.
MAX_SEED = 2**32 - 1

#: Most seeds one ``--seeds`` may name (``1-1000000000`` would be a billion runs).
MAX_SEEDS = 10_000


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _integer(text: str) -> int:
    # ASCII digits only: int() also takes "２" and "1_0".
    if not re.fullmatch(r"\s*[+-]?[0-9]+\s*", text, re.ASCII):
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer")
    return int(text)


def seconds(text: str) -> float:
    """A duration in seconds: finite, > 0, at most :data:`MAX_SECONDS`."""
    value = _number(text)
    if not (math.isfinite(value) and 0 < value <= MAX_SECONDS):
        raise argparse.ArgumentTypeError(
            f"{text!r} must be a number of seconds > 0 and at most {MAX_SECONDS:.0e}"
        )
    return value


def positive_number(text: str) -> float:
    """A finite number > 0."""
    value = _number(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def count(text: str) -> int:
    """An integer >= 1."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def nonneg_count(text: str) -> int:
    """An integer >= 0."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def seed(text: str) -> int:
    """A seed: an integer in ``0 .. MAX_SEED``."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0 (a seed is in 0..2^32-1)")
    if value > MAX_SEED:
        raise argparse.ArgumentTypeError(f"{text!r} must be at most {MAX_SEED} (2^32 - 1)")
    return value


def seed_list(text: str) -> list[int]:
    """``"1,2,3"``, ``"1-5"`` or a mix (``"1-3,7"``): distinct seeds, in order.

    A range is ``a-b`` with ``a <= b``; ``-5`` is not a range but a negative seed, refused.
    """
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        m = re.fullmatch(r"([0-9]+)\s*-\s*([0-9]+)", part, re.ASCII)
        if m is None:
            out.append(seed(part))
            continue
        a, b = seed(m.group(1)), seed(m.group(2))
        if a > b:
            raise argparse.ArgumentTypeError(f"range {part!r} is empty (write {b}-{a})")
        if b - a + 1 > MAX_SEEDS:
            raise argparse.ArgumentTypeError(f"range {part!r} has more than {MAX_SEEDS} seeds")
        out.extend(range(a, b + 1))
        if len(out) > MAX_SEEDS:
            break
    out = list(dict.fromkeys(out))
    if not out:
        raise argparse.ArgumentTypeError("no seeds given")
    if len(out) > MAX_SEEDS:
        raise argparse.ArgumentTypeError(f"more than {MAX_SEEDS} seeds")
    return out
