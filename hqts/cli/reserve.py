"""Time kept back from the search for the output files ``hqts solve`` was asked to write.

``--time-limit`` covers everything, the files included, and some writers are slow: the
HTML report builds one plotly figure per route, ``--plot`` imports matplotlib. So before
the search each requested writer is *rehearsed* on two samples of the instance itself,
its first :data:`SMALL` and :data:`LARGE` customers (:meth:`hqts.model.instance.Instance.subset`,
solved by construction only), into a temporary folder that is then removed:

1. a first, cold write of the small sample pays the one-time costs (imports, templates)
   that the real write would otherwise pay after the search;
2. warm writes of both samples give the cost per customer (routes grow with the customers
   on one instance), and the real write is estimated by a straight line through them,
   ``t(LARGE) + slope * (n - LARGE)`` with the slope at least 0. An instance of at most
   ``LARGE`` customers is rehearsed whole, once: its cold write is the estimate, a
   measurement of the real write with the imports on top.

The search then stops that much earlier. The rehearsal itself runs inside the limit, as
everything does; a writer whose rehearsal fails reserves nothing (the real write reports
its own error).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from hqts.model.instance import Instance

#: Customers of the two rehearsal samples.
SMALL, LARGE = 10, 40

#: Factor on every estimate: on a loaded machine (load 13 on 2 cores) a write took up to
#: 1.5 times its rehearsal's prediction a few seconds later.
SAFETY = 1.5

logger = logging.getLogger(__name__)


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
        The warm rehearsal writes, small and large sample together.
    estimate_s
        The expected time of the real write: the time reserved.
    """

    option: str
    cold_s: float
    warm_s: float
    estimate_s: float


WritersFactory = Callable[..., dict[str, Callable[[Path], None]]]


def rehearse(
    options: Sequence[str],
    suffixes: dict[str, str],
    instance: Instance,
    make_writers: WritersFactory,
    args: argparse.Namespace,
    deadline: float | None = None,
) -> list[WriteEstimate]:
    """Rehearse each writer of ``options`` on two samples of ``instance``; see the module doc.

    Parameters
    ----------
    options
        The output options given, e.g. ``["--json", "--html"]``.
    suffixes
        The file suffix of each option's target (matplotlib picks the format by it).
    instance
        The instance the real run solves.
    make_writers
        :func:`hqts.cli.solve._writers`, called as for the real result.
    args
        The command's arguments (passed on to ``make_writers``).
    deadline
        A ``time.perf_counter()`` value after which no time is left to search: the
        rehearsal stops there (what is left to reserve no longer matters).
    """
    n = instance.num_customers
    # A fleet has no subsets (its vehicles' depots and allowed clients name its nodes), nor
    # have optional visits (groups name nodes): rehearsed whole.
    whole = n <= LARGE or instance.fleet is not None or instance.visits is not None
    sizes = [n] if whole else [SMALL, LARGE]
    if not options or n == 0:
        return []
    with tempfile.TemporaryDirectory(prefix="hqts-rehearsal-") as folder:
        source = Path(folder) / "rehearsal.vrp"  # never written: the writers only name it
        t0 = time.perf_counter()
        samples = [_sample_writers(instance, k, make_writers, args, source) for k in sizes]
        # Checking the answer and building the result document, before any file: at most
        # linear in the customers (the small sample's first call also pays imports).
        prepared = (time.perf_counter() - t0) * max(1.0, n / sizes[-1])
        out = [WriteEstimate("results", 0.0, 0.0, SAFETY * prepared)]
        for option in options:
            if deadline is not None and time.perf_counter() >= deadline:
                break
            if option == "--plot" and not instance.has_coordinates:
                continue  # skipped with a message after the search: nothing to reserve
            target = Path(folder) / f"out{suffixes.get(option, '')}"
            try:
                cold = _timed(samples[0][option], target)
                # A whole small instance: its cold write is the real one plus the imports.
                warm = [_timed(w[option], target) for w in samples] if len(sizes) > 1 else []
            except Exception as exc:  # noqa: BLE001 - the real write reports it
                logger.debug("rehearsal of %s failed: %s", option, exc)
                continue
            if warm:
                slope = max(0.0, (warm[-1] - warm[0]) / (sizes[-1] - sizes[0]))
                estimate = warm[-1] + slope * (n - sizes[-1])
            else:
                estimate = cold
            out.append(WriteEstimate(option, cold, sum(warm), SAFETY * estimate))
    return out


def _sample_writers(
    instance: Instance, k: int, make_writers: WritersFactory, args: argparse.Namespace,
    source: Path,
) -> dict[str, Callable[[Path], None]]:  # fmt: skip
    """The writers of the construction of ``instance``'s first ``k`` customers."""
    from hqts.io.vroom import VroomProblem
    from hqts.pipeline.solver import solve
    from hqts.pipeline.stop import MaxIterations

    sample = instance if k == instance.num_customers else instance.subset(list(range(1, k + 1)))
    result = solve(sample, MaxIterations(0), seed=0)
    problem = VroomProblem.from_instance(sample)
    return make_writers(args, str(source), problem, None, result, result.distance, None, None)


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
        names = ", ".join(e.option for e in reserved if e.option.startswith("--"))
        kept = (f"; {rehearsal:.1f} s of them rehearsing the writers, and {total:.1f} s are "
                f"kept for writing {names}")  # fmt: skip
    return (
        f"hqts: the time limit ({limit:g} s) was too short to search: 0 iterations, the answer is "
        f"the construction ({elapsed:.1f} s went before the search{kept}); give a longer "
        "--time-limit"
    )


__all__ = ["WriteEstimate", "rehearse", "too_short_message"]
