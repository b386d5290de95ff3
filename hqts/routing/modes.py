"""How a routing phase uses a remote sampler: sequential, concurrent or asynchronous (issue #33).

Named here, free of dimod, so that the CLI's choices and the registry import nothing heavy.
"""

from __future__ import annotations

import math
from typing import Literal, get_args

from hqts.base.errors import InputError

__all__ = ["DEFAULT_CONCURRENCY", "ROUTING_MODES", "RoutingMode", "check_mode"]

#: ``sequential``: one route after another, the search waits for each answer (the paper's
#: way). ``concurrent``: every route of the phase that missed the cache is sent at once, and
#: the search waits for all. ``async``: sent at once, and the search runs on while they are
#: pending; answers are applied as they come.
RoutingMode = Literal["sequential", "concurrent", "async"]
ROUTING_MODES: tuple[RoutingMode, ...] = get_args(RoutingMode)

#: Problems in flight at once when ``--leap-concurrency`` is not given. dwave-system's CQM
#: solver properties name no concurrency limit that hqts could read, so this is a fixed,
#: modest number; an account that allows more can raise it.
DEFAULT_CONCURRENCY = 4


def check_mode(
    mode: str | None, remote: bool, concurrency: int | None, budget_s: float | None
) -> RoutingMode:
    """The routing mode to use, ``mode`` or the default for the sampler.

    A remote sampler defaults to ``async``, a local one is always ``sequential``: a local
    router (HiGHS, simulated annealing, classical) keeps a run a function of its seed and
    iteration count, which answers arriving at wall-clock times would break.

    Raises
    ------
    InputError
        For an unknown mode, a mode other than ``sequential``, a concurrency or a budget
        with a local sampler (they would be ignored), a concurrency below 1, or a budget
        that is not a finite number > 0.
    """
    if mode is not None and mode not in ROUTING_MODES:
        raise InputError(f"unknown routing mode {mode!r}; choose from {', '.join(ROUTING_MODES)}")
    if concurrency is not None and (isinstance(concurrency, bool) or int(concurrency) < 1):
        raise InputError(f"--leap-concurrency must be an integer >= 1, got {concurrency!r}")
    if budget_s is not None and not (math.isfinite(budget_s) and budget_s > 0):
        raise InputError(f"--leap-budget must be a finite number of seconds > 0, got {budget_s}")
    if not remote:
        for given, what in ((mode not in (None, "sequential"), f"routing mode {mode!r}"),
                            (concurrency is not None and concurrency != DEFAULT_CONCURRENCY,
                             "--leap-concurrency"),
                            (budget_s is not None, "--leap-budget")):  # fmt: skip
            if given:
                raise InputError(
                    f"{what} is for a remote sampler (leap, leap-sim); a local sampler "
                    "routes one route after another"
                )
        return "sequential"
    return "async" if mode is None else mode  # type: ignore[return-value]
