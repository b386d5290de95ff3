"""Per-family table of a ``hqts bench`` CSV with VROOM in it: mean gap per solver, feasible
runs, and VROOM's runtime and exploration level (it takes no time limit).

Usage::

    python benchmarks/vroom_table.py benchmarks/results/solomon-10s-vroom/results.csv
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from hqts.experiments.reports import order_labels
from hqts.experiments.results import ResultsCSV
from hqts.experiments.runs import FAMILIES, RunRow, family


def _mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


def _fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def family_table(rows: Sequence[RunRow]) -> str:
    """Markdown: per family, each solver's mean gap % (feasible/runs), then VROOM's
    runtime (mean and max, s)."""
    labels = order_labels(r.label for r in rows)
    fams = [f for f in FAMILIES if any(family(r.instance) == f for r in rows)] + ["all"]
    head = ["family", *labels, "VROOM runtime mean / max (s)"]
    lines = ["| " + " | ".join(head) + " |", "|---" + "|---:" * (len(head) - 1) + "|"]
    for fam in fams:
        sel = [r for r in rows if fam == "all" or family(r.instance) == fam]
        cells = [f"**{fam}**" if fam == "all" else fam]
        for s in labels:
            mine = [r for r in sel if r.label == s]
            ok = [r for r in mine if r.ok and r.feasible and r.gap_pct is not None]
            gap = _mean([float(r.gap_pct) for r in ok if r.gap_pct is not None])
            cells.append(f"{_fmt(gap)} ({len(ok)}/{len(mine)})")
        times = [float(r.runtime_s) for r in sel if r.solver == "vroom" and r.ok and r.runtime_s]
        cells.append(f"{_fmt(_mean(times), 1)} / {_fmt(max(times) if times else None, 1)}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def vroom_settings(rows: Sequence[RunRow]) -> str:
    """One line: VROOM's exploration levels, threads and whether a timeout was set."""
    infos = [json.loads(r.info) for r in rows if r.solver == "vroom" and r.info]
    levels = sorted({i.get("exploration_level") for i in infos}, key=str)
    threads = sorted({i.get("threads") for i in infos}, key=str)
    timeouts = sorted({str(i.get("timeout_s")) for i in infos})
    unassigned = sum(bool(i.get("unassigned")) for i in infos)
    return (
        f"VROOM runs: {len(infos)}; exploration level {levels}; threads {threads}; "
        f"timeout {timeouts}; runs with unassigned jobs: {unassigned}\n"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("csv")
    args = ap.parse_args(argv)
    rows = ResultsCSV(args.csv).latest()
    sys.stdout.write(family_table(rows) + "\n" + vroom_settings(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
