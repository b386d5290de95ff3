"""Best-known solutions and gaps: one lookup and one gap formula for ``solve`` and ``bench``.

The best-known solution (BKS) of ``X.vrp`` is the ``X.sol`` beside it: its ``Cost`` line,
or, when it has none, the distance of its routes as the checker computes it under the
DIMACS convention.
"""

from __future__ import annotations

import math
from pathlib import Path

from hqts.base.errors import InputError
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
    return _sibling_bks(Path(instance_path))


def bks_path(instance_path: str | Path) -> Path:
    """Where the best-known solution of an instance is looked for: ``X.sol`` beside ``X``."""
    return Path(instance_path).with_suffix(".sol")


def _sibling_bks(instance_path: Path) -> float | None:
    """The BKS from the ``.sol`` beside the instance; ``None`` when absent or unreadable."""
    from hqts.check.evaluation import check_solution, round_cost
    from hqts.io import read_instance

    sibling = bks_path(instance_path)
    if not sibling.is_file():
        return None
    try:
        sol = read_solution(sibling)
        if sol.cost is not None:
            return float(sol.cost)
        instance = read_instance(instance_path, "dimacs")
        report = check_solution(instance, sol.routes)
    except InputError:
        return None
    return round_cost(instance, report.cost) if report.feasible else None


def gap_pct(distance: float | None, bks: float | None) -> float | None:
    """``100 (distance - BKS) / BKS``, or ``None`` when either is unknown (or not finite)."""
    if distance is None or not math.isfinite(distance):
        return None
    if bks is None or not (math.isfinite(bks) and bks > 0):
        return None
    return 100.0 * (distance - bks) / bks
