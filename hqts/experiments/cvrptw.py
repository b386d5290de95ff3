"""Paper §V-C: HQTS against OR-Tools (and PyVRP) on R101-R103 and RC101-RC103.

Table VII (mean distance and gap per solver, beside the paper's own OR-Tools and HQTS
columns), Fig. 4 (gap per instance and solver, grouped bars) and Fig. 5 (the best HQTS routes
of each instance, six panels). The runs go through the benchmark harness
(:mod:`hqts.experiments.sweep`): same time limit and seeds for every solver, one process per
run, a resumable CSV.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from hqts.base.atomic import atomic_write_text
from hqts.experiments.reports import markdown_table, order_labels, save_figure, write_csv
from hqts.experiments.results import ResultsCSV
from hqts.experiments.runs import ProgressCallback, RunRow
from hqts.experiments.sweep import plan_runs, run_sweep

logger = logging.getLogger(__name__)

#: The instances of Table VII.
PAPER_INSTANCES = ("R101", "R102", "R103", "RC101", "RC102", "RC103")


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's Table VII.

    Attributes
    ----------
    bks
        Best-known distance quoted by the paper.
    ortools_distance, ortools_gap
        The paper's OR-Tools mean distance and gap (%).
    hqts_distance, hqts_gap
        The paper's HQTS (CQM on Leap) mean distance and gap (%).
    """

    bks: float
    ortools_distance: float
    ortools_gap: float
    hqts_distance: float
    hqts_gap: float


#: Paper Table VII, "Average Performance Comparison of OR-Tools and HQTS".
PAPER_TABLE_VII: dict[str, PaperRow] = {
    "R101": PaperRow(1637.7, 1651.2, 0.82, 1675.9, 2.33),
    "R102": PaperRow(1466.6, 1487.0, 1.39, 1512.6, 3.13),
    "R103": PaperRow(1208.7, 1303.5, 7.84, 1247.6, 3.22),
    "RC101": PaperRow(1619.8, 1632.0, 0.75, 1674.3, 3.37),
    "RC102": PaperRow(1457.4, 1528.8, 4.89, 1510.4, 3.64),
    "RC103": PaperRow(1258.0, 1326.1, 5.41, 1351.9, 7.46),
}


@dataclass(frozen=True)
class CVRPTWConfig:
    """Parameters of the CVRPTW experiment.

    Attributes
    ----------
    instance_dir
        Where the Solomon ``.vrp`` and ``.sol`` files are.
    instances
        Instance names.
    seeds
        One run per seed and solver.
    time_limit_s
        Wall-clock limit of every run (the paper does not state one; 60 s by default).
    routers
        HQTS routers, ``name[:formulation[:sampler]]``.
    solvers
        Solvers to compare.
    """

    instance_dir: Path
    instances: tuple[str, ...] = PAPER_INSTANCES
    seeds: tuple[int, ...] = (1, 2, 3)
    time_limit_s: float = 60.0
    routers: tuple[str, ...] = ("classical", "cqm")
    solvers: tuple[str, ...] = ("hqts", "ortools", "pyvrp")

    def __post_init__(self) -> None:
        if not self.time_limit_s > 0:
            raise ValueError(f"time_limit_s must be > 0, got {self.time_limit_s}")
        if not self.seeds:
            raise ValueError("at least one seed is needed")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["instance_dir"] = str(self.instance_dir)
        return d


@dataclass(frozen=True)
class CVRPTWOutputs:
    """Files written by :func:`run_cvrptw`."""

    results_csv: Path
    table_csv: Path
    table_md: Path
    gaps_png: Path
    routes_png: Path
    table: list[dict[str, object]]


def run_cvrptw(
    config: CVRPTWConfig,
    out_dir: str | Path,
    jobs: int = 1,
    scheduler: Any = None,
    progress: ProgressCallback | None = None,
    retry_errors: bool = False,
    timeout_s: float | None = None,
) -> CVRPTWOutputs:
    """Run (or resume) the sweep and write Table VII and Figs. 4-5 into ``out_dir``.

    Parameters
    ----------
    config
        The experiment.
    out_dir
        Output folder; the runs go to ``cvrptw_results.csv`` there.
    jobs, scheduler, progress, retry_errors, timeout_s
        As for :func:`hqts.experiments.run_sweep`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [Path(config.instance_dir) / f"{name}.vrp" for name in config.instances]
    specs = plan_runs(paths, config.solvers, config.seeds, config.time_limit_s, config.routers)
    csv_path = out / "cvrptw_results.csv"
    run_sweep(
        specs,
        csv_path,
        jobs=jobs,
        scheduler=scheduler,
        progress=progress,
        retry_errors=retry_errors,
        timeout_s=timeout_s,
    )
    wanted = {s.key() for s in specs}
    rows = [r for r in ResultsCSV(csv_path).latest() if r.key() in wanted]
    return write_cvrptw_report(rows, out, config.instance_dir)


def _mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


def table_vii(rows: Sequence[RunRow]) -> tuple[list[dict[str, object]], list[str]]:
    """Table VII: per instance, the BKS, each solver's mean distance and mean gap over its
    feasible runs, and the paper's OR-Tools and HQTS columns.

    Returns
    -------
    (records, solver labels)
        The last record is the average over the instances.
    """
    labels = order_labels(r.label for r in rows)
    instances = list(dict.fromkeys(r.instance for r in rows))
    records: list[dict[str, object]] = []
    for inst in instances:
        sel = [r for r in rows if r.instance == inst]
        bks = next((r.bks for r in sel if r.bks is not None), None)
        rec: dict[str, object] = {"Problem": inst, "BKS": bks}
        for s in labels:
            good = [r for r in sel if r.label == s and r.ok and r.feasible]
            runs = [r for r in sel if r.label == s]
            rec[f"{s} distance"] = _mean(
                [float(r.distance) for r in good if r.distance is not None]
            )
            rec[f"{s} gap %"] = _mean([r.gap_pct for r in good if r.gap_pct is not None])
            rec[f"{s} feasible"] = f"{len(good)}/{len(runs)}"
        paper = PAPER_TABLE_VII.get(inst)
        rec["paper OR-Tools distance"] = paper.ortools_distance if paper else None
        rec["paper OR-Tools gap %"] = paper.ortools_gap if paper else None
        rec["paper HQTS distance"] = paper.hqts_distance if paper else None
        rec["paper HQTS gap %"] = paper.hqts_gap if paper else None
        records.append(rec)
    if records:
        avg: dict[str, object] = {"Problem": "Average", "BKS": None}
        for key in records[0]:
            if key in ("Problem", "BKS"):
                continue
            if key.endswith("gap %"):
                vals = [float(str(r[key])) for r in records if r.get(key) is not None]
                avg[key] = _mean(vals) if len(vals) == len(records) else None
            else:
                avg[key] = None
        records.append(avg)
    return records, labels


def plot_gaps(records: Sequence[dict[str, object]], labels: Sequence[str], path: Path) -> Path:
    """Fig. 4: gap to the BKS per instance, one bar per solver (the paper's values hatched)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    recs = [r for r in records if r["Problem"] != "Average"]
    series: list[tuple[str, str, bool]] = [(s, f"{s} gap %", False) for s in labels]
    series += [
        ("paper OR-Tools", "paper OR-Tools gap %", True),
        ("paper HQTS", "paper HQTS gap %", True),
    ]
    series = [s for s in series if any(r.get(s[1]) is not None for r in recs)]
    x = np.arange(len(recs))
    width = 0.8 / max(1, len(series))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(recs) + 2), 4.0))
    for k, (name, key, hatched) in enumerate(series):
        vals = [np.nan if r.get(key) is None else float(str(r[key])) for r in recs]
        ax.bar(
            x + (k - (len(series) - 1) / 2) * width,
            vals,
            width,
            label=name,
            hatch="//" if hatched else None,
            alpha=0.6 if hatched else 1.0,
        )
    ax.set_xticks(x, [str(r["Problem"]) for r in recs])
    ax.set_ylabel("gap to BKS (%)")
    ax.set_title("Mean gap to the best-known solution")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.legend(fontsize="small", ncols=2)
    fig.tight_layout()
    return save_figure(fig, path, dpi=150)


def best_rows(rows: Sequence[RunRow]) -> dict[str, RunRow]:
    """Per instance, the shortest feasible HQTS run (any solver's when HQTS has none)."""
    out: dict[str, RunRow] = {}
    for inst in dict.fromkeys(r.instance for r in rows):
        good = [
            r
            for r in rows
            if r.instance == inst and r.ok and r.feasible and r.distance is not None and r.solution
        ]
        hq = [r for r in good if r.solver == "hqts"]
        pool = hq or good
        if pool:
            out[inst] = min(pool, key=lambda r: float(r.distance or math.inf))
    return out


def plot_best_routes(rows: Sequence[RunRow], instance_dir: Path, path: Path) -> Path:
    """Fig. 5: the best routes of each instance, one panel each (two rows of three)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hqts.io import read_instance
    from hqts.io.plot import plot_routes

    best = best_rows(rows)
    names = list(best)
    ncols = 3 if len(names) > 1 else 1
    nrows = max(1, math.ceil(len(names) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 4.2 * nrows), squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.axis("off")
            continue
        row = best[names[k]]
        inst = read_instance(Path(instance_dir) / f"{row.instance}.vrp", "dimacs")
        title = (
            f"{row.instance}: {row.label} seed {row.seed}, {row.distance:g} ({row.routes} routes)"
        )
        plot_routes(inst, row.route_list(), title=title, ax=ax)
    fig.tight_layout()
    return save_figure(fig, path, dpi=130)


def write_cvrptw_report(
    rows: Sequence[RunRow], out_dir: str | Path, instance_dir: str | Path
) -> CVRPTWOutputs:
    """Write Table VII (CSV + Markdown), Fig. 4 and Fig. 5 from the result rows."""
    out = Path(out_dir)
    records, labels = table_vii(rows)
    table_csv = write_csv(out / "table7.csv", records)
    lines = [
        "# CVRPTW experiment (paper §V-C, Table VII)\n",
        "Mean distance and mean gap `100 (distance - BKS) / BKS` over the feasible runs of "
        "each solver (feasible/runs), beside the paper's own OR-Tools and HQTS values.\n",
        markdown_table(records, 2),
    ]
    best = best_rows(rows)
    if best:
        lines += ["\n## Best routes (Fig. 5)\n"]
        lines += [
            markdown_table(
                [
                    {
                        "Problem": r.instance,
                        "solver": r.label,
                        "seed": r.seed,
                        "distance": r.distance,
                        "routes": r.routes,
                    }
                    for r in best.values()
                ],
                1,
            )
        ]
    table_md = out / "table7.md"
    atomic_write_text(table_md, "\n".join(lines))
    gaps_png = plot_gaps(records, labels, out / "fig4_gaps.png")
    routes_png = plot_best_routes(rows, Path(instance_dir), out / "fig5_best_routes.png")
    return CVRPTWOutputs(
        results_csv=out / "cvrptw_results.csv",
        table_csv=table_csv,
        table_md=table_md,
        gaps_png=gaps_png,
        routes_png=routes_png,
        table=records,
    )
