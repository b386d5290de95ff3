"""Helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hqts.errors import InputError
from hqts.instance import ROUNDINGS


def demo_path() -> Path:
    """The bundled demo instance (made by ``hqts generate``; see README)."""
    from hqts.generator import demo_instance_path

    return demo_instance_path()


def add_rounding(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--rounding",
        choices=ROUNDINGS,
        default="dimacs",
        help="distance convention: dimacs = Euclidean truncated to one decimal (default), "
        "exact = double precision",
    )


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return v


def nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return v


def write_json(path: str | Path, doc: object) -> None:
    try:
        Path(path).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror}", path) from None


def writable(path: str | Path) -> Path:
    """Fail early (before a long run) when an output file cannot be written."""
    p = Path(path)
    if p.is_dir():
        raise InputError("is a directory, expected a file name", p)
    if not p.parent.exists():
        raise InputError(f"folder {str(p.parent)!r} does not exist", p)
    return p
