"""Sweeps as processes: what a signal to the bench does to its solver children."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hqts.cli.common import demo_path

psutil = pytest.importorskip("psutil")


def _solver_children(pid: int) -> list[psutil.Process]:
    try:
        kids = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    out = []
    for k in kids:
        try:
            if "hqts.experiments.runs" in " ".join(k.cmdline()):
                out.append(k)
        except psutil.Error:
            pass
    return out


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_sigterm_to_the_bench_leaves_no_solver_running(tmp_path: Path, jobs: str) -> None:
    pytest.importorskip("pyvrp")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    bench = subprocess.Popen(
        [sys.executable, "-m", "hqts", "bench", str(demo_path()), "--solvers", "pyvrp",
         "--time-limit", "60", "--seeds", "1,2", "--jobs", jobs, "--quiet",
         "--out", str(tmp_path / "r.csv")],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        children: list[psutil.Process] = []
        while len(children) < int(jobs) and time.monotonic() < deadline:
            time.sleep(0.2)
            children = _solver_children(bench.pid)
        assert len(children) == int(jobs), "the solver processes never started"
        time.sleep(1.0)  # let them get going
        os.kill(bench.pid, signal.SIGTERM)  # to the bench alone, as `kill PID` does
        bench.wait(timeout=30)
        ended = time.monotonic()
        _, alive = psutil.wait_procs(children, timeout=2.0)
        assert not alive, f"{len(alive)} solver process(es) outlived the bench by 2 s"
        assert time.monotonic() - ended <= 2.5
        assert bench.returncode == 143
        assert b"hqts: terminated" in bench.stderr.read()  # type: ignore[union-attr]
    finally:
        # Whatever is left of the bench's session (it leads its own group).
        try:
            os.killpg(bench.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        bench.wait(timeout=30)


DATA = Path(__file__).resolve().parents[1] / "data"


def _bench_args(out: Path, *instances: Path) -> list[str]:
    return ["bench", *map(str, instances), "--solvers", "pyvrp", "--time-limit", "0.2",
            "--seeds", "1", "--out", str(out), "--quiet"]  # fmt: skip


def _csv(path: Path) -> list[dict[str, str]]:
    import csv

    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _two_x(tmp_path: Path) -> tuple[Path, Path]:
    """``a/X.vrp`` and ``b/X.vrp``: one name, two different instances."""
    a, b = tmp_path / "a" / "X.vrp", tmp_path / "b" / "X.vrp"
    for f, src in ((a, demo_path()), (b, DATA / "gen100.vrp")):
        f.parent.mkdir()
        f.write_bytes(src.read_bytes())
    return a, b


def test_two_files_with_one_name_are_two_instances(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("pyvrp")
    from hqts.cli import main

    a, b = _two_x(tmp_path)
    out = tmp_path / "r.csv"
    assert main(_bench_args(out, a, b)) == 0
    assert "2 runs done (0 failed), 0 already in" in capsys.readouterr().err
    rows = _csv(out)
    assert [r["instance"] for r in rows] == ["a/X", "b/X"]
    assert len({r["instance_sha256"] for r in rows}) == 2
    assert main(_bench_args(out, a, b)) == 0  # resumed: nothing new
    assert "0 runs done (0 failed), 2 already in" in capsys.readouterr().err


def test_one_content_under_two_names_is_one_instance(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    from hqts.experiments.sweep import plan_runs

    x, y = tmp_path / "X.vrp", tmp_path / "Y.vrp"
    x.write_bytes(demo_path().read_bytes())
    y.write_bytes(demo_path().read_bytes())
    specs = plan_runs([x, y], ["pyvrp"], [1, 2], 1.0)
    assert [(s.name, s.seed) for s in specs] == [("X", 1), ("X", 2)]
    assert f"{y} has the same content as {x}: one instance, run once" in caplog.text


def _legacy_csv(path: Path, instance: str) -> bytes:
    """A results CSV as the bench wrote it before runs were keyed by content."""
    import csv
    import io

    from hqts.experiments.runs import LEGACY_CSV_FIELDS, RunRow

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(LEGACY_CSV_FIELDS), lineterminator="\n",
                       extrasaction="ignore")  # fmt: skip
    w.writeheader()
    w.writerow(RunRow(instance, "pyvrp", "", 1, 0.2, distance=855.9, routes=5, feasible=True,
                      runtime_s=0.2, solution="1 2|3").to_csv())  # fmt: skip
    path.write_bytes(buf.getvalue().encode())
    return path.read_bytes()


def test_a_csv_of_the_old_layout_still_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hqts.cli import main
    from hqts.experiments.runs import CSV_FIELDS, file_sha256

    inst = tmp_path / "X.vrp"
    inst.write_bytes(demo_path().read_bytes())
    out = tmp_path / "r.csv"
    old = _legacy_csv(out, "X")
    assert main(_bench_args(out, inst)) == 0
    assert "0 runs done (0 failed), 1 already in" in capsys.readouterr().err
    assert out.read_text().splitlines()[0] == ",".join(CSV_FIELDS)
    (row,) = _csv(out)
    assert row["instance"] == "X" and row["distance"] == "855.9"
    assert row["instance_sha256"] == file_sha256(inst)
    assert (tmp_path / "r.csv.v1").read_bytes() == old  # the file as it was


def test_an_old_row_two_instances_could_own_is_kept_and_both_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("pyvrp")
    from hqts.cli import main

    a, b = _two_x(tmp_path)
    out = tmp_path / "r.csv"
    _legacy_csv(out, "X")
    assert main(_bench_args(out, a, b)) == 0
    assert "2 runs done (0 failed), 0 already in" in capsys.readouterr().err
    rows = _csv(out)
    assert [(r["instance"], r["instance_sha256"] != "") for r in rows] == [
        ("X", False), ("a/X", True), ("b/X", True)]  # fmt: skip
