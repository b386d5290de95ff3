"""Anytime quality of a bench run: the best feasible cost at fixed fractions of the limit.

A user with a 10-second budget wants to know how good an answer is after 10 seconds, not
after the 180 of a benchmark. Each bench row therefore records, besides its final answer,
the best feasible cost its solver held at 10 %, 25 %, 50 % and 100 % of the time limit
(issue 31, "Anytime quality"): HQTS's from :attr:`hqts.pipeline.result.Result.history`,
PyVRP's from its ``Result.stats`` (:func:`hqts.baselines.pyvrp_solver.feasible_trace`).
OR-Tools and VROOM record none.

In the CSV, an empty cell is *not recorded* (a row of an older CSV, or a solver without a
trace) and ``inf`` is *no feasible solution by then*. The 100 % point is the run's end: a
run stops within a fraction of a second of its limit, and its last improvement may land in
that fraction.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from hqts.io.bks import gap_pct

#: The fractions of the time limit at which the best feasible cost is recorded.
FRACTIONS = (0.10, 0.25, 0.50, 1.00)

#: The CSV columns of :data:`FRACTIONS`, in order.
ANYTIME_FIELDS = ("best_at_10pct", "best_at_25pct", "best_at_50pct", "best_at_100pct")

#: Key of a solver's ``info`` holding its trace, taken out before ``info`` is written.
TRACE_KEY = "anytime_trace"


def best_at_fractions(
    trace: Iterable[Sequence[float]],
    time_limit: float,
    fractions: Sequence[float] = FRACTIONS,
) -> tuple[float, ...]:
    """The best cost held at each fraction of ``time_limit``.

    Parameters
    ----------
    trace
        ``(elapsed_s, cost, ...)`` of feasible solutions, in any order (HQTS's history
        entries ``(elapsed_s, iteration, best)`` are read as ``(elapsed_s, best)`` by
        :func:`hqts_trace`).
    time_limit
        The run's limit in seconds.
    fractions
        Fractions of the limit; a fraction of 1 or more is the run's end (every entry).

    Returns
    -------
    tuple of float
        One value per fraction: the lowest cost of the entries at or before
        ``fraction * time_limit``, ``inf`` when there is none. Non-increasing in the
        fraction when ``fractions`` is increasing.
    """
    points = sorted((float(p[0]), float(p[1])) for p in trace)
    out = []
    for f in fractions:
        cut = math.inf if f >= 1.0 else f * float(time_limit)
        held = [c for t, c in points if t <= cut]
        out.append(min(held) if held else math.inf)
    return tuple(out)


def hqts_trace(history: Iterable[Sequence[float]]) -> list[list[float]]:
    """``[elapsed_s, best]`` of HQTS's ``history`` (``(elapsed_s, iteration, best)``)."""
    return [[round(float(t), 4), float(d)] for t, _, d in history]


def take_trace(info: dict[str, Any]) -> list[list[float]] | None:
    """Remove and return the trace of a solver's ``info`` (``None``: it recorded none)."""
    trace = info.pop(TRACE_KEY, None)
    return None if trace is None else [list(p) for p in trace]


@dataclass
class AnytimeSummary:
    """Mean gap at each fraction of the limit, per solver label and time limit.

    Attributes
    ----------
    groups
        ``(solver label, time limit)`` in report order, those with a recorded row only.
    mean_gap
        ``(group, fraction index) -> mean gap %`` over the rows feasible by then.
    counts
        ``(group, fraction index) -> (rows feasible by then, rows recorded)``.
    """

    groups: list[tuple[str, float]] = field(default_factory=list)
    mean_gap: dict[tuple[tuple[str, float], int], float] = field(default_factory=dict)
    counts: dict[tuple[tuple[str, float], int], tuple[int, int]] = field(default_factory=dict)

    def cell(self, group: tuple[str, float], k: int) -> str:
        """``"1.23 (4/4)"``; ``"- (0/4)"`` when none was feasible by then."""
        ok, n = self.counts.get((group, k), (0, 0))
        if n == 0:
            return ""
        gap = self.mean_gap.get((group, k))
        return f"{'-' if gap is None else f'{gap:.2f}'} ({ok}/{n})"

    def records(self) -> list[dict[str, object]]:
        """One record per solver and limit: ``solver``, ``limit``, then a cell per fraction."""
        return [
            {
                "solver": g[0],
                "limit": f"{g[1]:g} s",
                **{f"gap at {f:.0%}": self.cell(g, k) for k, f in enumerate(FRACTIONS)},
            }
            for g in self.groups
        ]

    def markdown(self) -> str:
        """The summary as a Markdown table, one line per solver and limit."""
        head = ["solver", "limit", *(f"gap at {f:.0%}" for f in FRACTIONS)]
        lines = ["| " + " | ".join(head) + " |", "|---|---:|" + "---:|" * len(FRACTIONS)]
        for g in self.groups:
            cells = [g[0], f"{g[1]:g} s", *(self.cell(g, k) for k in range(len(FRACTIONS)))]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"


def row_values(row: Any) -> tuple[float | None, ...]:
    """A row's :data:`ANYTIME_FIELDS` values (``None``: not recorded)."""
    return tuple(getattr(row, name, None) for name in ANYTIME_FIELDS)


def summarize_anytime(
    rows: Iterable[Any], order: Callable[[Iterable[str]], list[str]] = sorted
) -> AnytimeSummary:
    """Mean gap to the BKS at each fraction of the limit, over the rows that recorded it.

    A row counts when it ended without error, has a BKS and recorded its anytime columns;
    at a fraction it adds to the mean when it held a feasible solution by then. ``order``
    puts the solver labels in report order
    (:func:`hqts.experiments.reports.order_labels`).
    """
    gaps: dict[tuple[tuple[str, float], int], list[float]] = {}
    recorded: dict[tuple[tuple[str, float], int], int] = {}
    for r in rows:
        if not r.ok or r.bks is None:
            continue
        g = (r.label, float(r.time_limit))
        for k, v in enumerate(row_values(r)):
            if v is None:
                continue
            recorded[(g, k)] = recorded.get((g, k), 0) + 1
            lst = gaps.setdefault((g, k), [])
            gap = gap_pct(v, r.bks)  # None when no feasible solution was held by then
            if gap is not None:
                lst.append(gap)
    labels = order({g[0] for g, _ in recorded})
    limits = sorted({g[1] for g, _ in recorded})
    out = AnytimeSummary([(s, t) for s in labels for t in limits if ((s, t), 0) in recorded])
    for key, n in recorded.items():
        vals = gaps.get(key, [])
        out.counts[key] = (len(vals), n)
        if vals:
            out.mean_gap[key] = sum(vals) / len(vals)
    return out
