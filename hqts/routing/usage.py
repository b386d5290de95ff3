"""What ran in a run's routing phase: sampler calls, fallbacks, kept routes (issue #12).

Kept apart from :mod:`hqts.routing.cqm_router` so that reporting a classical run does not
import dimod and the CQM code (about 0.13 s, spent after the search and counted in the
time limit).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

#: Sampler names whose answers are simulated (the Leap latency double): every report marks
#: them "(SIMULATED)", so that none is ever read as a quantum result.
SIMULATED: tuple[str, ...] = ("leap-sim",)

__all__ = ["SamplerUsage", "leap_report", "requested_sampler", "sampler_report"]


@dataclass
class SamplerUsage:
    """What a router's sampler calls did, since the router was made (issue #12, item 7).

    Attributes
    ----------
    ran
        Calls per sampler that actually solved the model.
    fallback_calls
        Calls solved by the fallback because the requested sampler could not be reached.
    kept_calls
        Calls where nothing could run before the deadline: the route was kept as sent.
    reasons
        The distinct reasons of the fallbacks and kept routes, in order of first occurrence.
    """

    ran: dict[str, int] = field(default_factory=dict)
    fallback_calls: int = 0
    kept_calls: int = 0
    reasons: list[str] = field(default_factory=list)

    def record(
        self, ran: str | None, fallback_reason: str | None = None, kept_reason: str | None = None
    ) -> None:
        """Count one call: ``ran`` solved it (``None``: nothing did)."""
        if ran is not None:
            self.ran[ran] = self.ran.get(ran, 0) + 1
        if fallback_reason is not None:
            self.fallback_calls += 1
        if kept_reason is not None:
            self.kept_calls += 1
        for why in (fallback_reason, kept_reason):
            if why is not None and why not in self.reasons and len(self.reasons) < 10:
                self.reasons.append(why)


def requested_sampler(router: object) -> str | None:
    """The name of the sampler a router was configured with (``None`` for classical)."""
    sampler = getattr(router, "sampler", None)
    if sampler is None or isinstance(sampler, str):
        return sampler
    return getattr(sampler, "name", None)


def sampler_report(router: object, calls: Sequence[dict[str, object]]) -> dict[str, object]:
    """What ran in a run's routing phase, for its JSON or CSV record.

    Parameters
    ----------
    router
        The router of the run.
    calls
        ``Result.stats.calls`` (one record per router call, with the sampler that ran).

    Returns
    -------
    dict
        ``sampler`` (what ran: one name, or several joined by ``+``, most calls first;
        ``None`` when no call ran a sampler), ``requested_sampler``, ``sampler_calls``
        (calls per sampler), ``fallback_used``, ``fallback_calls``, ``fallback_reason``,
        ``kept_calls`` (routes left as they were because nothing could run before the
        deadline); ``fallback_reason`` gives the distinct reasons of both fallbacks and
        kept routes. A classical router gives ``sampler: None`` and no other key.
    """
    requested = requested_sampler(router)
    if requested is None:
        return {"sampler": None}
    if requested in SIMULATED:
        requested = f"{requested} (SIMULATED)"
    counts: dict[str, int] = {}
    for c in calls:
        name = c.get("sampler")
        if isinstance(name, str):
            counts[name] = counts.get(name, 0) + 1
    ranked = sorted(counts, key=lambda s: (-counts[s], s))
    ranked = [f"{s} (SIMULATED)" if s in SIMULATED else s for s in ranked]
    counts = {f"{s} (SIMULATED)" if s in SIMULATED else s: n for s, n in counts.items()}
    usage = getattr(router, "usage", None)
    fallback_calls = usage.fallback_calls if isinstance(usage, SamplerUsage) else 0
    kept_calls = usage.kept_calls if isinstance(usage, SamplerUsage) else 0
    reasons = usage.reasons if isinstance(usage, SamplerUsage) else []
    return {
        "sampler": "+".join(ranked) if ranked else None,
        "requested_sampler": requested,
        "sampler_calls": {s: counts[s] for s in ranked},
        "fallback_used": fallback_calls > 0,
        "fallback_calls": fallback_calls,
        "fallback_reason": "; ".join(reasons) if reasons else None,
        "kept_calls": kept_calls,
    }


def leap_report(router: object) -> dict[str, object]:
    """The run's Leap ledger as ``{"leap": {...}}`` (issue #33), with the routing mode and
    concurrency, for a router on a remote sampler; ``{}`` for any other."""
    ledger = getattr(router, "ledger", None)
    if ledger is None or not getattr(router, "remote", False):
        return {}
    doc = dict(ledger.to_dict())
    doc["mode"] = getattr(router, "mode", None)
    doc["concurrency"] = getattr(router, "concurrency", None)
    return {"leap": doc}
