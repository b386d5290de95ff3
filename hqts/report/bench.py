"""The report of a benchmark: where each solver wins or loses, per family and per instance.

Built from the results CSV of ``hqts bench`` (one row per run; the last row of a run counts).
Countable from the page: plotly traces carry ``meta`` (``role``, ``solver``, ``instances``);
the per-instance table's rows carry ``data-instance`` and ``data-best``, and the best
solver's cells the class ``best``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hqts.report.anytime import anytime_section
from hqts.report.page import (
    esc,
    facts_html,
    figure_html,
    fmt,
    page_html,
    require_plotly,
    route_colour,
    sort_key,
    table_html,
)


@dataclass(frozen=True)
class Cell:
    """One solver on one instance, over its runs.

    Attributes
    ----------
    runs, feasible, errors
        Runs, feasible runs, runs that ended in an error.
    gap
        Mean gap to the BKS (%) over feasible runs with a BKS.
    distance
        Mean distance over feasible runs.
    routes
        Mean number of routes over feasible runs.
    runtime
        Mean seconds over runs without error.
    """

    runs: int
    feasible: int
    errors: int
    gap: float | None
    distance: float | None
    routes: float | None
    runtime: float | None


def _mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


def cells(rows: Sequence[Any]) -> dict[tuple[str, str], Cell]:
    """``(instance, solver label) -> Cell`` from :class:`hqts.experiments.RunRow` s."""
    groups: dict[tuple[str, str], list[Any]] = {}
    for r in rows:
        groups.setdefault((r.instance, r.label), []).append(r)
    out: dict[tuple[str, str], Cell] = {}
    for key, sel in groups.items():
        good = [r for r in sel if r.ok and r.feasible and r.distance is not None]
        out[key] = Cell(
            runs=len(sel),
            feasible=len(good),
            errors=sum(not r.ok for r in sel),
            gap=_mean([float(r.gap_pct) for r in good if r.gap_pct is not None]),
            distance=_mean([float(r.distance) for r in good]),
            routes=_mean([float(r.routes) for r in good if r.routes is not None]),
            runtime=_mean([float(r.runtime_s) for r in sel if r.ok and r.runtime_s is not None]),
        )
    return out


def best_solvers(
    table: dict[tuple[str, str], Cell], instance: str, solvers: Sequence[str]
) -> list[str]:
    """The solvers with the lowest mean feasible distance on ``instance`` (ties: all)."""
    scored = [
        (c.distance, s)
        for s in solvers
        if (c := table.get((instance, s))) is not None and c.distance is not None
    ]
    if not scored:
        return []
    low = min(d for d, _ in scored)
    return [s for d, s in scored if d <= low + 1e-6]


def fmt_mean(value: float | None) -> str:
    """A mean that is often a whole number (routes): no decimals then, else one."""
    if value is None:
        return ""
    return f"{value:.0f}" if abs(value - round(value)) < 1e-9 else f"{value:.1f}"


def family_figure(summary: Any) -> Any:
    """Grouped bars: mean gap per family (and ``all``), one bar group per solver."""
    go = require_plotly()
    fig = go.Figure()
    for k, s in enumerate(summary.solvers, start=1):
        fams = [f for f in summary.families if (f, s) in summary.mean_gap]
        fig.add_trace(
            go.Bar(
                # Plotly reads labels as its own HTML subset: file text goes in escaped.
                x=[esc(f) for f in fams],
                y=[summary.mean_gap[(f, s)] for f in fams],
                name=esc(s),
                marker={"color": route_colour(k)},
                customdata=[esc(summary.cell(f, s)) for f in fams],
                hovertemplate="%{x}: %{customdata}<extra>" + esc(s) + "</extra>",
                meta={"role": "family-gap", "solver": s},
            )
        )
    fig.update_layout(
        template="plotly_white",
        barmode="group",
        height=330,
        margin={"l": 60, "r": 20, "t": 30, "b": 45},
        legend={"orientation": "h", "x": 0, "y": 1.0, "yanchor": "bottom"},
        xaxis={"title": "family"},
        yaxis={"title": "mean gap to BKS (%)", "zeroline": True},
    )
    return fig


def scatter_pairs(solvers: Sequence[str]) -> list[tuple[str, str]]:
    """``(hqts label, peer label)`` pairs: each HQTS variant against every other solver."""
    hqts = [s for s in solvers if s.split("/")[0] == "hqts"]
    pairs = []
    for h in hqts:
        for p in solvers:
            if p == h or (p in hqts and solvers.index(p) < solvers.index(h)):
                continue
            pairs.append((h, p))
    return pairs


def scatter_figure(
    table: dict[tuple[str, str], Cell], instances: Sequence[str], solvers: Sequence[str]
) -> Any | None:
    """HQTS's gap (x) against each peer's (y), one point per instance; ``None`` without pairs.

    A point above the diagonal is an instance where HQTS came closer to the BKS.
    """
    go = require_plotly()
    fig = go.Figure()
    values: list[float] = []
    for k, (h, p) in enumerate(scatter_pairs(solvers), start=1):
        pts = [
            (i, ch.gap, cp.gap)
            for i in instances
            if (ch := table.get((i, h))) is not None
            and (cp := table.get((i, p))) is not None
            and ch.gap is not None
            and cp.gap is not None
        ]
        if not pts:
            continue
        values += [v for _, a, b in pts for v in (a, b) if v is not None]
        fig.add_trace(
            go.Scatter(
                x=[a for _, a, _ in pts],
                y=[b for _, _, b in pts],
                mode="markers",
                marker={"size": 9, "color": route_colour(k + 1)},
                name=esc(f"{p} vs {h}"),
                text=[esc(i) for i, _, _ in pts],
                hovertemplate=(
                    "<b>%{text}</b><br>"
                    + esc(h)
                    + " %{x:.2f} %<br>"
                    + esc(p)
                    + " %{y:.2f} %<extra></extra>"
                ),
                meta={"role": "scatter", "x": h, "y": p, "instances": [i for i, _, _ in pts]},
            )
        )
    if not values:
        return None
    lo, hi = min(0.0, min(values)), max(values)
    pad = 0.05 * max(hi - lo, 1.0)
    fig.add_trace(
        go.Scatter(
            x=[lo - pad, hi + pad],
            y=[lo - pad, hi + pad],
            mode="lines",
            line={"dash": "dot", "color": "#888"},
            name="equal gap",
            hoverinfo="skip",
            meta={"role": "diagonal"},
        )
    )
    fig.update_layout(
        template="plotly_white",
        height=520,
        margin={"l": 60, "r": 20, "t": 30, "b": 45},
        legend={"orientation": "h", "x": 0, "y": 1.0, "yanchor": "bottom"},
        xaxis={"title": "HQTS gap to BKS (%)", "range": [lo - pad, hi + pad]},
        yaxis={"title": "peer's gap to BKS (%)", "range": [lo - pad, hi + pad]},
    )
    return fig


def summary_table(summary: Any) -> str:
    """Mean gap per family and solver, with feasible/runs."""
    rows = []
    for fam in summary.families:
        cells_ = "".join(f"<td>{esc(summary.cell(fam, s))}</td>" for s in summary.solvers)
        rows.append(f'<tr data-family="{esc(fam)}"><td class="text">{esc(fam)}</td>{cells_}</tr>')
    return table_html(["family", *summary.solvers], rows, table_id="family-table")


def instance_table(
    table: dict[tuple[str, str], Cell],
    instances: Sequence[str],
    solvers: Sequence[str],
    bks: dict[str, float | None],
) -> str:
    """Per instance: gap, routes and runtime per solver; the best solver's cells marked."""
    from hqts.experiments.runs import family

    head = ["instance", "family", "BKS"]
    for s in solvers:
        head += [f"{s} gap %", f"{s} routes", f"{s} time s"]
    head.append("best")
    rows = []
    for inst in instances:
        best = best_solvers(table, inst, solvers)
        tds = [
            f'<td class="text">{esc(inst)}</td>',
            f'<td class="text">{esc(family(inst))}</td>',
            f'<td data-sort="{sort_key(bks.get(inst))}">{fmt(bks.get(inst))}</td>',
        ]
        for s in solvers:
            c = table.get((inst, s))
            mark = ' class="best"' if s in best else ""
            if c is None:
                tds += ['<td data-sort=""></td>'] * 3
                continue
            gap = fmt(c.gap, 2)
            if c.feasible < c.runs:
                gap += f" ({c.feasible}/{c.runs})"
            if s in best:
                gap = "&#9733; " + gap
            tds += [
                f'<td{mark} data-sort="{sort_key(c.gap)}">{gap}</td>',
                f'<td data-sort="{sort_key(c.routes)}">{fmt_mean(c.routes)}</td>',
                f'<td data-sort="{sort_key(c.runtime)}">{fmt(c.runtime, 1)}</td>',
            ]
        tds.append(f'<td class="text">{esc(", ".join(best))}</td>')
        rows.append(
            f'<tr class="instance" data-instance="{esc(inst)}" data-best="{esc("|".join(best))}">'
            + "".join(tds)
            + "</tr>"
        )
    return table_html(
        head, rows, "sortable", text_columns=(0, 1, len(head) - 1), table_id="instance-table"
    )


def bench_report_html(csv_path: str | Path) -> str:
    """The whole bench report of a results CSV as one self-contained HTML page.

    Parameters
    ----------
    csv_path
        A results CSV written by ``hqts bench``.

    Returns
    -------
    str
        The page.
    """
    from hqts.experiments.reports import order_labels, summarize
    from hqts.experiments.results import ResultsCSV

    path = Path(csv_path)
    rows = ResultsCSV(path).latest()
    title = f"hqts bench: {path.name}"
    parts = [f"<h1>{esc(title)}</h1>"]
    if not rows:
        parts.append('<p class="note">The CSV holds no complete run.</p>')
        return page_html(title, "\n".join(parts))
    solvers = order_labels(r.label for r in rows)
    instances = list(dict.fromkeys(r.instance for r in rows))
    limits = sorted({r.time_limit for r in rows})
    seeds = sorted({r.seed for r in rows})
    table = cells(rows)
    bks = {r.instance: r.bks for r in rows}
    summary = summarize(rows)
    parts.append(
        facts_html(
            [
                ("runs", f"{len(rows)} ({sum(not r.ok for r in rows)} with an error)"),
                ("instances", str(len(instances))),
                ("solvers", esc(", ".join(solvers))),
                ("seeds", esc(", ".join(str(s) for s in seeds))),
                ("time limit", esc(", ".join(f"{t:g} s" for t in limits))),
            ]
        )
    )
    # First on the page: how good an answer is early (issue 31, a 10-second budget).
    parts.append(anytime_section(rows))
    scatter = scatter_figure(table, instances, solvers)
    if scatter is None:
        peers = '<p class="note">No instance has a gap from HQTS and a peer.</p>'
    else:
        peers = figure_html(scatter, "scatter") + (
            '<p class="note">One point per instance: above the diagonal, HQTS came '
            "closer to the best known distance.</p>"
        )
    parts.append(
        '<div class="pair"><div><h2>Mean gap per family</h2>'
        + figure_html(family_figure(summary), "family-gap")
        + summary_table(summary)
        + f"</div><div><h2>HQTS against its peers</h2>{peers}</div></div>"
    )
    parts.append("<h2>Per instance</h2>")
    parts.append(
        '<p class="note">Means over the seeds; gap and routes over feasible runs '
        "(feasible/runs when some failed). &#9733; marks the lowest mean distance. "
        "Click a column to sort.</p>"
    )
    parts.append(instance_table(table, instances, solvers, bks))
    return page_html(title, "\n".join(parts))
