"""Reports of a sweep: mean gap per family and solver, per-instance tables, the family
plot, and the table helpers the paper experiments share (Markdown, CSV, figures), all
written atomically.
"""

from __future__ import annotations

import csv
import io
import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hqts.base.atomic import atomic_path, atomic_write_text
from hqts.experiments.anytime import AnytimeSummary, summarize_anytime
from hqts.experiments.fleet import FLEET_FAMILIES
from hqts.experiments.results import ResultsCSV
from hqts.experiments.runs import FAMILIES, RunRow, row_family

logger = logging.getLogger(__name__)


@dataclass
class Summary:
    """Mean gap per family and solver.

    Attributes
    ----------
    solvers
        Solver labels in column order.
    families
        Family names in row order (``all`` last).
    mean_gap
        ``(family, solver) -> mean gap_pct`` over feasible runs (missing when none).
    feasible
        ``(family, solver) -> (feasible runs, runs)``.
    mean_routes
        ``(family, solver) -> mean routes used`` over feasible runs (on a fleet: vehicles).
    errors
        ``(family, solver) -> runs that ended in an error``.
    """

    solvers: list[str]
    families: list[str]
    mean_gap: dict[tuple[str, str], float] = field(default_factory=dict)
    feasible: dict[tuple[str, str], tuple[int, int]] = field(default_factory=dict)
    mean_routes: dict[tuple[str, str], float] = field(default_factory=dict)
    errors: dict[tuple[str, str], int] = field(default_factory=dict)

    def cell(self, fam: str, solver: str) -> str:
        """Table cell text: ``"2.35 (3/3)"``."""
        ok, n = self.feasible.get((fam, solver), (0, 0))
        if n == 0:
            return ""
        gap = self.mean_gap.get((fam, solver))
        text = "-" if gap is None else f"{gap:.2f}"
        return f"{text} ({ok}/{n})"

    def markdown(self) -> str:
        """The summary as a Markdown table."""
        head = ["Family", *self.solvers]
        lines = [
            "| " + " | ".join(head) + " |",
            "|" + "|".join(["---"] + ["---:"] * len(self.solvers)) + "|",
        ]
        for fam in self.families:
            lines.append(
                "| " + " | ".join([fam, *(self.cell(fam, s) for s in self.solvers)]) + " |"
            )
        return "\n".join(lines) + "\n"


def order_labels(labels: Iterable[str]) -> list[str]:
    """Solver labels in report order: HQTS routers, then OR-Tools, then PyVRP."""
    rank = {"hqts": 0, "ortools": 1, "pyvrp": 2}
    return sorted(set(labels), key=lambda s: (rank.get(s.split("/")[0], 9), s))


def summarize(rows: Iterable[RunRow]) -> Summary:
    """Mean gap per Solomon family (and ``all``) and solver, over feasible runs."""
    rows = list(rows)
    solvers = order_labels(r.label for r in rows)
    fam_of = [row_family(r) for r in rows]
    present = set(fam_of)
    known = (*FAMILIES, *FLEET_FAMILIES)
    families = [f for f in known if f in present] + sorted(present - {*known, "other"})
    families += [f for f in ("other",) if f in present] + ["all"]
    summary = Summary(solvers, families)
    for fam in families:
        for s in solvers:
            sel = [r for r, f in zip(rows, fam_of, strict=True)
                   if r.label == s and (fam == "all" or f == fam)]  # fmt: skip
            if not sel:
                continue
            good = [r for r in sel if r.ok and r.feasible]
            gaps = [r.gap_pct for r in good if r.gap_pct is not None]
            summary.feasible[(fam, s)] = (len(good), len(sel))
            summary.errors[(fam, s)] = sum(not r.ok for r in sel)
            if gaps:
                summary.mean_gap[(fam, s)] = sum(gaps) / len(gaps)
            used = [r.routes for r in good if r.routes is not None]
            if used:
                summary.mean_routes[(fam, s)] = sum(used) / len(used)
    return summary


def has_fleet_rows(rows: Iterable[RunRow]) -> bool:
    """Whether any row is of a fleet instance (its ``info`` names a fleet family)."""
    return any(row_family(r) in FLEET_FAMILIES or '"units"' in r.info for r in rows)


def fleet_records(summary: Summary) -> list[dict[str, object]]:
    """Per family and solver: mean gap, mean routes used, feasible, runs and errors, the
    records of the fleet table and of ``<stem>_families.json``."""
    out: list[dict[str, object]] = []
    for fam in summary.families:
        for s in summary.solvers:
            if (fam, s) not in summary.feasible:
                continue
            ok, n = summary.feasible[(fam, s)]
            out.append(
                {
                    "family": fam,
                    "solver": s,
                    "mean_gap_pct": summary.mean_gap.get((fam, s)),
                    "mean_routes": summary.mean_routes.get((fam, s)),
                    "feasible": ok,
                    "runs": n,
                    "errors": summary.errors.get((fam, s), 0),
                }
            )
    return out


def fleet_markdown(summary: Summary) -> str:
    """Mean gap (feasible/runs) and mean routes used per family, one column pair per solver."""
    head = ["Family"]
    for s in summary.solvers:
        head += [f"{s} gap % (feasible/runs)", f"{s} routes"]
    lines = [
        "| " + " | ".join(head) + " |",
        "|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|",
    ]
    for fam in summary.families:
        cells = [fam]
        for s in summary.solvers:
            routes = summary.mean_routes.get((fam, s))
            errors = summary.errors.get((fam, s), 0)
            gap = summary.cell(fam, s) + (f", {errors} error{'s' * (errors > 1)}" if errors else "")
            cells += [gap, "" if routes is None else f"{routes:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def instance_table(rows: Iterable[RunRow]) -> list[dict[str, object]]:
    """Per instance and solver: BKS, mean distance and mean gap over feasible runs."""
    rows = list(rows)
    out: list[dict[str, object]] = []
    for inst in dict.fromkeys(r.instance for r in rows):
        for s in order_labels(r.label for r in rows if r.instance == inst):
            sel = [r for r in rows if r.instance == inst and r.label == s]
            good = [r for r in sel if r.ok and r.feasible and r.distance is not None]
            dists = [float(r.distance) for r in good if r.distance is not None]
            gaps = [r.gap_pct for r in good if r.gap_pct is not None]
            out.append(
                {
                    "instance": inst,
                    "solver": s,
                    "bks": sel[0].bks,
                    "runs": len(sel),
                    "feasible": len(good),
                    "errors": sum(not r.ok for r in sel),
                    "mean_distance": sum(dists) / len(dists) if dists else None,
                    "best_distance": min(dists) if dists else None,
                    "mean_gap_pct": sum(gaps) / len(gaps) if gaps else None,
                }
            )
    return out


def _fmt(v: object, digits: int = 2) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def markdown_table(records: Sequence[dict[str, object]], digits: int = 2) -> str:
    """A list of dicts (same keys) as a Markdown table."""
    if not records:
        return "(no rows)\n"
    keys = list(records[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "|".join("---" for _ in keys) + "|"]
    for rec in records:
        lines.append("| " + " | ".join(_fmt(rec.get(k), digits) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: str | Path, records: Sequence[dict[str, object]]) -> Path:
    """Write a list of dicts as CSV, atomically (:func:`hqts.base.atomic.atomic_write_text`)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    if records:
        w = csv.DictWriter(buf, fieldnames=list(records[0]), lineterminator="\n")
        w.writeheader()
        for rec in records:
            w.writerow({k: _fmt(v, 4) for k, v in rec.items()})
    atomic_write_text(p, buf.getvalue())
    return p


def save_figure(
    fig: Any, path: str | Path, dpi: int = 150, metadata: dict[str, str] | None = None
) -> Path:
    """``fig.savefig`` to a temporary file beside ``path``, then moved onto it; the figure
    is closed either way.

    A crash or a full disk while matplotlib writes leaves the previous figure intact.
    """
    import matplotlib.pyplot as plt

    p = Path(path)
    try:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=dpi, format=p.suffix.lstrip(".") or "png", metadata=metadata)
    finally:
        plt.close(fig)
    return p


def plot_family_gaps(summary: Summary, path: str | Path, title: str | None = None) -> Path:
    """Grouped bars: mean gap per family, one bar per solver; ``title`` goes into the PNG's
    ``Title`` text chunk (the bench's marker, :mod:`hqts.experiments.sidefiles`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fams = summary.families
    width = 0.8 / max(1, len(summary.solvers))
    fig, ax = plt.subplots(figsize=(max(5.0, 1.2 * len(fams) + 2), 3.5))
    x = np.arange(len(fams))
    for k, s in enumerate(summary.solvers):
        vals = [summary.mean_gap.get((f, s), np.nan) for f in fams]
        ax.bar(x + (k - (len(summary.solvers) - 1) / 2) * width, vals, width, label=s)
    ax.set_xticks(x, fams)
    ax.set_ylabel("mean gap to BKS (%)")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return save_figure(fig, path, dpi=150, metadata={"Title": title} if title else None)


@dataclass(frozen=True)
class BenchReport:
    """Files written by :func:`write_bench_report` and the summaries they show (``anytime``:
    the gap at 10/25/50/100 % of the limit, :mod:`hqts.experiments.anytime`)."""

    summary: Summary
    markdown: Path
    png: Path
    instances_csv: Path
    families_json: Path | None = None
    anytime: AnytimeSummary | None = None


def write_bench_report(csv_path: str | Path) -> BenchReport:
    """Summarise a results CSV: ``<stem>.md`` (per family and per instance), ``<stem>.png``
    (mean gap per family) and ``<stem>_instances.csv`` beside it, ``<stem>`` being the
    CSV's whole name without ``.csv`` (:class:`hqts.experiments.sidefiles.SideFiles`)."""
    from hqts.experiments.sidefiles import SideFiles, png_title

    store = ResultsCSV(csv_path)
    rows = store.latest()
    summary = summarize(rows)
    per_instance = instance_table(rows)
    side = SideFiles.of(store.path)
    text = [
        f"# Benchmark summary: `{store.path.name}`\n",
        "Mean gap to the BKS, `100 (distance - BKS) / BKS`, over feasible runs (feasible/runs).\n",
        summary.markdown(),
    ]
    anytime = summarize_anytime(rows, order_labels)
    if anytime.groups:
        text += ["\n## Gap at 10/25/50/100 % of the limit\n", ANYTIME_NOTE, anytime.markdown()]
    families_json = None
    if has_fleet_rows(rows):
        text += ["\n## Fleet instances\n", FLEET_NOTE, fleet_markdown(summary)]
        families_json = write_families_json(side.families_json, store.path, summary)
    text += ["\n## Per instance\n", markdown_table(per_instance)]
    atomic_write_text(side.markdown, "\n".join(text))
    png = plot_family_gaps(summary, side.png, png_title(store.path))
    inst_csv = write_csv(side.instances_csv, per_instance)
    return BenchReport(summary, side.markdown, png, inst_csv, families_json, anytime)


#: What the anytime table of the summary means (hqts.experiments.anytime).
ANYTIME_NOTE = (
    "The best feasible answer each solver held at that share of the time limit, as a mean gap "
    "to the BKS over the runs feasible by then (feasible by then/runs recorded). HQTS's from "
    "its history, PyVRP's from its `Result.stats`; OR-Tools and VROOM record none. A user "
    "with a 10-second budget reads the 10 % column of a 100 s bench (roughly: a solver "
    "that paces itself by its limit may do better when given 10 s).\n"
)


#: What the fleet table of the summary means (hqts.experiments.fleet).
FLEET_NOTE = (
    "Every answer re-checked by hqts's fleet checker (`hqts.check.fleet`); an infeasible "
    "answer counts in runs, not in the mean gap. Gaps in the units of each instance's BKS "
    '(PyVRP\'s `round_func="exact"`, or for the hfvrp Cost lines with two decimals the '
    "source paper's: costs / 100, unrounded distances); routes: vehicles used, mean over "
    "feasible runs.\n"
)


def write_families_json(path: Path, csv_path: Path, summary: Summary) -> Path:
    """``<stem>_families.json``: :func:`fleet_records`, with the CSV they summarise."""
    import json

    doc = {"hqts_bench_families": csv_path.name, "families": fleet_records(summary)}
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
    return path
