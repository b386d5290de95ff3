"""The issue #33 table: per-arm iterations, problems, wall time blocked, gap; and a real bench
row of the latency double, marked simulated."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hqts.experiments.leap_table import (
    instance_rows,
    instance_table,
    leap_table,
    main,
    summarize_arms,
)
from hqts.experiments.runs import RunRow


def _row(
    router: str,
    iterations: int,
    phase_s: float,
    gap: float,
    leap: dict | None,  # type: ignore[type-arg]
    instance: str = "R101",
) -> RunRow:
    info: dict[str, object] = {"iterations": iterations, "router_calls": 10, "phase_s": phase_s}
    if leap is not None:
        info["leap"] = leap
    return RunRow(
        instance, "hqts", router, 1, 60.0, distance=1650.0, feasible=True, gap_pct=gap,
        runtime_s=60.0, info=json.dumps(info),
    )  # fmt: skip


def test_table_marks_simulated_latency_and_checks_the_targets() -> None:
    sim = {"problems": 30, "wall_waiting_s": 0.0, "pending_at_end": 2, "charge_time_s": 150.0,
           "simulated": True}  # fmt: skip
    rows = [
        _row("classical", 100_000, 0.5, 0.5, None),
        _row("cqm:tsptw-arrival:leap-sim@5:sequential", 2_000, 57.0, 3.0, sim),
        _row("cqm:tsptw-arrival:leap-sim@5:async", 95_000, 1.2, 0.6, sim),
    ]
    arms = summarize_arms(rows)
    assert [a.simulated for a in arms] == [False, True, True]
    text = leap_table(arms)
    assert "leap-sim@5:async (simulated latency)" in text
    assert "classical (simulated" not in text
    assert "95.0 % (met)" in text and "2.0 % (met)" in text and "(met)" in text.splitlines()[-1]
    rows[2] = _row("cqm:tsptw-arrival:leap-sim@5:async", 50_000, 6.0, 3.5, sim)
    text = leap_table(summarize_arms(rows))
    assert text.count("NOT met") == 3


def test_per_instance_table_checks_each_async_run_against_its_own_classical(
    tmp_path: Path,
) -> None:
    sim = {"problems": 20, "wall_waiting_s": 0.1, "simulated": True}
    seq, asy = "cqm:tsptw-arrival:leap-sim@5:sequential", "cqm:tsptw-arrival:leap-sim@5:async"
    rows = [
        _row("classical", 100_000, 0.1, 0.2, None, "R101"),
        _row(seq, 5_000, 57.0, 1.0, sim, "R101"),
        _row(asy, 95_000, 0.6, 0.1, sim, "R101"),
        _row("classical", 200_000, 0.1, 0.2, None, "RC101"),
        _row(seq, 5_000, 57.0, 1.0, sim, "RC101"),
        _row(asy, 150_000, 0.6, 0.1, sim, "RC101"),  # 75 %: missed here, met on R101
    ]
    per = instance_rows(rows)
    pct = {(p.instance, p.router): p.pct_of_classical for p in per}
    assert pct[("R101", asy)] == pytest.approx(95.0)
    assert pct[("RC101", asy)] == pytest.approx(75.0)
    text = instance_table(per)
    assert "simulated latency" in text.splitlines()[0]
    r101 = next(ln for ln in text.splitlines() if ln.startswith("| R101 |") and ":async" in ln)
    rc101 = next(ln for ln in text.splitlines() if ln.startswith("| RC101 |") and ":async" in ln)
    assert "(simulated latency)" in r101 and r101.endswith("| met |")
    assert rc101.endswith("| NOT met |")
    src = tmp_path / "r.csv"
    import csv

    from hqts.experiments.runs import CSV_FIELDS

    with open(src, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow(r.to_csv())
    assert (
        main([str(src), "-o", str(tmp_path / "t.md"), "--instances-csv", str(tmp_path / "i.csv")])
        == 0
    )
    with open(tmp_path / "i.csv", newline="") as f:
        back = list(csv.DictReader(f))
    assert len(back) == 6 and float(back[5]["pct_of_classical"]) == pytest.approx(75.0)
    assert "| RC101 |" in (tmp_path / "t.md").read_text()


@pytest.mark.solomon
def test_a_bench_row_of_the_double_carries_the_ledger_and_says_simulated(
    solomon_dir: Path,
) -> None:
    from hqts.experiments.runs import RunSpec, execute

    spec = RunSpec(str(solomon_dir / "R101.vrp"), "hqts", 1, 3.0, "cqm:tsptw-arrival:leap-sim@0.3")
    row = execute(spec)
    assert row.ok, row.error
    info = json.loads(row.info)
    assert info["sampler"] == "leap-sim (SIMULATED)"
    assert info["leap"]["simulated"] is True and info["leap"]["mode"] == "async"
    assert info["leap"]["problems"] >= 1 and "phase_s" in info
    assert "simulated latency" in leap_table(summarize_arms([row]))
