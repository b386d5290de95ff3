"""HTML reports (issue #17): the schedule against the checker, bad input, and the pages as
drawn by headless Chromium.

The browser tests need ``playwright`` (the Python client only; no browser download) and the
system's Chromium (``apt-get install chromium``); they skip, saying which is missing, without
them. With ``HQTS_SCREENSHOT_DIR=docs`` they also write the README's screenshots there.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import time
from collections.abc import Iterator
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hqts.check.evaluation import check_solution, evaluate_route
from hqts.cli import main
from hqts.io import read_instance
from hqts.model.generator import demo_instance_path
from hqts.model.instance import Instance
from hqts.pipeline.result import Result, RunStats, result_to_dict
from hqts.report.schedule import route_schedule, solution_schedule

pytest.importorskip("plotly", reason="the HTML reports need plotly (pip install hqts[report])")

#: A feasible solution of the bundled demo instance (distance 815.2, 5 routes).
FEASIBLE = [
    [22, 23, 14, 4, 10, 17, 15, 13, 6, 8, 19, 12, 40],
    [21, 34, 18, 9, 20, 36, 25, 32, 31],
    [27, 39, 24],
    [26, 7, 1, 30, 29, 33, 38],
    [2, 11, 5, 3, 16, 28, 37, 35],
]
#: The same with 32 and 25 swapped on route 2: customer 25 starts 14.6 after its due date.
INFEASIBLE = [FEASIBLE[0], [21, 34, 18, 9, 20, 36, 32, 25, 31], *FEASIBLE[2:]]
LATE_ROUTE, LATE_NODE = 2, 25

#: A real benchmark CSV of the project (Solomon, 60 s per run; see benchmarks/README.md).
BENCH_CSV = Path(__file__).resolve().parents[2] / "benchmarks/results/solomon-60s/results.csv"

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def demo() -> Instance:
    return read_instance(demo_instance_path())


def result_doc(instance: Instance, routes: list[list[int]]) -> dict[str, Any]:
    """The document ``hqts solve --json`` would write for these routes."""
    check = check_solution(instance, routes)
    result = Result(
        instance=instance.name,
        routes=tuple(tuple(r) for r in routes),
        distance=check.distance,
        feasible=check.feasible,
        runtime_s=2.4,
        iterations=12800,
        seed=0,
        router="classical",
        stats=RunStats(calls=[{"router": "classical", "sampler": "dp", "cache_hit": False}]),
        history=[(0.002, 0, 855.9), (0.09, 400, 816.0), (0.17, 800, check.distance)],
    )
    extra = {"rounding": instance.rounding, "source": str(instance.source), "sampler": None}
    return result_to_dict(result, None, None, extra)


class _Tags(HTMLParser):
    """Collects ``(tag, attributes)`` of every start tag."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))


def tags(html: str) -> list[tuple[str, dict[str, str | None]]]:
    parser = _Tags()
    parser.feed(html)
    return parser.tags


def classes(attrs: dict[str, str | None]) -> set[str]:
    return set((attrs.get("class") or "").split())


# ----------------------------------------------------------------------- the schedule


def test_schedule_agrees_with_the_checker_on_random_solutions(demo: Instance) -> None:
    rng = np.random.default_rng(17)
    n = demo.num_customers
    late_seen = 0
    for _ in range(60):
        perm = [int(c) for c in rng.permutation(np.arange(1, n + 1))]
        cuts = sorted(int(c) for c in rng.choice(np.arange(1, n), size=4, replace=False))
        routes = [perm[a:b] for a, b in zip([0, *cuts], [*cuts, n], strict=True)]
        check = check_solution(demo, routes)
        for sch, rep in zip(solution_schedule(demo, routes), check.routes, strict=True):
            assert {s.node for s in sch.late_stops} == {s.customer for s in rep.late_stops}
            assert sch.distance == pytest.approx(rep.distance)
            for mine, theirs in zip(sch.stops, rep.stops, strict=True):
                assert mine.node == theirs.customer
                assert mine.arrival == pytest.approx(theirs.arrival)
                assert mine.start == pytest.approx(theirs.start)
                assert mine.lateness == pytest.approx(theirs.lateness)
                assert mine.load == pytest.approx(theirs.load)
            late_seen += len(sch.late_stops)
        schedule_late = any(s.late_stops for s in solution_schedule(demo, routes))
        checker_late = any("after its due date" in v for v in check.violations)
        assert schedule_late == checker_late
    assert late_seen > 0  # random routes do break windows: the comparison was not vacuous


def test_schedule_of_the_deliberately_late_route(demo: Instance) -> None:
    sch = route_schedule(demo, INFEASIBLE[LATE_ROUTE - 1], LATE_ROUTE)
    assert [s.node for s in sch.late_stops] == [LATE_NODE]
    late = sch.late_stops[0]
    assert late.lateness == pytest.approx(14.6)
    assert late.slack == pytest.approx(-14.6)
    assert sch.slack == pytest.approx(-14.6)
    # waiting, service and the return follow the checker's clock
    rep = evaluate_route(demo, INFEASIBLE[LATE_ROUTE - 1])
    assert sch.end_time == pytest.approx(rep.stops[-1].arrival)
    assert sch.duration == pytest.approx(rep.stops[-1].arrival - demo.ready[0])
    assert all(s.wait >= 0 and s.start >= s.ready for s in sch.customers)


# --------------------------------------------------------------------- pages as text


def test_solve_report_marks_routes_stops_and_the_late_one(demo: Instance, tmp_path: Path) -> None:
    from hqts.report import write_solve_html

    out = write_solve_html(tmp_path / "r.html", result_doc(demo, INFEASIBLE), demo)
    html = out.read_text(encoding="utf-8")
    found = tags(html)
    assert not [a for t, a in found if t in ("script", "img", "link") and a.get("src")]
    assert not [a for t, a in found if t == "link"]
    assert "Plotly.newPlot" in html and 'id="map"' in html
    stop_rows = [a for t, a in found if t == "tr" and "stop" in classes(a)]
    assert len(stop_rows) == sum(len(r) for r in INFEASIBLE)
    late_rows = [a for a in stop_rows if "late" in classes(a)]
    assert [(a["data-route"], a["data-node"]) for a in late_rows] == [
        (str(LATE_ROUTE), str(LATE_NODE))
    ]
    assert len([a for t, a in found if t == "section" and "route" in classes(a)]) == 5
    assert "INFEASIBLE" in html and "customer 25 starts service" in html


def test_solve_report_marks_an_overloaded_route(demo: Instance, tmp_path: Path) -> None:
    from hqts.report import write_solve_html

    merged = [FEASIBLE[2] + FEASIBLE[3], *FEASIBLE[:2], FEASIBLE[4]]  # load 51 + 149 = 200
    heavy = [FEASIBLE[0] + FEASIBLE[2], FEASIBLE[1], FEASIBLE[3], FEASIBLE[4]]  # 196 + 51
    for routes, overloaded in ((merged, False), (heavy, True)):
        html = write_solve_html(tmp_path / "r.html", result_doc(demo, routes), demo).read_text()
        found = tags(html)
        first = next(a for t, a in found if t == "tr" and a.get("data-route") == "1")
        assert ("late" in classes(first)) == (
            overloaded or bool(route_schedule(demo, routes[0]).late_stops)
        )
        assert ("exceeds capacity" in html) == overloaded
        assert ('<td class="late" data-sort="247.0">247 / 200</td>' in html) == overloaded


def test_solve_report_without_coordinates_lists_the_routes(demo: Instance, tmp_path: Path) -> None:
    from hqts.report import write_solve_html

    flat = Instance(
        name="matrix-only",
        coords=np.zeros_like(demo.coords),
        demand=demo.demand,
        ready=demo.ready,
        due=demo.due,
        service=demo.service,
        capacity=demo.capacity,
        num_vehicles=demo.num_vehicles,
        distance=demo.distance,
    )
    html = write_solve_html(tmp_path / "r.html", result_doc(demo, FEASIBLE), flat).read_text()
    found = tags(html)
    items = [a for t, a in found if t == "li" and a.get("data-route")]
    assert len(items) == len(FEASIBLE)
    assert len([a for t, a in found if t == "span" and "stop" in classes(a)]) == 40
    assert 'id="map"' not in html


def test_hqts_report_cli_on_a_result_json(demo: Instance, tmp_path: Path) -> None:
    res = tmp_path / "result.json"
    res.write_text(json.dumps(result_doc(demo, FEASIBLE)))
    assert main(["report", str(res), "-o", str(tmp_path / "out.html")]) == 0
    assert (tmp_path / "out.html").stat().st_size > 1_000_000  # plotly.js is inlined
    assert main(["report", str(res)]) == 0  # default: beside the input
    assert (tmp_path / "result.html").is_file()


def _bad(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    return err


@pytest.mark.parametrize(
    "content",
    [
        "hello\nworld\n",
        "",
        '{"instance": "x"}',
        "[1, 2, 3]",
        '{"routes": [[1, "a"]]}',
        "a,b,c\n1,2,3\n",
        "{not json",
    ],
)
def test_report_on_a_file_that_is_neither_exits_2(
    content: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text(content)
    err = _bad(capsys, ["report", str(bad), "-o", str(tmp_path / "o.html")])
    assert err.startswith(f"hqts: {bad}: ") or err.startswith(f"hqts: {bad}:1: not valid JSON")
    assert not (tmp_path / "o.html").exists()


def test_report_on_binary_and_missing_files_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blob = tmp_path / "x.png"
    blob.write_bytes(b"\x89PNG\r\n\x1a\n\0\0\0")
    assert "binary" in _bad(capsys, ["report", str(blob), "-o", str(tmp_path / "o.html")])
    gone = tmp_path / "nope.json"
    assert "no such file" in _bad(capsys, ["report", str(gone), "-o", str(tmp_path / "o.html")])


def test_report_says_where_it_looked_for_the_instance(
    demo: Instance, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = result_doc(demo, FEASIBLE)
    doc["source"] = "/no/such/dir/demo.vrp"
    res = tmp_path / "result.json"
    res.write_text(json.dumps(doc))
    out = tmp_path / "o.html"
    err = _bad(capsys, ["report", str(res), "-o", str(out)])
    assert "/no/such/dir/demo.vrp" in err and "--instance" in err
    assert not out.exists()
    missing = tmp_path / "missing.vrp"
    err = _bad(capsys, ["report", str(res), "-o", str(out), "--instance", str(missing)])
    assert str(missing) in err
    assert main(["report", str(res), "-o", str(out), "--instance", str(demo_instance_path())]) == 0
    assert out.is_file()
    doc["instance"] = "R101"  # a result of another instance with as many customers
    res.write_text(json.dumps(doc))
    assert main(["report", str(res), "-o", str(out), "--instance", str(demo_instance_path())]) == 0
    assert "(the result names R101)" in out.read_text(encoding="utf-8")


def test_report_finds_a_relative_instance_beside_the_json(
    demo: Instance, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "inst").mkdir()
    shutil.copy(demo_instance_path(), tmp_path / "inst" / "demo.vrp")
    doc = result_doc(demo, FEASIBLE)
    doc["source"] = "inst/demo.vrp"
    (tmp_path / "result.json").write_text(json.dumps(doc))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert main(["report", str(tmp_path / "result.json"), "-o", "r.html"]) == 0
    assert (elsewhere / "r.html").stat().st_size > 1_000_000


def test_report_rejects_an_instance_the_routes_do_not_fit(
    demo: Instance, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = result_doc(demo, [*FEASIBLE, [41, 99]])
    res = tmp_path / "result.json"
    res.write_text(json.dumps(doc))
    err = _bad(capsys, ["report", str(res), "-o", str(tmp_path / "o.html")])
    assert "customers 1..40" in err and "[41, 99]" in err


def _bench_csv(tmp_path: Path) -> Path:
    from hqts.experiments.results import ResultsCSV
    from hqts.experiments.runs import RunRow

    store = ResultsCSV(tmp_path / "bench.csv")
    runs = [
        # instance, solver, router, seed, distance, routes, feasible, error
        ("C101", "hqts", "classical", 1, 828.9, 10, True, ""),
        ("C101", "hqts", "classical", 2, 828.9, 10, True, ""),
        ("C101", "ortools", "", 1, 827.3, 10, True, ""),
        ("C101", "ortools", "", 2, 827.3, 10, True, ""),
        ("R101", "hqts", "classical", 1, 1650.0, 20, True, ""),
        ("R101", "hqts", "classical", 2, 1660.0, 20, True, ""),
        ("R101", "ortools", "", 1, 1700.0, 21, True, ""),
        ("R101", "ortools", "", 2, None, None, False, "TimeoutError"),
        ("RC201", "hqts", "classical", 1, 1300.0, 9, False, ""),
        ("RC201", "ortools", "", 1, 1290.0, 9, True, ""),
    ]
    bks = {"C101": 827.3, "R101": 1637.7, "RC201": 1261.8}
    for inst, solver, router, seed, dist, routes, feas, error in runs:
        gap = 100 * (dist - bks[inst]) / bks[inst] if feas and dist is not None else None
        store.append(
            RunRow(
                inst, solver, router, seed, 10.0, dist, routes, feas, bks[inst], gap, 10.0, error
            )
        )
    return store.path


def test_bench_report_marks_each_instance_best_solver(tmp_path: Path) -> None:
    from hqts.report import write_bench_html

    html = write_bench_html(tmp_path / "b.html", _bench_csv(tmp_path)).read_text()
    rows = {
        a["data-instance"]: a["data-best"]
        for t, a in tags(html)
        if t == "tr" and a.get("data-instance")
    }
    assert rows == {"C101": "ortools", "R101": "hqts/classical", "RC201": "ortools"}
    assert html.count('class="best"') == 3
    assert '"role":"scatter"' in html


def test_bench_writes_the_html_report_beside_the_csv(tmp_path: Path) -> None:
    from hqts.cli.bench import write_bench_html_if_possible

    csv_path = _bench_csv(tmp_path)
    assert write_bench_html_if_possible(csv_path) == tmp_path / "bench.html"
    assert (tmp_path / "bench.html").stat().st_size > 1_000_000


@pytest.mark.slow
def test_hqts_bench_writes_out_html(tmp_path: Path) -> None:
    out = tmp_path / "b.csv"
    argv = [
        "bench",
        str(demo_instance_path()),
        "--solvers",
        "hqts",
        "--time-limit",
        "1",
        "--seeds",
        "1",
        "--out",
        str(out),
        "--quiet",
    ]
    assert main(argv) == 0
    html = (tmp_path / "b.html").read_text(encoding="utf-8")
    assert 'data-instance="demo"' in html  # the bench names an instance by its file stem


# ------------------------------------------------------------------- in a browser


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """Headless system Chromium through playwright; skips, saying why, when either is missing."""
    try:
        from playwright.sync_api import sync_playwright
    except ModuleNotFoundError:
        pytest.skip("playwright is not installed (pip install playwright; no browser download)")
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("Chromium is not installed (apt-get install -y chromium chromium-driver)")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS, headless=True)
        try:
            yield b
        finally:
            b.close()


class Rendered:
    """A page loaded in Chromium, with what went wrong while loading it."""

    def __init__(self, page: Any, errors: list[str], requests: list[str]) -> None:
        self.page = page
        self.errors = errors
        self.requests = requests

    def traces(self, div: str) -> list[dict[str, Any]]:
        """Per drawn trace of a plotly ``div``: its ``meta``, SVG points and bars."""
        return list(
            self.page.evaluate(
                """(div) => [...document.querySelectorAll('#' + div + ' g.trace')].map(g => {
                    const cd = g.__data__;
                    const t = cd && cd[0] && cd[0].trace;
                    return {meta: t ? t.meta : null,
                            points: g.querySelectorAll('path.point').length,
                            bars: g.querySelectorAll('g.point path').length};
                })""",
                div,
            )
        )


def render(browser: Any, html: Path, shot: Path | None = None) -> Rendered:
    """Open ``html`` with the network cut off; wait until every plotly figure is drawn."""
    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    errors: list[str] = []
    requests: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))

    def route(r: Any) -> None:
        if r.request.url.startswith("file://"):
            r.continue_()
        else:
            requests.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.goto(html.resolve().as_uri())
    page.wait_for_function(
        "[...document.querySelectorAll('.plotly-graph-div')]"
        ".every(d => d._fullLayout && d.querySelector('svg.main-svg'))",
        timeout=30_000,
    )
    if shot is not None:
        page.screenshot(path=str(shot), full_page=True)
    return Rendered(page, errors, requests)


def screenshot_dir(tmp_path: Path) -> Path:
    """Where the README's screenshots go: ``$HQTS_SCREENSHOT_DIR`` when set, else tmp."""
    target = os.environ.get("HQTS_SCREENSHOT_DIR")
    return Path(target) if target else tmp_path


def save_small_png(
    page: Any, path: Path, clip: dict[str, float] | None = None, selector: str | None = None
) -> Path:
    """A screenshot of the page (or one element), reduced to a 256-colour PNG."""
    from PIL import Image

    raw = path.with_suffix(".raw.png")
    if selector is not None:
        page.locator(selector).screenshot(path=str(raw))
    else:
        page.screenshot(path=str(raw), clip=clip, full_page=True)
    with Image.open(raw) as im:
        im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(
            path, optimize=True
        )
    raw.unlink()
    return path


@pytest.mark.browser
def test_solve_report_in_chromium(browser: Any, demo: Instance, tmp_path: Path) -> None:
    html = tmp_path / "solve.html"
    started = time.perf_counter()
    code = main(
        [
            "solve",
            "--iterations",
            "3000",
            "--seed",
            "1",
            "--quiet",
            "--json",
            str(tmp_path / "r.json"),
            "--html",
            str(html),
        ]
    )
    assert code == 0
    doc = json.loads((tmp_path / "r.json").read_text())
    routes = doc["routes"]
    shown = render(browser, html, tmp_path / "solve-full.png")
    assert shown.errors == [] and shown.requests == []
    traces = shown.traces("map")
    stops = [t for t in traces if t["meta"] and t["meta"]["role"] == "stops"]
    lines = [t for t in traces if t["meta"] and t["meta"]["role"] == "route"]
    assert len(stops) == len(lines) == len(routes)
    assert [t["meta"]["nodes"] for t in stops] == routes
    assert [t["points"] for t in stops] == [len(r) for r in routes]
    gantts = shown.page.evaluate("document.querySelectorAll('[id^=gantt-]').length")
    assert gantts == len(routes)
    for k, r in enumerate(routes, start=1):
        arrivals = [t for t in shown.traces(f"gantt-{k}") if t["meta"]["role"] == "arrival"]
        assert [t["points"] for t in arrivals] == [len(r)]
        assert not [t for t in shown.traces(f"gantt-{k}") if t["meta"]["role"] == "late"]
    assert shown.page.locator("tr.stop").count() == sum(len(r) for r in routes)
    assert shown.page.locator("tr.late").count() == 0
    assert (tmp_path / "solve-full.png").stat().st_size > 10_000
    # hovering a stop on the map shows its id, window, arrival and load
    page = shown.page
    curve = page.evaluate(
        "document.getElementById('map')._fullData.findIndex("
        "t => t.meta && t.meta.role === 'stops' && t.meta.route === 1)"
    )
    point = len(routes[0]) // 2
    page.evaluate(f"Plotly.Fx.hover('map', [{{curveNumber: {curve}, pointNumber: {point}}}])")
    hover = page.evaluate("document.querySelector('#map .hoverlayer').textContent")
    s = route_schedule(demo, routes[0]).stops[point]
    for text in (
        f"customer {s.node}",
        f"window [{s.ready:g}, {s.due:g}]",
        f"arrival {s.arrival:.1f}",
        f"load {s.load:g} / 200",
    ):
        assert text in hover, hover
    png = save_small_png(
        page,
        screenshot_dir(tmp_path) / "report-solve.png",
        clip={"x": 0, "y": 0, "width": 1280, "height": 1080},
    )
    assert 10_000 < png.stat().st_size < 300_000
    print(f"solve + report + render: {time.perf_counter() - started:.1f} s")


@pytest.mark.browser
def test_late_stop_is_marked_in_chromium(browser: Any, demo: Instance, tmp_path: Path) -> None:
    from hqts.report import write_solve_html

    html = write_solve_html(tmp_path / "late.html", result_doc(demo, INFEASIBLE), demo)
    shown = render(browser, html, tmp_path / "late-full.png")
    assert shown.errors == [] and shown.requests == []
    page = shown.page
    # the map: the late stop drawn as a red x within its route
    stops = [t for t in shown.traces("map") if t["meta"] and t["meta"]["role"] == "stops"]
    assert [t["meta"]["late"] for t in stops] == [[], [LATE_NODE], [], [], []]
    symbol = page.evaluate(
        """([route, node]) => {
            const tr = document.getElementById('map')._fullData.find(
                t => t.meta && t.meta.role === 'stops' && t.meta.route === route);
            return tr.marker.symbol[tr.meta.nodes.indexOf(node)];
        }""",
        [LATE_ROUTE, LATE_NODE],
    )
    assert symbol == "x"
    # the timeline: one late marker, on the late stop, and a lateness bar
    gantt = shown.traces(f"gantt-{LATE_ROUTE}")
    late = [t for t in gantt if t["meta"]["role"] == "late"]
    assert [(t["meta"]["nodes"], t["points"]) for t in late] == [([LATE_NODE], 1)]
    assert [t["bars"] for t in gantt if t["meta"]["role"] == "lateness"] == [1]
    for k in (1, 3, 4, 5):
        assert not [t for t in shown.traces(f"gantt-{k}") if t["meta"]["role"] == "late"]
    # the table: the row is marked and shown in red
    row = page.locator(f'tr.stop[data-route="{LATE_ROUTE}"][data-node="{LATE_NODE}"]')
    assert "late" in (row.get_attribute("class") or "")
    assert page.locator("tr.stop.late").count() == 1
    colour = row.locator("td").first.evaluate("td => getComputedStyle(td).color")
    assert colour == "rgb(155, 17, 17)"
    # hovering the late stop on the map shows its id, window, arrival and load
    curve = page.evaluate(
        f"document.getElementById('map')._fullData.findIndex("
        f"t => t.meta && t.meta.role === 'stops' && t.meta.route === {LATE_ROUTE})"
    )
    point = INFEASIBLE[LATE_ROUTE - 1].index(LATE_NODE)
    page.evaluate(f"Plotly.Fx.hover('map', [{{curveNumber: {curve}, pointNumber: {point}}}])")
    hover = page.evaluate("document.querySelector('#map .hoverlayer').textContent")
    sch = route_schedule(demo, INFEASIBLE[LATE_ROUTE - 1], LATE_ROUTE)
    s = next(s for s in sch.stops if s.node == LATE_NODE)
    for text in (
        f"customer {LATE_NODE}",
        f"window [{s.ready:g}, {s.due:g}]",
        f"arrival {s.arrival:.1f}",
        f"load {s.load:g} / 200",
        "LATE by 14.6",
    ):
        assert text in hover, hover
    # the README's screenshot of a timeline: the late route's
    timeline = save_small_png(
        page,
        screenshot_dir(tmp_path) / "report-solve-timeline.png",
        selector=f'section[data-route="{LATE_ROUTE}"]',
    )
    assert 5_000 < timeline.stat().st_size < 300_000


def _expected_best(path: Path) -> dict[str, set[str]]:
    """Per instance, the labels with the lowest mean feasible distance (read with csv only)."""
    dists: dict[tuple[str, str], list[float]] = {}
    with path.open(newline="") as fh:
        for rec in csv.DictReader(fh):
            label = rec["solver"] + (f"/{rec['router']}" if rec["router"] else "")
            if rec["error"] or rec["feasible"] != "true" or not rec["distance"]:
                continue
            dists.setdefault((rec["instance"], label), []).append(float(rec["distance"]))
    means = {k: sum(v) / len(v) for k, v in dists.items()}
    best: dict[str, set[str]] = {}
    for inst in {i for i, _ in means}:
        low = min(d for (i, _), d in means.items() if i == inst)
        best[inst] = {s for (i, s), d in means.items() if i == inst and d <= low + 1e-6}
    return best


@pytest.mark.browser
def test_bench_report_in_chromium(browser: Any, tmp_path: Path) -> None:
    if not BENCH_CSV.is_file():
        pytest.skip(f"{BENCH_CSV} is not in this checkout")
    html = tmp_path / "bench.html"
    assert main(["report", str(BENCH_CSV), "-o", str(html)]) == 0
    shown = render(browser, html, tmp_path / "bench-full.png")
    assert shown.errors == [] and shown.requests == []
    page = shown.page
    expected = _expected_best(BENCH_CSV)
    rows = page.locator("#instance-table tbody tr")
    assert rows.count() == len(expected)
    marked = page.evaluate(
        """() => Object.fromEntries([...document.querySelectorAll('#instance-table tbody tr')]
               .map(r => [r.dataset.instance, r.dataset.best.split('|')]))"""
    )
    assert {k: set(v) for k, v in marked.items()} == expected
    assert page.locator("#instance-table td.best").count() == sum(len(v) for v in expected.values())
    # the scatter: one drawn point per instance where both have a gap
    scatter = [t for t in shown.traces("scatter") if t["meta"]["role"] == "scatter"]
    assert scatter and all(t["points"] == len(t["meta"]["instances"]) for t in scatter)
    assert sum(t["points"] for t in scatter) == len(expected)
    bars = [t for t in shown.traces("family-gap") if t["meta"]["role"] == "family-gap"]
    assert [t["meta"]["solver"] for t in bars] == ["hqts/classical", "ortools"]
    assert all(t["bars"] == 7 for t in bars)  # C1 C2 R1 R2 RC1 RC2 all
    # sorting: a click on the ortools gap column orders the rows by it
    header = page.locator("#instance-table thead th", has_text="ortools gap %")
    header.click()
    keys = page.evaluate(
        """(col) => [...document.querySelectorAll('#instance-table tbody tr')]
               .map(r => parseFloat(r.cells[col].dataset.sort))""",
        page.evaluate(
            "[...document.querySelectorAll('#instance-table thead th')]"
            ".findIndex(th => th.textContent === 'ortools gap %')"
        ),
    )
    assert keys == sorted(keys) and keys[0] < keys[-1]
    header.click()
    page.locator("#instance-table thead th", has_text="instance").first.click()
    docs = screenshot_dir(tmp_path)
    png = save_small_png(
        page, docs / "report-bench.png", clip={"x": 0, "y": 0, "width": 1280, "height": 1100}
    )
    assert 10_000 < png.stat().st_size < 300_000


# ------------------------------------------------ hostile input (issue #30, items 5 and 17)

#: Markup that would add an element or an attribute to the page if it went in unescaped.
PAYLOAD = "\"'><script>alert(1)</script><img src=x onerror=alert(2)>&amp;"


def page_shape(html: str) -> set[tuple[str, tuple[str, ...]]]:
    """The ``(tag, attribute names)`` of every start tag of a page."""
    return {(t, tuple(sorted(a))) for t, a in tags(html)}


#: Every field of a result JSON the solve report reads (``stats.calls[0].sampler``: a call's).
REPORTED_FIELDS = (
    "instance", "source", "rounding", "router", "formulation", "sampler", "distance", "bks",
    "gap_pct", "runtime_s", "time_limit_s", "iterations", "seed", "interrupted", "feasible",
    "stats", "stats.router_calls", "stats.cache_hits", "stats.calls", "stats.calls[0].sampler",
    "history", "history[0].elapsed_s", "history[0].best_distance", "history[0].iteration",
)  # fmt: skip


def _set_field(doc: dict[str, Any], field: str, value: object) -> None:
    """Set ``doc`` at a JSON path such as ``stats.calls[0].sampler``."""
    *parents, last = field.replace("[", ".").replace("]", "").split(".")
    node: Any = doc
    for key in parents:
        node = node[int(key)] if key.isdigit() else node[key]
    node[int(last) if last.isdigit() else last] = value


def _render_or_refuse(
    argv: list[str], page: Path, field: str, expected: set[tuple[str, tuple[str, ...]]],
    capsys: pytest.CaptureFixture[str],
) -> str:  # fmt: skip
    """Run ``hqts report``: either a page with no element nor attribute beyond ``expected``,
    or one line on stderr naming ``field``, exit 2 and no page. Returns which."""
    page.unlink(missing_ok=True)
    code = main(argv)
    err = capsys.readouterr().err.strip()
    if code == 2:
        assert len(err.splitlines()) == 1 and f": {field}" in err, (field, err)
        assert not page.exists()
        return "refused"
    assert code == 0, (field, err)
    html = page.read_text(encoding="utf-8")
    assert page_shape(html) <= expected, (field, page_shape(html) - expected)
    assert "<script>alert(1)" not in html and "onerror=alert(2)>" not in html, field
    return "rendered"


def test_a_hostile_result_json_adds_nothing_to_the_page(
    demo: Instance, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    benign = tmp_path / "benign.json"
    benign.write_text(json.dumps(result_doc(demo, FEASIBLE)))
    out = tmp_path / "benign.html"
    assert main(["report", str(benign), "-o", str(out), "--instance", str(demo.source)]) == 0
    expected = page_shape(out.read_text(encoding="utf-8"))
    outcome = {}
    for field in REPORTED_FIELDS:
        doc = result_doc(demo, FEASIBLE)
        doc.setdefault("time_limit_s", 3.0)
        _set_field(doc, field, PAYLOAD)
        res, page = tmp_path / "hostile.json", tmp_path / "hostile.html"
        res.write_text(json.dumps(doc))
        argv = ["report", str(res), "-o", str(page), "--instance", str(demo.source)]
        outcome[field] = _render_or_refuse(argv, page, field, expected, capsys)
    # Text is shown (escaped); a number, a count or a flag holding text is refused.
    shown = {"instance", "source", "rounding", "router", "formulation", "sampler",
             "stats.calls[0].sampler"}  # fmt: skip
    assert {f for f, o in outcome.items() if o == "rendered"} == shown


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("stats.router_calls", PAYLOAD, "is not a whole number >= 0"),
        ("stats.cache_hits", PAYLOAD, "is not a whole number >= 0"),
        ("stats.router_calls", 2.5, "is not a whole number >= 0"),
        ("bks", "abc", "is not a finite number > 0"),
        ("bks", [1], "is not a finite number > 0"),
        ("gap_pct", "abc", "is not a finite number"),
        ("runtime_s", "abc", "is not a finite number of seconds"),
        ("time_limit_s", PAYLOAD, "is not a number of seconds > 0"),
        ("iterations", "12", "is not a whole number >= 0"),
        ("seed", PAYLOAD, "is not an integer"),
        ("distance", "x", "is not a finite number >= 0"),
        ("interrupted", "yes", "is not true or false"),
        ("instance", 5, "is not a string"),
        ("stats", "x", "is not an object"),
        ("stats.calls", 5, "is not an array"),
        ("stats.calls[0]", "x", "is not an object"),
        ("history", {"t": 1}, "is not an array"),
        ("history[0]", {"t": "a"}, "history[0].elapsed_s: missing"),
        ("history[0].elapsed_s", "a", "is not a finite number of seconds"),
        ("history[1].iteration", -1, "is not a whole number >= 0"),
    ],
)
def test_a_malformed_result_field_is_one_line_naming_its_path(
    field: str, value: object, expected: str, demo: Instance, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    doc = result_doc(demo, FEASIBLE)
    if field == "history[0]":
        doc["history"][0] = value
    elif field == "stats.calls[0]":
        doc["stats"]["calls"] = [value]
    elif "[" in field:
        head, rest = field.split("[", 1)
        index, key = rest.split("].")
        doc[head][int(index)][key] = value
    elif "." in field:
        head, key = field.split(".")
        doc[head][key] = value
    else:
        doc[field] = value
    res = tmp_path / "bad.json"
    res.write_text(json.dumps(doc))
    out = tmp_path / "o.html"
    err = _bad(capsys, ["report", str(res), "-o", str(out), "--instance", str(demo.source)])
    assert err.startswith(f"hqts: {res}: {field}") and expected in err, err
    assert not out.exists()


@pytest.mark.parametrize("column", ["instance", "solver", "router", "seed", "time_limit",
                                    "distance", "routes", "feasible", "bks", "gap_pct",
                                    "runtime_s", "error", "solution", "info"])  # fmt: skip
def test_a_hostile_bench_csv_adds_nothing_to_the_page(
    column: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    benign = _bench_csv(tmp_path)
    page = tmp_path / "benign.html"
    assert main(["report", str(benign), "-o", str(page)]) == 0
    expected = page_shape(page.read_text(encoding="utf-8"))
    with benign.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    hostile = tmp_path / "hostile.csv"
    with hostile.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({**row, column: f"{row[column]}{PAYLOAD}"})
    argv = ["report", str(hostile), "-o", str(tmp_path / "hostile.html")]
    _render_or_refuse(argv, tmp_path / "hostile.html", "", expected, capsys)


@pytest.mark.parametrize(
    ("content", "phrase"),
    [
        # Issue 30, item 16: RecursionError; NaN and huge numbers once passed as floats.
        ('{"routes":\n' + "[" * 200_000, ":2: not valid JSON here: nested deeper than 64"),
        ('{"routes": [[1]], "bks": NaN}', ": bks: NaN is not a number"),
        ('{"routes": [[1]], "distance": 1e999}', ": distance: is too large for a number"),
    ],
)
def test_report_strict_json_is_one_line(
    content: str, phrase: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    out = tmp_path / "o.html"
    err = _bad(capsys, ["report", str(bad), "-o", str(out)])
    assert err.startswith(f"hqts: {bad}{phrase}") and not out.exists()


def test_map_shows_the_clients_left_out_with_their_prize() -> None:
    pytest.importorskip("plotly")
    from hqts.pipeline.solver import solve
    from hqts.pipeline.solver_visits import tiny_visits_instance
    from hqts.pipeline.stop import MaxIterations
    from hqts.report.schedule import route_schedule
    from hqts.report.solve import map_figure

    inst = tiny_visits_instance()
    res = solve(inst, MaxIterations(300), seed=0)
    schedules = [route_schedule(inst, r, k) for k, r in enumerate(res.routes, start=1)]
    fig = map_figure(inst, schedules)
    skipped = [t for t in fig.data if (t.meta or {}).get("role") == "skipped"]
    served = {c for r in res.routes for c in r}
    assert len(skipped) == 1
    assert skipped[0].meta["nodes"] == [c for c in range(1, inst.num_nodes) if c not in served]
    assert skipped[0].meta["nodes"] and all("prize" in h for h in skipped[0].hovertext)
