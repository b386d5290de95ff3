"""The HTML page around the reports: one self-contained file, plotly.js inlined once.

Nothing is loaded from the network: the page carries plotly.js, its style sheet and the small
script that sorts tables. Plotly is an optional dependency (``pip install hqts[report]``).
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterable, Sequence
from typing import Any

from hqts.base.errors import HQTSError

#: Route colours, shared by the map and the timelines (plotly's ``D3`` and ``Dark24``).
PALETTE = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
    "#2E91E5",
    "#1CA71C",
    "#DA16FF",
    "#B68100",
    "#750D86",
    "#EB663B",
    "#511CFB",
    "#00A08B",
    "#FB00D1",
    "#6C7C32",
    "#862A16",
)

#: Colour of everything late or infeasible.
LATE = "#d62728"

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.2em 2em;
       color: #222; max-width: 1300px; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; }
h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
h3 { font-size: 1.0em; margin: 1.2em 0 0.3em 0; }
table { border-collapse: collapse; font-size: 0.88em; margin: 0.4em 0; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.6em; text-align: right; }
th { background: #f4f4f4; }
td.text, th.text { text-align: left; }
table.sortable th { cursor: pointer; user-select: none; }
table.sortable th.asc::after { content: " \\25B2"; }
table.sortable th.desc::after { content: " \\25BC"; }
tr.late td, td.late { background: #fde0e0; color: #9b1111; font-weight: 600; }
td.best { background: #e3f4e3; font-weight: 600; }
#instance-table td { white-space: nowrap; }
.top, .pair { display: grid; grid-template-columns: minmax(300px, 420px) minmax(0, 1fr);
             gap: 1.5em; align-items: start; }
.pair { grid-template-columns: minmax(0, 1fr) minmax(0, 1fr); }
.top .side, .top .main, .pair > div { min-width: 0; }
.facts { display: grid; grid-template-columns: max-content auto; gap: 0.15em 1.2em;
         font-size: 0.92em; }
.facts dt { font-weight: 600; }
.facts dd { margin: 0; }
.bad { color: #9b1111; font-weight: 600; }
.good { color: #1d6b1d; font-weight: 600; }
.note { color: #555; font-size: 0.88em; }
.route-list .late { color: #d62728; font-weight: 600; }
.route-list li { margin: 0.2em 0; font-family: ui-monospace, monospace; font-size: 0.9em; }
.swatch { display: inline-block; width: 0.9em; height: 0.9em; border-radius: 2px;
          vertical-align: middle; margin-right: 0.3em; }
details > summary { cursor: pointer; color: #335; font-size: 0.9em; }
"""

#: Sorts a ``table.sortable`` by the clicked column; cells may carry ``data-sort`` numbers.
SORT_JS = """
document.querySelectorAll("table.sortable").forEach(function (table) {
  table.querySelectorAll("thead th").forEach(function (th, col) {
    th.addEventListener("click", function () {
      var asc = !th.classList.contains("asc");
      table.querySelectorAll("thead th").forEach(function (h) {
        h.classList.remove("asc", "desc");
      });
      th.classList.add(asc ? "asc" : "desc");
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      function key(row) {
        var cell = row.cells[col];
        var v = cell.getAttribute("data-sort");
        if (v === null) { return cell.textContent.trim().toLowerCase(); }
        return v === "" ? Infinity : parseFloat(v);
      }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        var c = (typeof x === "number" && typeof y === "number") ? x - y
              : String(x).localeCompare(String(y), undefined, {numeric: true});
        return asc ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""


class ReportUnavailableError(HQTSError):
    """The optional plotting library of the reports is not installed."""


def require_plotly() -> Any:
    """Import plotly's graph objects, or explain how to install them.

    Raises
    ------
    ReportUnavailableError
        When plotly is missing.
    """
    try:
        import plotly.graph_objects as go
    except ModuleNotFoundError:
        raise ReportUnavailableError(
            "HTML reports need plotly: pip install 'hqts[report]'"
        ) from None
    return go


def route_colour(index: int) -> str:
    """The colour of route ``index`` (1-based)."""
    return PALETTE[(index - 1) % len(PALETTE)]


def esc(value: object) -> str:
    """``value`` as HTML text."""
    return html.escape(str(value), quote=True)


def fmt(value: float | int | None, digits: int = 1) -> str:
    """A number for a table cell; blank for ``None`` or a non-finite value."""
    if value is None:
        return ""
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        return ""
    return f"{value:.{digits}f}"


def sort_key(value: float | int | None) -> str:
    """The ``data-sort`` attribute of a numeric cell (blank sorts last)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return repr(float(value))


def figure_html(fig: Any, div_id: str) -> str:
    """A plotly figure as a ``<div>`` drawn by the page's inlined plotly.js."""
    return str(
        fig.to_html(
            full_html=False,
            include_plotlyjs=False,
            div_id=div_id,
            default_width="100%",
            config={"displaylogo": False, "responsive": True},
        )
    )


def table_html(
    head: Sequence[str],
    rows: Iterable[str],
    css_class: str = "",
    text_columns: Sequence[int] = (0,),
    table_id: str | None = None,
) -> str:
    """A table from a header and already rendered ``<tr>`` rows."""
    cells = "".join(
        f'<th class="text">{esc(h)}</th>' if k in text_columns else f"<th>{esc(h)}</th>"
        for k, h in enumerate(head)
    )
    ident = f' id="{esc(table_id)}"' if table_id else ""
    cls = f' class="{esc(css_class)}"' if css_class else ""
    return (
        f"<table{ident}{cls}><thead><tr>{cells}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
    )


def facts_html(facts: Sequence[tuple[str, str]]) -> str:
    """A definition list of ``(label, html value)`` pairs; values are not escaped."""
    items = "".join(f"<dt>{esc(k)}</dt><dd>{v}</dd>" for k, v in facts)
    return f'<dl class="facts">{items}</dl>'


def page_html(title: str, body: str) -> str:
    """The whole page: ``body`` with plotly.js, the style sheet and the sort script inlined.

    Raises
    ------
    ReportUnavailableError
        When plotly is missing.
    """
    require_plotly()
    from plotly.offline import get_plotlyjs

    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(title)}</title><style>{CSS}</style>"
        f'<script type="text/javascript">{get_plotlyjs()}</script>'
        f"</head><body>{body}<script>{SORT_JS}</script></body></html>\n"
    )
