"""The anytime curves at the top of the bench HTML report."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from hqts.experiments.results import ResultsCSV
from hqts.experiments.runs import RunRow

pytest.importorskip("plotly", reason="the HTML reports need plotly (pip install hqts[report])")


def _csv(tmp_path: Path, anytime: bool = True) -> Path:
    store = ResultsCSV(tmp_path / "bench.csv")
    runs = [
        ("A", "hqts", "classical", (110.0, 104.0, 102.0, 101.0)),
        ("B", "hqts", "classical", (math.inf, 210.0, 204.0, 200.0)),
        ("A", "pyvrp", "", (120.0, 101.0, 100.0, 100.0)),
        ("B", "pyvrp", "", (230.0, 220.0, 206.0, 202.0)),
    ]
    bks = {"A": 100.0, "B": 200.0}
    for inst, solver, router, vals in runs:
        row = RunRow(inst, solver, router, 1, 10.0, vals[-1], 3, True, bks[inst],
                     100 * (vals[-1] - bks[inst]) / bks[inst], 10.0)  # fmt: skip
        if anytime:
            row.best_at_10pct, row.best_at_25pct, row.best_at_50pct, row.best_at_100pct = vals
        store.append(row)
    return store.path


def test_the_curves_come_first_with_their_gaps(tmp_path: Path) -> None:
    from hqts.experiments.anytime import summarize_anytime
    from hqts.experiments.reports import order_labels
    from hqts.report.anytime import anytime_figure
    from hqts.report.bench import bench_report_html

    path = _csv(tmp_path)
    html = bench_report_html(path)
    assert '"role":"anytime"' in html and 'id="anytime-table"' in html
    # First on the page, before the final gaps per family.
    assert html.index("Gap at 10/25/50/100 % of the limit") < html.index("Mean gap per family")
    fig = anytime_figure(summarize_anytime(ResultsCSV(path).latest(), order_labels))
    curves = {t.meta["solver"]: t for t in fig.data}
    assert set(curves) == {"hqts/classical", "pyvrp"}
    assert list(curves["pyvrp"].x) == [10, 25, 50, 100]
    assert list(curves["pyvrp"].y) == pytest.approx([17.5, 5.5, 1.5, 0.5])
    # B held nothing at 10 %: hqts's first point is A's alone, and says so.
    assert list(curves["hqts/classical"].y) == pytest.approx([10.0, 4.5, 2.0, 0.5])
    assert curves["hqts/classical"].meta["runs"][0] == [1, 2]


def test_a_csv_without_the_columns_has_no_curves(tmp_path: Path) -> None:
    from hqts.report.bench import bench_report_html

    html = bench_report_html(_csv(tmp_path, anytime=False))
    assert '"role":"anytime"' not in html and "Mean gap per family" in html
