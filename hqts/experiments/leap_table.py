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

__all__ = [
    "ArmSummary",
    "arm_label",
    "InstanceArm",
    "instance_rows",
    "instance_table",
    "leap_table",
    "problems_table",
    "summarize_arms",
    "write_instance_csv",
]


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
        return arm_label(self.router, self.simulated)


def arm_label(router: str, simulated: bool) -> str:
    """``router``, with "simulated latency" when its answers came from the latency double."""
    return f"{router} (simulated latency)" if simulated else router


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


@dataclass(frozen=True)
class InstanceArm:
    """One router's run(s) on one instance, against the classical arm there."""

    instance: str
    router: str
    iterations: float
    pct_of_classical: float | None
    problems: float
    blocked_pct: float
    waiting_s: float | None
    gap_pct: float | None
    simulated: bool

    @property
    def label(self) -> str:
        """The router, with "simulated latency" for the double."""
        return arm_label(self.router, self.simulated)


def instance_rows(rows: Sequence[RunRow]) -> list[InstanceArm]:
    """Per instance and HQTS router (in order of first appearance): means of
    :func:`summarize_arms` over that instance's runs, and the tabu iterations as a share of
    the classical arm's on the same instance, the per-instance target of issue #33."""
    out: list[InstanceArm] = []
    for inst in dict.fromkeys(r.instance for r in rows if r.solver == "hqts"):
        arms = summarize_arms([r for r in rows if r.instance == inst])
        base = next((a for a in arms if a.router == "classical"), None)
        for a in arms:
            pct = 100.0 * a.iterations / base.iterations if base and base.iterations else None
            out.append(
                InstanceArm(
                    inst,
                    a.router,
                    a.iterations,
                    pct,
                    a.problems,
                    a.blocked_pct,
                    a.waiting_s,
                    a.gap_pct,
                    a.simulated,
                )  # fmt: skip
            )
    return out


def instance_table(items: Sequence[InstanceArm]) -> str:
    """The per-instance Markdown table; an ``async`` row's verdict is its iterations >= 90 %
    of classical's and its wall time blocked <= 5 % (issue #33)."""
    lines = [
        "Per instance (arms on leap-sim: simulated latency, HiGHS answers, no Leap time used):",
        "",
        "| instance | router | tabu iterations | % of classical | routing problems solved "
        "| wall blocked % | leap.wall_waiting_s | gap % | async targets |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for it in items:
        verdict = ""
        if it.router.endswith(":async") and it.pct_of_classical is not None:
            ok = it.pct_of_classical >= 90.0 and it.blocked_pct <= 5.0
            verdict = "met" if ok else "NOT met"
        lines.append(
            f"| {it.instance} | {it.label} | {it.iterations:,.0f} "
            f"| {_num(it.pct_of_classical, '.1f')} | {it.problems:.1f} | {it.blocked_pct:.1f} "
            f"| {_num(it.waiting_s, '.1f')} | {_num(it.gap_pct, '.2f')} | {verdict} |"
        )
    return "\n".join(lines) + "\n"


def write_instance_csv(items: Sequence[InstanceArm], path: str | Path) -> None:
    """:func:`instance_rows` as CSV, one row per instance and router."""
    fields = ["instance", "router", "simulated", "iterations", "pct_of_classical", "problems",
              "blocked_pct", "waiting_s", "gap_pct"]  # fmt: skip
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for it in items:
            w.writerow({k: getattr(it, k) for k in fields})


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hqts.experiments.leap_table")
    p.add_argument("csv", help="a bench results CSV")
    p.add_argument("-o", "--out", help="write the table here (default: stdout)")
    p.add_argument("--instances-csv", help="also write the per-instance table as CSV here")
    args = p.parse_args(argv)
    with open(args.csv, newline="", encoding="utf-8") as f:
        rows = [RunRow.from_csv(rec) for rec in csv.DictReader(f)]
    per = instance_rows(rows)
    text = "\n".join([leap_table(summarize_arms(rows)), instance_table(per), problems_table(rows)])
    if args.instances_csv:
        write_instance_csv(per, args.instances_csv)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
