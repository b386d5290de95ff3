"""One bench per results CSV (:mod:`hqts.experiments.lock`)."""

from __future__ import annotations

import fcntl
import threading
import time
from pathlib import Path

import pytest

from hqts.cli import main
from hqts.cli.common import demo_path
from hqts.experiments.lock import SweepLockedError, sweep_lock


def _bench(out: Path, *extra: str) -> list[str]:
    return ["bench", str(demo_path()), "--solvers", "pyvrp", "--time-limit", "0.2",
            "--seeds", "1", "--out", str(out), "--quiet", *extra]  # fmt: skip


def test_a_second_bench_on_the_same_csv_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.csv"
    with out.open("a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)  # what a first bench holds for its whole sweep
        assert main(_bench(out)) == 2
        with pytest.raises(SweepLockedError), sweep_lock(out):
            pass
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"hqts: {out}: --out: another hqts bench is writing this results file "
                   "(it holds the file's lock); wait for it to end, or pass --wait"]  # fmt: skip
    assert out.read_text() == ""  # no row was written


def test_wait_runs_once_the_other_bench_is_done(tmp_path: Path) -> None:
    pytest.importorskip("pyvrp")
    out = tmp_path / "r.csv"
    held = threading.Event()

    def other_bench() -> None:
        with sweep_lock(out):
            held.set()
            time.sleep(1.0)

    thread = threading.Thread(target=other_bench)
    thread.start()
    held.wait(10)
    t0 = time.perf_counter()
    assert main(_bench(out, "--wait")) == 0
    thread.join()
    assert time.perf_counter() - t0 >= 0.9
    assert len(out.read_text().splitlines()) == 2  # header and the one run
