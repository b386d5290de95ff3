"""The report of one solve: map, per-route timelines and tables, and the run's facts.

Built from the document ``hqts solve --json`` writes
(:func:`hqts.pipeline.result.result_to_dict`) and
the instance it solved. Every drawn element can be counted from the page: plotly traces carry
``meta`` (``role``, ``route``, ``nodes``) and table rows carry ``data-route`` / ``data-node``
and the classes ``stop`` and ``late``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hqts.check.evaluation import CheckReport, check_solution, round_cost
from hqts.io.bks import format_gap
from hqts.model.instance import Instance
from hqts.report.page import (
    LATE,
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
from hqts.report.schedule import RouteSchedule, StopTime, solution_schedule

#: Above this many customers the map drops the customer numbers beside the points.
MAX_LABELLED = 60


def has_coordinates(instance: Instance) -> bool:
    """The instance places its nodes somewhere: not a matrix-only instance (``coords`` None,
    VRPLIB EXPLICIT or VROOM JSON) nor a TSPTW one (all zeros); see
    :attr:`hqts.model.instance.Instance.has_coordinates`."""
    return instance.has_coordinates


def stop_name(node: int, num_depots: int = 1) -> str:
    """How a node is named on the page: ``depot`` (``depot k`` among several depots), or
    ``customer c``."""
    if node < num_depots:
        return "depot" if num_depots == 1 else f"depot {node}"
    return f"customer {node}"


def _depots(sch: RouteSchedule) -> int:
    return 1 if sch.fleet is None else sch.fleet.num_depots


def _colour(sch: RouteSchedule, colours: Mapping[int, str] | None) -> str:
    """The route's colour: its own (``route_colour``), or its depot's or type's on a fleet."""
    return route_colour(sch.index) if colours is None else colours[sch.index]


def stop_hover(stop: StopTime, capacity: float, num_depots: int = 1) -> str:
    """Hover text of a stop: id, window, arrival, start and load."""
    text = (
        f"<b>{stop_name(stop.node, num_depots)}</b><br>window [{stop.ready:g}, {stop.due:g}]"
        f"<br>arrival {stop.arrival:.1f}"
    )
    if stop.wait > 0:
        text += f" (waits {stop.wait:.1f})"
    text += f"<br>service {stop.start:.1f} to {stop.departure:.1f}"
    text += f"<br>load {stop.load:g} / {capacity:g}"
    if stop.late:
        text += f"<br><b>LATE by {stop.lateness:.1f}</b>"
    return text


def _layout(**kw: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "template": "plotly_white",
        "margin": {"l": 60, "r": 20, "t": 40, "b": 45},
        "hoverlabel": {"align": "left"},
        "font": {"size": 12},
    }
    base.update(kw)
    return base


def map_figure(
    instance: Instance,
    schedules: Sequence[RouteSchedule],
    colours: Mapping[int, str] | None = None,
    names: Mapping[int, str] | None = None,
) -> Any:
    """Routes on the plane: a line and a marker trace per route, the depots, late stops as ×.

    ``colours`` and ``names`` (by route number) colour and name the routes of a fleet by
    their depot or type (:mod:`hqts.report.solve_fleet`); by default each route has its own.
    """
    go = require_plotly()
    xy = np.asarray(instance.coords, dtype=float)
    labelled = instance.num_customers <= MAX_LABELLED
    fig = go.Figure()
    for sch in schedules:
        colour = _colour(sch, colours)
        end = [sch.stops[-1].node] if sch.returns else []
        seq = [sch.start_depot, *(s.node for s in sch.customers), *end]
        fig.add_trace(
            go.Scatter(
                x=xy[seq, 0],
                y=xy[seq, 1],
                mode="lines",
                line={"color": colour, "width": 2},
                name=f"route {sch.index}" if names is None else names[sch.index],
                legendgroup=f"r{sch.index}",
                hoverinfo="skip",
                meta={"role": "route", "route": sch.index}
                if colours is None
                else {"role": "route", "route": sch.index, "colour": colour},
            )
        )
        stops = sch.customers
        nodes = [s.node for s in stops]
        fig.add_trace(
            go.Scatter(
                x=xy[nodes, 0],
                y=xy[nodes, 1],
                mode="markers+text" if labelled else "markers",
                text=[str(n) for n in nodes] if labelled else None,
                textposition="top center",
                textfont={"size": 9, "color": "#444"},
                marker={
                    "color": [LATE if s.late else colour for s in stops],
                    "symbol": ["x" if s.late else "circle" for s in stops],
                    "size": [13 if s.late else 8 for s in stops],
                    "line": {"width": 0},
                },
                hovertext=[stop_hover(s, sch.capacity, _depots(sch)) for s in stops],
                hovertemplate="%{hovertext}<extra>route " + str(sch.index) + "</extra>",
                name=f"route {sch.index} stops",
                legendgroup=f"r{sch.index}",
                showlegend=False,
                meta={
                    "role": "stops",
                    "route": sch.index,
                    "nodes": nodes,
                    "late": [s.node for s in stops if s.late],
                },
            )
        )
    if instance.visits is not None:  # optional visits (issue 29): who was left out
        fig.add_trace(_skipped_trace(go, instance, xy, schedules))
    fig.add_trace(_depot_trace(go, instance, xy))
    fig.update_layout(
        **_layout(
            height=640,
            legend={"orientation": "h", "x": 0, "y": 1.0, "yanchor": "bottom"},
            margin={"l": 45, "r": 10, "t": 40, "b": 40},
            xaxis={"title": "x"},
            yaxis={"title": "y", "scaleanchor": "x", "scaleratio": 1},
        )
    )
    return fig


def _skipped_trace(go: Any, instance: Instance, xy: Any, schedules: Sequence[RouteSchedule]) -> Any:
    """The clients left out (no copy served), as grey rings, each with its prize."""
    from hqts.model.windows import left_out_nodes

    routes = [[s.node for s in sch.customers] for sch in schedules]
    visits = instance.visits
    assert visits is not None
    nodes = left_out_nodes(instance, routes)
    if visits.copies is not None:  # one ring per client, at its first copy
        first: dict[int, int] = {}
        for m in nodes:
            first.setdefault(int(visits.copies.client[m]), m)
        nodes = sorted(first.values())
    return go.Scatter(
        x=xy[nodes, 0],
        y=xy[nodes, 1],
        mode="markers",
        marker={"symbol": "circle-open", "size": 7, "color": "#999"},
        name=f"left out ({len(nodes)})",
        hovertext=[
            f"<b>{stop_name(m, instance.num_depots)}</b> left out<br>prize "
            f"{float(visits.prize[m]):g}<br>window [{instance.ready[m]:g}, {instance.due[m]:g}]"
            for m in nodes
        ],
        hovertemplate="%{hovertext}<extra></extra>",
        meta={"role": "skipped", "nodes": [int(m) for m in nodes]},
    )


def _depot_trace(go: Any, instance: Instance, xy: Any) -> Any:
    """The depot as a black square; every depot of a fleet, each named by its node."""
    d = instance.num_depots
    if d == 1:
        return go.Scatter(
            x=[xy[0, 0]],
            y=[xy[0, 1]],
            mode="markers",
            marker={"symbol": "square", "size": 13, "color": "black"},
            name="depot",
            hovertemplate=(
                f"<b>depot</b><br>open [{instance.ready[0]:g}, {instance.due[0]:g}]<extra></extra>"
            ),
            meta={"role": "depot"},
        )
    return go.Scatter(
        x=xy[:d, 0],
        y=xy[:d, 1],
        mode="markers",
        marker={"symbol": "square", "size": 13, "color": "black"},
        name="depots",
        hovertext=[
            f"<b>depot {k}</b><br>open [{instance.ready[k]:g}, {instance.due[k]:g}]"
            for k in range(d)
        ],
        hovertemplate="%{hovertext}<extra></extra>",
        meta={"role": "depot", "nodes": list(range(d))},
    )


def _gantt_range(sch: RouteSchedule) -> list[float]:
    """From leaving the depot to coming back, with room for the lateness labels."""
    lo = sch.depart
    hi = max(sch.end_time, max(s.departure for s in sch.stops))
    span = max(hi - lo, 1.0)
    late_end = max((s.departure for s in sch.late_stops), default=lo)
    return [lo - 0.03 * span, max(hi + 0.03 * span, late_end + 0.12 * span)]


def _hbar(
    go: Any, role: str, route: int, y: list[str], base: list[float], x: list[float],
    width: float, marker: dict[str, Any], name: str, hover: list[str] | None,
) -> Any:  # fmt: skip
    """One horizontal bar trace of a timeline, tagged with its role for the browser tests."""
    extra: dict[str, Any] = {"hoverinfo": "skip"}
    if hover is not None:
        extra = {"hovertext": hover, "hovertemplate": f"%{{hovertext}}<extra>{name}</extra>"}
    return go.Bar(orientation="h", y=y, base=base, x=x, width=width, marker=marker, name=name,
                  meta={"role": role, "route": route}, **extra)  # fmt: skip


def _gantt_bars(
    go: Any, sch: RouteSchedule, labels: list[str], hover: list[str], colour: str
) -> list[Any]:
    """Window, waiting, service and (for late stops) lateness bars."""
    stops, customers = sch.stops, sch.customers
    clabels, chover = labels[: len(customers)], hover[: len(customers)]
    window = {
        "color": ["rgba(214,39,40,0.18)" if s.late else "rgba(120,144,170,0.22)" for s in stops],
        "line": {
            "color": [LATE if s.late else "rgba(90,110,140,0.6)" for s in stops],
            "width": [2 if s.late else 1 for s in stops],
        },
    }
    bars = [
        _hbar(go, "window", sch.index, labels, [s.ready for s in stops],
              [s.due - s.ready for s in stops], 0.7, window, "time window", hover),
        _hbar(go, "wait", sch.index, clabels, [s.arrival for s in customers],
              [s.wait for s in customers], 0.22, {"color": "#b0b0b0"}, "waiting", None),
        _hbar(go, "service", sch.index, clabels, [s.start for s in customers],
              [s.service for s in customers], 0.4, {"color": colour}, "service", chover),
    ]  # fmt: skip
    late = [(lab, s) for lab, s in zip(labels, stops, strict=True) if s.late]
    if late:
        bars.append(
            _hbar(go, "lateness", sch.index, [lab for lab, _ in late], [s.due for _, s in late],
                  [s.lateness for _, s in late], 0.4, {"color": LATE}, "lateness", None)
        )  # fmt: skip
    return bars


def _gantt_marks(go: Any, sch: RouteSchedule, labels: list[str], hover: list[str]) -> list[Any]:
    """Arrival diamonds, the return to the depot, and a red × on every late stop."""
    customers, ret, k = sch.customers, sch.stops[-1], len(sch.customers)
    marks = [
        go.Scatter(
            y=labels[:k], x=[s.arrival for s in customers], mode="markers",
            marker={"symbol": "diamond", "size": 9, "color": "#222"}, name="arrival",
            hovertext=hover[:k], hovertemplate="%{hovertext}<extra>arrival</extra>",
            meta={"role": "arrival", "route": sch.index, "nodes": [s.node for s in customers]},
        ),
    ]  # fmt: skip
    if sch.returns:  # an open route of a fleet ends at its last client
        marks.append(
            go.Scatter(
                y=labels[-1:], x=[ret.arrival], mode="markers",
                marker={"symbol": "square", "size": 9, "color": "black"}, name="back at depot",
                hovertext=hover[-1:], hovertemplate="%{hovertext}<extra></extra>",
                meta={"role": "depot", "route": sch.index},
            )
        )  # fmt: skip
    late = [(lab, s) for lab, s in zip(labels, sch.stops, strict=True) if s.late]
    if late:
        marks.append(
            go.Scatter(
                y=[lab for lab, _ in late], x=[s.start for _, s in late], mode="markers",
                marker={"symbol": "x", "size": 13, "color": LATE}, name="late",
                hovertext=[stop_hover(s, sch.capacity, _depots(sch)) for _, s in late],
                hovertemplate="%{hovertext}<extra>late</extra>",
                meta={"role": "late", "route": sch.index, "nodes": [s.node for _, s in late]},
            )
        )  # fmt: skip
    return marks


def _stop_label(k: int, s: StopTime, num_depots: int) -> str:
    if not s.depot:
        return f"{k}: cust {s.node}"
    return "return to depot" if num_depots == 1 else f"return to depot {s.node}"


def gantt_figure(sch: RouteSchedule, colour: str | None = None) -> Any:
    """The timeline of one route: per stop its window, arrival, waiting and service.

    Rows run top to bottom in visiting order, the return to the depot last. A late stop gets a
    red window, a red bar from its due date to its start of service and a red ×.
    """
    go = require_plotly()
    stops = sch.stops
    d = _depots(sch)
    labels = [_stop_label(k, s, d) for k, s in enumerate(stops, 1)]
    hover = [stop_hover(s, sch.capacity, d) for s in stops]
    bars = _gantt_bars(go, sch, labels, hover, colour or route_colour(sch.index))
    fig = go.Figure()
    for trace in (*bars, *_gantt_marks(go, sch, labels, hover)):
        fig.add_trace(trace)
    for lab, s in zip(labels, stops, strict=True):
        if s.late:
            fig.add_annotation(
                x=s.departure, y=lab, text=f"<b>LATE +{s.lateness:.1f}</b>", showarrow=False,
                xanchor="left", xshift=6, font={"color": LATE, "size": 11},
            )  # fmt: skip
    ticks = [
        f'<span style="color:{LATE}"><b>{lab}</b></span>' if s.late else lab
        for lab, s in zip(labels, stops, strict=True)
    ]
    fig.update_layout(
        **_layout(
            height=90 + 24 * len(stops),
            barmode="overlay",
            title={"text": f"Route {sch.index}: timeline", "font": {"size": 13}},
            xaxis={"title": "time", "range": _gantt_range(sch)},
            yaxis={
                "categoryorder": "array",
                "categoryarray": labels,
                "autorange": "reversed",
                "tickvals": labels,
                "ticktext": ticks,
                "title": "stop",
            },
            legend={"orientation": "h", "y": 1.02, "x": 1, "xanchor": "right", "yanchor": "bottom"},
            margin={"l": 120, "r": 20, "t": 50, "b": 45},
        )
    )
    return fig


def history_figure(doc: Mapping[str, Any], what: str = "distance") -> Any | None:
    """Best feasible distance (a fleet's: cost) against elapsed time; ``None`` without a
    history."""
    go = require_plotly()
    hist = [h for h in doc.get("history") or [] if isinstance(h, Mapping)]
    if not hist:
        return None
    t = [float(h["elapsed_s"]) for h in hist]
    d = [float(h["best_distance"]) for h in hist]
    its = [int(h.get("iteration", 0)) for h in hist]
    runtime = doc.get("runtime_s")
    if isinstance(runtime, (int, float)) and runtime > t[-1]:
        t, d, its = [*t, float(runtime)], [*d, d[-1]], [*its, int(doc.get("iterations") or 0)]
    fig = go.Figure(
        go.Scatter(
            x=t,
            y=d,
            mode="lines+markers",
            line={"shape": "hv", "color": "#1f77b4"},
            customdata=its,
            hovertemplate="%{x:.2f} s, iteration %{customdata}<br>best %{y:.1f}<extra></extra>",
            name=f"best {what}",
            meta={"role": "history"},
        )
    )
    bks = doc.get("bks")
    # A fleet's BKS may be in its source paper's units (HFVRP: costs / 100, about 1e-5 of
    # the cost drawn): drawn only when it is in the units of the curve.
    same_units = what == "distance" or (
        isinstance(bks, (int, float)) and bks > 0 and 0.1 < d[-1] / float(bks) < 10
    )
    if isinstance(bks, (int, float)) and same_units:
        fig.add_hline(
            y=float(bks),
            line_dash="dash",
            line_color="#555",
            annotation_text=f"BKS {bks:g}",
            annotation_position="top left",
        )
    fig.update_layout(
        **_layout(
            height=240,
            showlegend=False,
            margin={"l": 55, "r": 10, "t": 10, "b": 40},
            xaxis={"title": "elapsed (s)"},
            yaxis={"title": f"best {what}"},
        )
    )
    return fig


def _sampler_text(doc: Mapping[str, Any]) -> tuple[str, str]:
    """What the sampler was set to and what ran, and whether a fallback ran."""
    stats = doc.get("stats") or {}
    calls = [c for c in stats.get("calls") or [] if isinstance(c, Mapping)]
    ran = Counter(str(c.get("sampler")) for c in calls if c.get("sampler") is not None)
    configured = doc.get("sampler")
    ran_text = ", ".join(f"{esc(k)} ({v} calls)" for k, v in ran.most_common()) or "none"
    sampler = f"{esc(configured) if configured else 'the router default'}; ran: {ran_text}"
    fell_back = sum(v for k, v in ran.items() if configured and k != configured)
    if fell_back:
        fallback = f'<span class="bad">yes, {fell_back} of {sum(ran.values())} calls</span>'
    else:
        fallback = "no"
    return sampler, fallback


def _source_html(source: object) -> str:
    """The instance file's name, its full path on hover."""
    if not isinstance(source, str) or not source:
        return ""
    return f'<span class="note" title="{esc(source)}">({esc(Path(source).name)})</span>'


def facts(doc: Mapping[str, Any], instance: Instance, check: CheckReport) -> list[tuple[str, str]]:
    """The run's facts as ``(label, html)`` pairs."""
    gap = doc.get("gap_pct")
    bks = doc.get("bks")
    distance = round_cost(instance, check.distance)
    verdict = (
        '<span class="good">feasible</span>'
        if check.feasible
        else f'<span class="bad">INFEASIBLE ({len(check.violations)} violations)</span>'
    )
    dist_text = str(distance)
    claimed = doc.get("distance")
    if isinstance(claimed, (int, float)) and abs(float(claimed) - check.distance) > 1e-3:
        dist_text += f' <span class="bad">(the result says {esc(f"{claimed:g}")})</span>'
    sampler, fallback = _sampler_text(doc)
    stats = doc.get("stats") or {}
    claimed_name = doc.get("instance")
    named = (
        f' <span class="bad">(the result names {esc(claimed_name)})</span>'
        if isinstance(claimed_name, str) and claimed_name != instance.name
        else ""
    )
    limit = doc.get("time_limit_s")
    return [
        ("instance", f"{esc(instance.name)} {_source_html(doc.get('source'))}{named}"),
        ("distance", dist_text),
        ("verdict", verdict),
        ("best known", "none known" if bks is None else esc(f"{float(bks):g}")),
        ("gap to best known", "no best known" if gap is None else f"{format_gap(gap)} %"),
        ("routes", f"{check.num_routes} (at most {instance.num_vehicles})"),
        ("router", esc(doc.get("router") or "")),
        ("formulation", esc(doc.get("formulation") or "none (not a CQM router)")),
        ("sampler", sampler),
        ("fallback ran", fallback),
        ("seed", esc(doc.get("seed", ""))),
        (
            "time",
            f"{float(doc.get('runtime_s') or 0):.2f} s"
            + (f" (limit {float(limit):g} s)" if isinstance(limit, (int, float)) else "")
            + (" <span class='bad'>interrupted</span>" if doc.get("interrupted") else ""),
        ),
        ("iterations", esc(doc.get("iterations", ""))),
        (
            "router calls",
            # Counts, checked as such (hqts.report.validate); escaped all the same.
            f"{esc(stats.get('router_calls', 0))} (+{esc(stats.get('cache_hits', 0))} "
            "answered by the route cache)",
        ),
    ]


def routes_table(schedules: Sequence[RouteSchedule]) -> str:
    """One row per route: stops, load, distance, duration, slack to the tightest window."""
    head = [
        "route",
        "stops",
        "load",
        "distance",
        "start",
        "end",
        "duration",
        "slack (tightest stop)",
        "late stops",
    ]
    rows = []
    for sch in schedules:
        tight = min(sch.stops, key=lambda s: s.slack)
        late = len(sch.late_stops)
        cls = "route late" if late or sch.overloaded else "route"
        load_cls = ' class="late"' if sch.overloaded else ""
        rows.append(
            f'<tr class="{cls}" data-route="{sch.index}">'
            f'<td class="text" data-sort="{sch.index}"><span class="swatch" '
            f'style="background:{route_colour(sch.index)}"></span>route {sch.index}</td>'
            f"<td>{len(sch.customers)}</td>"
            f'<td{load_cls} data-sort="{sort_key(sch.load)}">{sch.load:g} / {sch.capacity:g}</td>'
            f'<td data-sort="{sort_key(sch.distance)}">{fmt(sch.distance)}</td>'
            f"<td>{fmt(sch.depart)}</td><td>{fmt(sch.end_time)}</td>"
            f'<td data-sort="{sort_key(sch.duration)}">{fmt(sch.duration)}</td>'
            f'<td data-sort="{sort_key(tight.slack)}">{fmt(tight.slack)} '
            f"({esc(stop_name(tight.node))})</td>"
            f"<td>{late}</td></tr>"
        )
    return table_html(head, rows, "sortable", text_columns=(0,), table_id="routes-table")


def stops_table(sch: RouteSchedule) -> str:
    """One row per stop of a route, the return to the depot last; late rows are marked."""
    head = ["#", "stop", "ready", "due", "arrival", "wait", "start", "departure", "load", "slack"]
    rows = []
    for k, s in enumerate(sch.stops, start=1):
        cls = ("depot-return" if s.depot else "stop") + (" late" if s.late else "")
        slack = fmt(s.slack) + (f" (LATE by {s.lateness:.1f})" if s.late else "")
        rows.append(
            f'<tr class="{cls}" data-route="{sch.index}" data-node="{s.node}">'
            f"<td>{k}</td><td class='text'>{esc(stop_name(s.node, _depots(sch)))}</td>"
            f"<td>{s.ready:g}</td><td>{s.due:g}</td><td>{fmt(s.arrival)}</td>"
            f"<td>{fmt(s.wait)}</td><td>{fmt(s.start)}</td><td>{fmt(s.departure)}</td>"
            f"<td>{s.load:g}</td><td>{slack}</td></tr>"
        )
    return table_html(head, rows, "stops", text_columns=(1,), table_id=f"stops-{sch.index}")


def list_view(schedules: Sequence[RouteSchedule], colours: Mapping[int, str] | None = None) -> str:
    """The routes as lists of stops, for instances without coordinates."""
    items = []
    for sch in schedules:
        d = _depots(sch)
        first = stop_name(sch.start_depot, d)
        last = stop_name(sch.stops[-1].node, d) if sch.returns else "(open: ends here)"
        stops = " &rarr; ".join(
            f'<span class="stop{" late" if s.late else ""}" data-node="{s.node}">'
            f"{s.node}{' (late)' if s.late else ''}</span>"
            for s in sch.customers
        )
        items.append(
            f'<li data-route="{sch.index}"><span class="swatch" '
            f'style="background:{_colour(sch, colours)}"></span>route {sch.index}: '
            f"{esc(first)} &rarr; {stops} &rarr; {esc(last)}</li>"
        )
    return f'<ol class="route-list" id="route-list">{"".join(items)}</ol>'


def solve_report_html(doc: Mapping[str, Any], instance: Instance) -> str:
    """The whole solve report as one self-contained HTML page.

    Parameters
    ----------
    doc
        The result document of ``hqts solve --json``.
    instance
        The instance the result solves.

    Returns
    -------
    str
        The page.
    """
    routes = [[int(c) for c in r] for r in doc.get("routes") or []]
    colours: dict[int, str] | None = None
    names: dict[int, str] | None = None
    check: CheckReport
    if instance.fleet is not None:
        from hqts.report.solve_fleet import fleet_facts, fleet_routes_table, fleet_view

        # Judged on the vehicle-aligned routes; each route numbered by its vehicle.
        view = fleet_view(doc, instance, doc.get("source"))
        schedules, check = view.schedules, view.check
        colours, names = view.colours, view.names
        rows = fleet_facts(facts(doc, instance, check), doc, instance, view)
        table = fleet_routes_table(instance, view)
    else:
        schedules = solution_schedule(instance, routes)
        check = check_solution(instance, routes)
        rows = facts(doc, instance, check)
        table = routes_table(schedules)
    title = f"hqts solve: {instance.name}"
    side = [facts_html(rows)]
    if check.violations:
        items = "".join(f"<li>{esc(v)}</li>" for v in check.violations)
        side.append(f'<h3>Violations</h3><ul class="violations bad">{items}</ul>')
    what = "distance" if instance.fleet is None else "cost"
    hist = history_figure(doc, what)
    side.append(f"<h3>Best {what} over time</h3>")
    side.append(
        figure_html(hist, "history")
        if hist is not None
        else '<p class="note">The result holds no history.</p>'
    )
    if has_coordinates(instance):
        main = [
            figure_html(map_figure(instance, schedules, colours, names), "map"),
            '<p class="note">Hover a stop for its window, arrival and load; '
            "a red &times; is a stop served after its due date.</p>",
        ]
    else:
        main = [
            '<p class="note">The instance has no coordinates: the routes as lists.</p>',
            list_view(schedules, colours),
        ]
    parts = [
        f"<h1>{esc(title)}</h1>",
        f'<div class="top"><div class="side">{"".join(side)}</div>'
        f'<div class="main">{"".join(main)}</div></div>',
        "<h2>Routes</h2>",
        table,
    ]
    parts.append("<h2>Timelines</h2>")
    parts.append(
        '<p class="note">Per stop: its window (pale bar), the arrival (&#9670;), the waiting '
        "(grey) and the service (coloured); late stops in red.</p>"
    )
    for sch in schedules:
        parts.append(f'<section class="route" data-route="{sch.index}">')
        colour = None if colours is None else colours[sch.index]
        parts.append(figure_html(gantt_figure(sch, colour), f"gantt-{sch.index}"))
        parts.append(
            f"<details><summary>route {sch.index}: schedule table</summary>"
            f"{stops_table(sch)}</details></section>"
        )
    return page_html(title, "\n".join(parts))
