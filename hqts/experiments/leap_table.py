"""The table of issue #33: how each routing arm of a bench spent its run.

For each HQTS router of a bench CSV (:mod:`hqts.experiments.runs`): tabu iterations, routing
problems solved, wall time the search was blocked by routing phases, and mean gap, with the
targets of the concurrent-and-asynchronous arm checked against the classical and sequential
arms. An arm on the latency double (``leap-sim``) says "simulated latency" in the table
itself: its numbers measure the routing phase's design, never a quantum result.

Run as ``python -m hqts.experiments.leap_table results.csv -o leap-table.md``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hqts.experiments.runs import RunRow

__all__ = ["ArmSummary", "leap_table", "problems_table", "summarize_arms"]


@dataclass(frozen=True)
class ArmSummary:
    """Means over one router's runs (one per instance and seed)."""

    router: str
    runs: int
    iterations: float
    problems: float
    leap_problems: float | None
    blocked_s: float
    blocked_pct: float
    waiting_s: float | None
    pending_at_end: float | None
    charge_time_s: float | None
    gap_pct: float | None
    simulated: bool

    @property
    def label(self) -> str:
        """The router, with "simulated latency" for the double."""
        return f"{self.router} (simulated latency)" if self.simulated else self.router


def _mean(values: Sequence[float]) -> float | None:
    return statistics.fmean(values) if values else None


def _solved(info: dict[str, Any]) -> float:
    """Routing problems a sampler solved in a run: the calls where one ran (a route kept
    because no answer could come before the time limit is not one), else router calls."""
    ran = info.get("sampler_calls")
    if isinstance(ran, dict):
        return float(sum(int(n) for n in ran.values()))
    return float(info.get("router_calls") or 0)


def summarize_arms(rows: Sequence[RunRow]) -> list[ArmSummary]:
    """One :class:`ArmSummary` per HQTS router, in order of first appearance."""
    by_router: dict[str, list[RunRow]] = {}
    for row in rows:
        if row.solver == "hqts":
            by_router.setdefault(row.router or "classical", []).append(row)
    out = []
    for router, group in by_router.items():
        infos: list[dict[str, Any]] = [json.loads(r.info) if r.info else {} for r in group]
        leaps = [i["leap"] for i in infos if isinstance(i.get("leap"), dict)]
        runtime = [float(r.runtime_s or 0.0) for r in group]
        blocked = [float(i.get("phase_s") or 0.0) for i in infos]
        gaps = [float(r.gap_pct) for r in group if r.gap_pct is not None and r.feasible]

        def leap_mean(key: str, leaps: list[dict[str, float]] = leaps) -> float | None:
            return _mean([float(x.get(key) or 0.0) for x in leaps]) if leaps else None

        out.append(
            ArmSummary(
                router=router,
                runs=len(group),
                iterations=statistics.fmean(float(i.get("iterations") or 0) for i in infos),
                problems=statistics.fmean(_solved(i) for i in infos),
                leap_problems=leap_mean("problems"),
                blocked_s=statistics.fmean(blocked),
                blocked_pct=100.0 * sum(blocked) / max(sum(runtime), 1e-9),
                waiting_s=leap_mean("wall_waiting_s"),
                pending_at_end=leap_mean("pending_at_end"),
                charge_time_s=leap_mean("charge_time_s"),
                gap_pct=_mean(gaps) if len(gaps) == len(group) else None,
                simulated=any(bool(x.get("simulated")) for x in leaps) or "leap-sim" in router,
            )
        )
    return out


def _num(value: float | None, fmt: str) -> str:
    return "—" if value is None or not math.isfinite(value) else format(value, fmt)


def leap_table(arms: Sequence[ArmSummary]) -> str:
    """The Markdown table, then the targets of issue #33 with their verdicts."""
    lines = [
        "| router | runs | tabu iterations | routing problems solved | Leap problems sent "
        "| wall blocked s (%) | of which waiting for answers s | pending at end "
        "| Leap charge s | mean gap % |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for a in arms:
        lines.append(
            f"| {a.label} | {a.runs} | {a.iterations:,.0f} | {a.problems:.1f} "
            f"| {_num(a.leap_problems, '.1f')} | {a.blocked_s:.1f} ({a.blocked_pct:.1f} %) "
            f"| {_num(a.waiting_s, '.1f')} | {_num(a.pending_at_end, '.1f')} "
            f"| {_num(a.charge_time_s, '.1f')} | {_num(a.gap_pct, '.2f')} |"
        )
    lines += ["", *_targets(arms)]
    return "\n".join(lines) + "\n"


def _targets(arms: Sequence[ArmSummary]) -> list[str]:
    """Issue #33's targets for the ``async`` arm against ``classical`` and ``sequential``."""
    find = {a.router.rsplit(":", 1)[-1] if ":" in a.router else a.router: a for a in arms}
    classical, seq, both = find.get("classical"), find.get("sequential"), find.get("async")
    if classical is None or seq is None or both is None:
        return ["(targets need the classical, sequential and async arms)"]
    ratio = 100.0 * both.iterations / max(classical.iterations, 1e-9)
    gap_ok = both.gap_pct is not None and seq.gap_pct is not None and both.gap_pct <= seq.gap_pct
    return [
        "Targets for concurrent + async (issue #33), simulated latency:",
        "",
        f"- tabu iterations >= 90 % of classical's: {ratio:.1f} % "
        f"({'met' if ratio >= 90 else 'NOT met'})",
        f"- wall time blocked <= 5 %: {both.blocked_pct:.1f} % "
        f"({'met' if both.blocked_pct <= 5 else 'NOT met'})",
        f"- mean gap <= sequential's: {_num(both.gap_pct, '.2f')} % vs "
        f"{_num(seq.gap_pct, '.2f')} % ({'met' if gap_ok else 'NOT met'})",
    ]


def problems_table(rows: Sequence[RunRow]) -> str:
    """Per instance and remote arm: Leap problems sent, answered, pending at the end, and
    the charge time, the counts a user pays for (simulated latency marked as such)."""
    lines = [
        "| instance | router | problems sent | answered | pending at end | charge s |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for row in rows:
        info = json.loads(row.info) if row.info else {}
        leap = info.get("leap")
        if row.solver != "hqts" or not isinstance(leap, dict):
            continue
        label = f"{row.router} (simulated latency)" if leap.get("simulated") else row.router
        lines.append(
            f"| {row.instance} | {label} | {leap.get('problems')} | {leap.get('answered')} "
            f"| {leap.get('pending_at_end')} | {float(leap.get('charge_time_s') or 0):.1f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hqts.experiments.leap_table")
    p.add_argument("csv", help="a bench results CSV")
    p.add_argument("-o", "--out", help="write the table here (default: stdout)")
    args = p.parse_args(argv)
    with open(args.csv, newline="", encoding="utf-8") as f:
        rows = [RunRow.from_csv(rec) for rec in csv.DictReader(f)]
    text = leap_table(summarize_arms(rows)) + "\n" + problems_table(rows)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
