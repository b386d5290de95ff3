"""Time kept back from the search for the output files ``hqts solve`` was asked to write.

``--time-limit`` covers everything, the files included, and some writers are slow: the
HTML report builds one plotly figure per route, ``--plot`` imports matplotlib. So before
the search each requested writer is *rehearsed* on the warm-up's tiny instance (12
customers), into a temporary folder that is then removed:

1. a first, cold write pays the one-time costs (imports, templates) that the real write
   would otherwise pay after the search;
2. a second, warm write measures what is left, which grows with the instance: every writer
   does work per stop (a row, a marker, a schedule entry), so the real write is estimated
   as the warm time scaled by ``customers / 12``.

The search then stops that much earlier. The estimate overstates the fixed part of a write
(it is scaled too), so the limit errs on the side of holding. The rehearsal itself runs
inside the limit, as everything does.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

#: Customers of the rehearsal instance (:func:`hqts.cli.warmup._tiny`).
REHEARSAL_CUSTOMERS = 12


@dataclasses.dataclass(frozen=True)
class WriteEstimate:
    """What one writer is expected to take after the search.

    Attributes
    ----------
    option
        The output option (``--html``, ...).
    cold_s
        The first rehearsal write (imports and other one-time costs included).
    warm_s
        The second rehearsal write, at 12 customers.
    estimate_s
        ``warm_s`` scaled to the instance's customers: the time reserved.
    """

    option: str
    cold_s: float
    warm_s: float
    estimate_s: float


WritersFactory = Callable[..., dict[str, Callable[[Path], None]]]


def rehearse(
    options: Sequence[str],
    suffixes: dict[str, str],
    num_customers: int,
    make_writers: WritersFactory,
    args: argparse.Namespace,
) -> list[WriteEstimate]:
    """Rehearse each writer of ``options`` twice on the tiny instance; see the module doc.

    Parameters
    ----------
    options
        The output options given, e.g. ``["--json", "--html"]``.
    suffixes
        The file suffix of each option's target (matplotlib picks the format by it).
    num_customers
        Customers of the instance the real run solves.
    make_writers
        :func:`hqts.cli.solve._writers`, called as for the real result.
    args
        The command's arguments (passed on to ``make_writers``).
    """
    if not options:
        return []
    from hqts.cli.warmup import _tiny
    from hqts.io.vroom import VroomProblem
    from hqts.solver import solve
    from hqts.stop import MaxIterations

    tiny = _tiny()
    result = solve(tiny, MaxIterations(0), seed=0)
    problem = VroomProblem.from_instance(tiny)
    scale = max(1.0, num_customers / REHEARSAL_CUSTOMERS)
    out: list[WriteEstimate] = []
    with tempfile.TemporaryDirectory(prefix="hqts-rehearsal-") as folder:
        source = Path(folder) / "rehearsal.vrp"  # never written: the writers only name it
        writers = make_writers(args, str(source), problem, None, result, result.distance,
                               None, None)  # fmt: skip
        for option in options:
            target = Path(folder) / f"out{suffixes.get(option, '')}"
            cold = _timed(writers[option], target)
            warm = _timed(writers[option], target)
            out.append(WriteEstimate(option, cold, warm, warm * scale))
    return out


def _timed(write: Callable[[Path], None], target: Path) -> float:
    t0 = time.perf_counter()
    write(target)
    return time.perf_counter() - t0


def too_short_message(limit: float, elapsed: float, reserved: Sequence[WriteEstimate]) -> str:
    """The stderr line for a time limit that left no time to search."""
    kept = ""
    if reserved:
        rehearsal = sum(e.cold_s + e.warm_s for e in reserved)
        total = sum(e.estimate_s for e in reserved)
        names = ", ".join(e.option for e in reserved)
        kept = (f"; {rehearsal:.1f} s of them rehearsing the writers, and {total:.1f} s are "
                f"kept for writing {names}")  # fmt: skip
    return (
        f"hqts: --time-limit {limit:g} was too short to search: 0 iterations, the answer is "
        f"the construction ({elapsed:.1f} s went before the search{kept}); give a longer "
        "--time-limit"
    )


__all__ = ["WriteEstimate", "rehearse", "too_short_message"]
