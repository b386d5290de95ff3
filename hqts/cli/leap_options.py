"""The Leap options of ``hqts solve`` (issue #33): routing mode, concurrency, budget, and the
latency double's latency; and the Leap part of the summary line."""

from __future__ import annotations

import argparse
from typing import Any

from hqts.cli.argtypes import count, seconds

__all__ = ["add_leap_options", "leap_router_options", "leap_summary"]


def _nonneg_float(text: str) -> float:
    if text.strip() in ("0", "0.0"):
        return 0.0
    return seconds(text)


def add_leap_options(p: argparse.ArgumentParser) -> None:
    """``--leap-mode``, ``--leap-concurrency``, ``--leap-budget``, ``--sim-latency``."""
    from hqts.routing.modes import DEFAULT_CONCURRENCY, ROUTING_MODES

    p.add_argument(
        "--leap-mode",
        choices=ROUTING_MODES,
        help="with --sampler leap|leap-sim: sequential (the search waits for each route), "
        "concurrent (the phase's routes at once; the search waits for all) or async "
        "(default: the search runs on while answers are pending)",
    )
    p.add_argument(
        "--leap-concurrency",
        type=count,
        metavar="N",
        help=f"with --sampler leap|leap-sim: problems in flight at once (default "
        f"{DEFAULT_CONCURRENCY})",
    )
    p.add_argument(
        "--leap-budget",
        type=seconds,
        metavar="S",
        help="with --sampler leap|leap-sim: cap on the run's Leap charge time in seconds; "
        "no problem is sent that could take it past S",
    )
    p.add_argument(
        "--sim-latency",
        type=_nonneg_float,
        metavar="S",
        help="with --sampler leap-sim: seconds before each simulated answer (default 5, "
        "+/- 20 %%); results are marked SIMULATED",
    )


def leap_router_options(args: argparse.Namespace) -> dict[str, Any]:
    """The options given, as :func:`hqts.routing.registry.make_router` keywords."""
    return {
        "mode": getattr(args, "leap_mode", None),
        "concurrency": getattr(args, "leap_concurrency", None),
        "budget_s": getattr(args, "leap_budget", None),
        "sim_latency_s": getattr(args, "sim_latency", None),
    }


def leap_summary(router: object) -> str:
    """``  leap: 12 problems, 60.1 s charged ...`` for a remote router, else ``""``."""
    from hqts.routing.usage import leap_report

    doc = leap_report(router).get("leap")
    if not isinstance(doc, dict):
        return ""
    sim = "  SIMULATED latency (leap-sim, HiGHS answers)" if doc.get("simulated") else ""
    return (
        f"  leap ({doc.get('mode')}): {doc.get('problems')} problems, "
        f"{doc.get('charge_time_s', 0):.1f} s charged, {doc.get('wall_waiting_s', 0):.1f} s "
        f"waited, {doc.get('pending_at_end')} pending at end{sim}"
    )
