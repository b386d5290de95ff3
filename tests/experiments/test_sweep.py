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
