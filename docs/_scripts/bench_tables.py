"""Benchmark tables of the documentation, computed from the committed results CSVs.

Run by ``docs/conf.py`` at every build (and by hand: ``python docs/_scripts/bench_tables.py
OUT_DIR``). It reads ``benchmarks/results/<folder>/results.csv`` (the CSV that ``hqts bench``
writes) and writes one Markdown table per set into the output folder, which the
Benchmarks page includes. Nothing here is typed by hand, so the page cannot drift from the
CSVs. It uses the standard library only: the docs' tables do not depend on hqts's modules.

The gap is ``100 (distance - BKS) / BKS``, averaged over the feasible runs that have a BKS,
as in ``hqts bench``'s own ``results.md``.
"""

from __future__ import annotations

import csv
import re
import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

#: Solver labels in the tables, in column order; ``hqts`` is hqts with its classical router.
LABELS = {"hqts": "hqts", "pyvrp": "PyVRP", "ortools": "OR-Tools", "vroom": "VROOM"}
ORDER = ("hqts", "pyvrp", "ortools", "vroom")

_FAMILY = re.compile(r"^([A-Za-z]+)(\d)")


@dataclass(frozen=True)
class BenchSet:
    """One headline benchmark: a results folder and how to describe it."""

    key: str
    folder: str
    title: str
    limit: str


#: The headline sets of the README and the Benchmarks page (the newest run of each set).
HEADLINE = (
    BenchSet("solomon", "solomon-10s-descent", "Solomon, all 56", "10 s"),
    BenchSet("gh400", "gh400-60s-all3", "Gehring–Homberger 400, all 60", "60 s"),
    BenchSet(
        "gh600",
        "gh600-120s-all3",
        "Gehring–Homberger 600, `_6_1`/`_6_2` of each family (12)",
        "120 s",
    ),
)


@dataclass(frozen=True)
class Run:
    """One row of a results CSV, reduced to what the tables need."""

    instance: str
    solver: str
    distance: float | None
    feasible: bool
    gap: float | None


def family(instance: str) -> str:
    """``"R2"`` for ``R201`` (Solomon) and ``R2_4_1`` (Gehring–Homberger)."""
    m = _FAMILY.match(instance)
    return m.group(1).upper() + m.group(2) if m else instance


def _float(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def read_runs(path: Path) -> list[Run]:
    """The runs of one ``hqts bench`` CSV; ``hqts`` rows of the classical router only."""
    runs = []
    with path.open(newline="", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            solver = rec["solver"]
            if solver == "hqts" and rec.get("router") not in ("", "classical"):
                continue
            runs.append(
                Run(
                    instance=rec["instance"],
                    solver=solver,
                    distance=_float(rec["distance"]),
                    feasible=rec["feasible"].strip().lower() == "true",
                    gap=_float(rec["gap_pct"]),
                )
            )
    return runs


def _mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


def _cell(value: float | None, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def solvers_of(runs: Sequence[Run]) -> list[str]:
    present = {r.solver for r in runs}
    return [s for s in ORDER if s in present]


def mean_gaps(runs: Sequence[Run]) -> dict[tuple[str, str], tuple[float | None, int, int]]:
    """``(family or "all", solver) -> (mean gap, feasible runs, runs)``."""
    gaps: dict[tuple[str, str], list[float]] = defaultdict(list)
    counts: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
    for r in runs:
        for fam in (family(r.instance), "all"):
            counts[fam, r.solver][1] += 1
            if r.feasible:
                counts[fam, r.solver][0] += 1
                if r.gap is not None:
                    gaps[fam, r.solver].append(r.gap)
    return {k: (_mean(gaps[k]), c[0], c[1]) for k, c in counts.items()}


def compare(runs: Sequence[Run], peer: str) -> tuple[int, int, int]:
    """Instances where hqts's mean distance is shorter, equal, longer than ``peer``'s."""
    dist: dict[tuple[str, str], list[float]] = defaultdict(list)
    for r in runs:
        if r.feasible and r.distance is not None:
            dist[r.instance, r.solver].append(r.distance)
    out = [0, 0, 0]
    for inst in sorted({r.instance for r in runs}):
        a, b = dist.get((inst, "hqts")), dist.get((inst, peer))
        if not a or not b:
            continue
        diff = round(sum(a) / len(a) - sum(b) / len(b), 6)
        out[0 if diff < 0 else 1 if diff == 0 else 2] += 1
    return out[0], out[1], out[2]


def family_table(runs: Sequence[Run]) -> str:
    """Mean gap (%) per family and solver, with feasible/runs."""
    solvers = solvers_of(runs)
    table = mean_gaps(runs)
    fams = sorted({family(r.instance) for r in runs}) + ["all"]
    lines = [
        "| family | " + " | ".join(LABELS[s] for s in solvers) + " |",
        "|---|" + "---:|" * len(solvers),
    ]
    for fam in fams:
        cells = []
        for s in solvers:
            gap, ok, n = table.get((fam, s), (None, 0, 0))
            cells.append(f"{_cell(gap)} ({ok}/{n})")
        name = f"**{fam}**" if fam == "all" else fam
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def comparison_lines(runs: Sequence[Run]) -> str:
    """One line per peer: on how many instances hqts is shorter, equal, longer."""
    out = []
    for peer in solvers_of(runs):
        if peer == "hqts":
            continue
        s, e, l = compare(runs, peer)
        out.append(f"- against {LABELS[peer]}: hqts shorter on {s}, equal on {e}, longer on {l}")
    return "\n".join(out) + "\n"


def headline_table(results: Path, sets: Sequence[BenchSet] = HEADLINE) -> str:
    """One row per set: the mean gap of every solver over all instances."""
    lines = [
        "| set | limit per run | hqts | PyVRP | OR-Tools | VROOM | folder |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for bs in sets:
        runs = read_runs(results / bs.folder / "results.csv")
        table = mean_gaps(runs)
        cells = [_cell(table.get(("all", s), (None, 0, 0))[0]) for s in ORDER]
        link = f"`benchmarks/results/{bs.folder}/`"
        lines.append(f"| {bs.title} | {bs.limit} | " + " | ".join(cells) + f" | {link} |")
    return "\n".join(lines) + "\n"


def tsptw_window_table(path: Path) -> str:
    """Routed answers that broke a time window before Fix-Route, per model (paper §V-B)."""
    broke: dict[str, int] = defaultdict(int)
    total: dict[str, int] = defaultdict(int)
    with path.open(newline="", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            if rec["kind"] != "orders":  # "repeat" rows measure determinism, not models
                continue
            total[rec["model"]] += 1
            broke[rec["model"]] += rec["time_violated"] == "True"
    lines = ["| model | broke a window |", "|---|---:|"]
    for model in sorted(total, key=lambda m: (broke[m], m)):
        lines.append(f"| `{model}` | {broke[model]} / {total[model]} |")
    return "\n".join(lines) + "\n"


#: Columns of ``cvrptw-60s/table7.csv`` shown on the page: mean gaps in %.
TABLE7 = (
    ("BKS", "BKS", 1),
    ("hqts/classical gap %", "hqts classical", 2),
    ("hqts/cqm gap %", "hqts cqm (tsptw-arrival, HiGHS)", 2),
    ("ortools gap %", "OR-Tools", 2),
    ("pyvrp gap %", "PyVRP", 2),
    ("paper OR-Tools gap %", "paper OR-Tools", 2),
    ("paper HQTS gap %", "paper HQTS (Leap)", 2),
)


def table7(path: Path) -> str:
    """The paper's Table VII instances, from ``hqts experiment cvrptw``'s ``table7.csv``."""
    lines = [
        "| problem | " + " | ".join(t for _, t, _ in TABLE7) + " |",
        "|---|" + "---:|" * len(TABLE7),
    ]
    with path.open(newline="", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            cells = []
            for col, _, digits in TABLE7:
                value = _float(rec.get(col, ""))
                cells.append("" if value is None else f"{value:.{digits}f}")
            name = rec["Problem"]
            name = "**mean**" if name.lower().startswith("average") else name
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: The scaling runs shown on the page: (folder under ``scaling/``, commit), newest first.
SCALING = (("at-85ac2a4", "85ac2a4"), ("at-157c585", "157c585"), ("at-e00f046", "e00f046"))


def scaling_table(results: Path) -> str:
    """First feasible, return time, memory and distance at 1,000 and 5,000 customers."""
    lines = [
        "| customers | commit | first feasible (solve clock / since start) | returned "
        "| peak memory | iterations | iterations/s | hqts | PyVRP (returned, peak) |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    rows = []
    for folder, commit in SCALING:
        with (results / "scaling" / folder / "scaling.csv").open(encoding="utf-8") as fh:
            for rec in csv.DictReader(fh):
                rows.append((int(rec["customers"]), commit, rec))
    order = {commit: k for k, (_, commit) in enumerate(SCALING)}
    for n, commit, r in sorted(rows, key=lambda t: (t[0], order[t[1]])):
        lines.append(
            f"| {n:,} | `{commit}` | {float(r['hqts_first_feasible_s']):.2f} s / "
            f"{float(r['hqts_first_feasible_since_start_s']):.2f} s "
            f"| {float(r['hqts_return_s']):.2f} s | {int(float(r['hqts_peak_mb'])):,} MB "
            f"| {int(float(r['iterations'])):,} | {float(r['iterations_per_s']):,.0f} "
            f"| {float(r['hqts_distance']):.1f} | {float(r['pyvrp_distance']):.1f} "
            f"({float(r['pyvrp_return_s']):.2f} s, {int(float(r['pyvrp_peak_mb'])):,} MB) |"
        )
    return "\n".join(lines) + "\n"


def write_all(results: Path, out: Path) -> list[Path]:
    """Write every table of the Benchmarks page into ``out``; return the files written."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "headline.md"]
    written[0].write_text(headline_table(results), encoding="utf-8")
    for bs in HEADLINE:
        runs = read_runs(results / bs.folder / "results.csv")
        path = out / f"{bs.key}.md"
        path.write_text(family_table(runs) + "\n" + comparison_lines(runs), encoding="utf-8")
        written.append(path)
    for name, text in (
        ("tsptw.md", tsptw_window_table(results / "tsptw" / "tsptw_results.csv")),
        ("table7.md", table7(results / "cvrptw-60s" / "table7.csv")),
        ("scaling.md", scaling_table(results)),
    ):
        (out / name).write_text(text, encoding="utf-8")
        written.append(out / name)
    return written


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[2]
    for p in write_all(root / "benchmarks" / "results", Path(sys.argv[1])):
        print(p.read_text(encoding="utf-8"))
