"""The anytime part of the bench report: the gap at 10, 25, 50 and 100 % of the limit.

Shown first on the page (issue 31): a user with a 10-second budget reads these curves
before the final gaps. Countable from the page: each curve is a plotly trace with ``meta``
``{"role": "anytime", "solver", "time_limit", "fractions", "gaps", "runs"}``, and the
table's rows carry ``data-solver`` and ``data-limit``.
"""

from __future__ import annotations

from typing import Any

from hqts.experiments.anytime import FRACTIONS, AnytimeSummary
from hqts.report.page import esc, figure_html, require_plotly, route_colour, table_html


def anytime_figure(summary: AnytimeSummary) -> Any:
    """Mean gap (y) against the fraction of the limit (x), one curve per solver and limit.

    A fraction at which some recorded run had no feasible solution yet is plotted over the
    runs that had one, and its hover text says how many.
    """
    go = require_plotly()
    fig = go.Figure()
    for k, g in enumerate(summary.groups, start=1):
        idx = [i for i in range(len(FRACTIONS)) if (g, i) in summary.mean_gap]
        xs = [100 * FRACTIONS[i] for i in idx]
        ys = [summary.mean_gap[(g, i)] for i in idx]
        name = f"{g[0]} ({g[1]:g} s)"
        fig.add_trace(
            go.Scatter(
                x=xs,
                y=ys,
                mode="lines+markers",
                name=esc(name),
                marker={"size": 8, "color": route_colour(k)},
                line={"color": route_colour(k)},
                customdata=[esc(summary.cell(g, i)) for i in idx],
                hovertemplate="%{x:.0f} % of the limit: %{customdata}<extra>"
                + esc(name)
                + "</extra>",
                meta={
                    "role": "anytime",
                    "solver": g[0],
                    "time_limit": g[1],
                    "fractions": [FRACTIONS[i] for i in idx],
                    "gaps": ys,
                    "runs": [list(summary.counts[(g, i)]) for i in idx],
                },
            )
        )
    fig.update_layout(
        template="plotly_white",
        height=330,
        margin={"l": 60, "r": 20, "t": 30, "b": 45},
        legend={"orientation": "h", "x": 0, "y": 1.0, "yanchor": "bottom"},
        xaxis={
            "title": "share of the time limit (%)",
            "tickvals": [100 * f for f in FRACTIONS],
            "range": [0, 105],
        },
        yaxis={"title": "mean gap to BKS (%)", "zeroline": True},
    )
    return fig


def anytime_table(summary: AnytimeSummary) -> str:
    """Mean gap (feasible by then/runs recorded) per solver and limit, one column per fraction."""
    rows = []
    for g in summary.groups:
        tds = "".join(f"<td>{esc(summary.cell(g, i))}</td>" for i in range(len(FRACTIONS)))
        rows.append(
            f'<tr data-solver="{esc(g[0])}" data-limit="{g[1]:g}">'
            f'<td class="text">{esc(g[0])}</td><td>{g[1]:g} s</td>{tds}</tr>'
        )
    head = ["solver", "limit", *(f"gap at {f:.0%}" for f in FRACTIONS)]
    return table_html(head, rows, table_id="anytime-table")


def anytime_section(rows: Any) -> str:
    """The section's HTML, or ``""`` when no row recorded its anytime columns."""
    from hqts.experiments.anytime import summarize_anytime
    from hqts.experiments.reports import order_labels

    summary = summarize_anytime(rows, order_labels)
    if not summary.groups:
        return ""
    return (
        "<h2>Gap at 10/25/50/100 % of the limit</h2>"
        + figure_html(anytime_figure(summary), "anytime")
        + '<p class="note">The best feasible answer each solver held at that share of its '
        "time limit, as a mean gap to the best known over the runs feasible by then "
        "(feasible by then/runs recorded). HQTS's from its history, PyVRP's from its "
        "<code>Result.stats</code>; OR-Tools and VROOM record none.</p>" + anytime_table(summary)
    )
