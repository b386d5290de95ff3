"""Best-known solutions and gaps."""

from __future__ import annotations

import math
from pathlib import Path

from hqts.errors import InputError
from hqts.io import read_solution


def find_bks(instance_path: str | Path | None, bks: str | float | None = None) -> float | None:
    """The best-known distance for an instance.

    Parameters
    ----------
    instance_path
        The instance file; a ``.sol`` with the same stem beside it supplies the BKS.
    bks
        An explicit value, or the path of a ``.sol`` file, which wins over the sibling file.

    Returns
    -------
    float or None
        ``None`` when unknown.
    """
    if bks is not None:
        try:
            value = float(bks)
        except (TypeError, ValueError):
            sol = read_solution(str(bks))
            if sol.cost is None:
                raise InputError(
                    "has no 'Cost' line to use as best-known value", str(bks)
                ) from None
            if not sol.cost > 0:
                raise InputError(
                    f"Cost {sol.cost:g} cannot be a best-known distance (must be > 0)", str(bks)
                ) from None
            return sol.cost
        # A gap to NaN, infinity, zero or a negative "distance" means nothing.
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{bks!r} must be a finite number > 0", None, None, "--bks")
        return value
    if instance_path is None:
        return None
    sibling = Path(instance_path).with_suffix(".sol")
    if sibling.is_file():
        try:
            return read_solution(sibling).cost
        except InputError:
            return None
    return None


def gap_pct(distance: float, bks: float | None) -> float | None:
    """``100 (distance - BKS) / BKS``, or ``None`` when the BKS is unknown."""
    if bks is None or not (math.isfinite(bks) and bks > 0):
        return None
    return 100.0 * (distance - bks) / bks
