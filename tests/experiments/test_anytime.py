"""The anytime columns of a bench row: the best feasible cost at 10/25/50/100 % of the limit."""

from __future__ import annotations

import csv
import math
import random
from pathlib import Path

import pytest

from hqts.experiments.anytime import (
    ANYTIME_FIELDS,
    FRACTIONS,
    best_at_fractions,
    hqts_trace,
    summarize_anytime,
    take_trace,
)
from hqts.experiments.reports import order_labels, write_bench_report
from hqts.experiments.results import ResultsCSV
from hqts.experiments.runs import (
    CSV_FIELDS,
    PRE_ANYTIME_CSV_FIELDS,
    RunRow,
    RunSpec,
    execute,
)
from hqts.model.generator import demo_instance_path

INF = math.inf


def test_fractions_of_a_hand_made_history() -> None:
    # HQTS's history: (elapsed_s, iteration, best feasible distance) at each improvement.
    history = [(0.5, 0, 100.0), (2.0, 40, 90.0), (2.6, 55, 85.0), (6.0, 90, 80.0),
               (10.2, 130, 78.0)]  # fmt: skip
    # 10 % of 10 s = 1 s: 100; 2.5 s: 90 (85 came at 2.6 s); 5 s: 85; the run's end: 78,
    # although it came 0.2 s past the limit (the last iteration).
    assert best_at_fractions(hqts_trace(history), 10.0) == (100.0, 90.0, 85.0, 78.0)


def test_fractions_before_the_first_feasible_answer_are_inf() -> None:
    assert best_at_fractions([(3.0, 50.0)], 10.0) == (INF, INF, 50.0, 50.0)
    assert best_at_fractions([], 10.0) == (INF, INF, INF, INF)
    # An entry exactly at a fraction's time counts at that fraction.
    assert best_at_fractions([(1.0, 7.0)], 10.0) == (7.0, 7.0, 7.0, 7.0)


def test_fractions_are_non_increasing_whatever_the_order_of_the_trace() -> None:
    rng = random.Random(3)
    for _ in range(200):
        trace = [(rng.uniform(0, 12), rng.uniform(50, 150)) for _ in range(rng.randint(0, 9))]
        values = best_at_fractions(trace, 10.0)
        assert all(a >= b for a, b in zip(values, values[1:], strict=False)), (trace, values)
        # ... and each is the minimum of what was held by then, not the last entry.
        held = [c for t, c in trace if t <= 5.0]
        assert values[2] == (min(held) if held else INF)


def test_take_trace_empties_the_info() -> None:
    info = {"iterations": 3, "anytime_trace": [(1.0, 2.0)]}
    assert take_trace(info) == [[1.0, 2.0]] and info == {"iterations": 3}
    assert take_trace({"iterations": 3}) is None


def test_row_keeps_inf_apart_from_not_recorded() -> None:
    row = RunRow("X", "pyvrp", "", 1, 10.0, best_at_10pct=INF, best_at_25pct=99.5,
                 best_at_50pct=99.5, best_at_100pct=98.25)  # fmt: skip
    text = row.to_csv()
    assert [text[k] for k in ANYTIME_FIELDS] == ["inf", "99.5", "99.5", "98.25"]
    back = RunRow.from_csv(dict(text))
    assert (back.best_at_10pct, back.best_at_100pct) == (INF, 98.25)
    blank = RunRow("X", "ortools", "", 1, 10.0).to_csv()
    assert [blank[k] for k in ANYTIME_FIELDS] == ["", "", "", ""]
    # A record of an older CSV has no such columns: not recorded.
    old = {k: v for k, v in text.items() if k not in ANYTIME_FIELDS}
    assert RunRow.from_csv(dict(old)).best_at_25pct is None


def _row(inst: str, solver: str, bks: float, values: tuple[float | None, ...]) -> RunRow:
    router = "classical" if solver == "hqts" else ""
    row = RunRow(inst, solver, router, 1, 10.0, distance=values[-1], feasible=True, bks=bks)
    row.best_at_10pct, row.best_at_25pct, row.best_at_50pct, row.best_at_100pct = values
    return row


def test_summary_means_the_gap_over_the_runs_feasible_by_then() -> None:
    rows = [
        _row("A", "hqts", 100.0, (110.0, 104.0, 102.0, 101.0)),
        _row("B", "hqts", 200.0, (INF, 210.0, 204.0, 200.0)),
        _row("A", "pyvrp", 100.0, (120.0, 101.0, 100.0, 100.0)),
        _row("A", "ortools", 100.0, (None, None, None, None)),  # records none
    ]
    s = summarize_anytime(rows, order_labels)
    assert s.groups == [("hqts/classical", 10.0), ("pyvrp", 10.0)]
    h = ("hqts/classical", 10.0)
    assert s.mean_gap[(h, 0)] == pytest.approx(10.0)  # B had nothing at 1 s
    assert s.counts[(h, 0)] == (1, 2)
    assert s.mean_gap[(h, 1)] == pytest.approx((4.0 + 5.0) / 2)
    assert s.mean_gap[(h, 3)] == pytest.approx(0.5)
    assert s.cell(h, 0) == "10.00 (1/2)"
    assert s.records()[0] == {"solver": "hqts/classical", "limit": "10 s",
                              "gap at 10%": "10.00 (1/2)", "gap at 25%": "4.50 (2/2)",
                              "gap at 50%": "2.00 (2/2)", "gap at 100%": "0.50 (2/2)"}  # fmt: skip
    table = s.markdown()
    assert "| pyvrp | 10 s | 20.00 (1/1) | 1.00 (1/1) | 0.00 (1/1) | 0.00 (1/1) |" in table


def test_bench_markdown_has_the_anytime_table(tmp_path: Path) -> None:
    store = ResultsCSV(tmp_path / "b.csv")
    store.append(_row("A", "hqts", 100.0, (110.0, 104.0, 102.0, 101.0)))
    store.append(_row("A", "pyvrp", 100.0, (120.0, 101.0, 100.0, 100.0)))
    text = write_bench_report(store.path).markdown.read_text()
    assert "## Gap at 10/25/50/100 % of the limit" in text
    assert "| hqts/classical | 10 s | 10.00 (1/1) | 4.00 (1/1) | 2.00 (1/1) | 1.00 (1/1) |" in text


def test_a_csv_without_the_anytime_columns_is_read_and_widened(tmp_path: Path) -> None:
    path = tmp_path / "old.csv"
    old = RunRow("A", "pyvrp", "", 1, 10.0, 101.0, 3, True, 100.0, 1.0, 10.0)
    old.instance_sha256 = "abcdef0123456789"
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(PRE_ANYTIME_CSV_FIELDS), lineterminator="\n",
                           extrasaction="ignore")  # fmt: skip
        w.writeheader()
        w.writerow(old.to_csv())
    store = ResultsCSV(path)
    (row,) = store.latest()  # read as it is: the anytime cells are "not recorded"
    assert (row.distance, row.best_at_10pct, row.best_at_100pct) == (101.0, None, None)
    assert summarize_anytime([row]).groups == []
    store.append(_row("B", "pyvrp", 100.0, (INF, 105.0, 103.0, 102.0)))
    assert path.read_text().splitlines()[0] == ",".join(CSV_FIELDS)
    assert (tmp_path / "old.csv.v2").read_text().splitlines()[0] == ",".join(PRE_ANYTIME_CSV_FIELDS)
    rows = {r.instance: r for r in store.latest()}
    assert rows["A"].instance_sha256 == "abcdef0123456789"  # its content key is kept
    assert rows["A"].best_at_50pct is None and rows["B"].best_at_10pct == INF


def test_hqts_row_records_the_fractions_from_its_history() -> None:
    spec = RunSpec(str(demo_instance_path()), "hqts", 1, 2.0, "classical")
    row = execute(spec)
    assert row.ok and row.feasible, row.error
    values = [getattr(row, k) for k in ANYTIME_FIELDS]
    assert len(values) == len(FRACTIONS) and all(v is not None for v in values)
    assert all(a >= b for a, b in zip(values, values[1:], strict=False))
    assert values[-1] == pytest.approx(row.distance, abs=1e-4)
    assert "anytime_trace" not in row.info  # the trace goes into the columns, not the info
