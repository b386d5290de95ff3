"""``--scheduler``: the workers on a real Dask cluster (a scheduler and two workers started
here, on localhost, random ports); one worker is killed mid-run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LIMIT_S = 20.0


def _env() -> dict[str, str]:
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    return {**os.environ, "PYTHONPATH": path}


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A ``dask scheduler`` and two ``dask worker`` processes (no nanny, so that a killed
    worker stays dead), torn down whatever happens."""
    distributed = pytest.importorskip("distributed")
    info = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    logs = open(tmp_path / "dask.log", "wb")  # noqa: SIM115 - closed below
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(subprocess.Popen(
            [*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(info)], env=_env(), stdout=logs, stderr=logs))  # fmt: skip
        ends = time.monotonic() + 60
        while not info.exists() and time.monotonic() < ends:
            time.sleep(0.2)
        assert info.exists(), "the scheduler did not start"
        address = json.loads(info.read_text())["address"]
        for name in ("w0", "w1"):
            procs.append(subprocess.Popen(
                [*dask, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                 "--name", name, "--host", "127.0.0.1"], env=_env(), stdout=logs,
                stderr=logs))  # fmt: skip
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=90)
        yield address, procs[1:]
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=3)  # a dask worker may linger 15 s on SIGTERM: then killed
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        logs.close()


@pytest.mark.slow
def test_a_killed_dask_worker_is_reported_and_the_solve_ends_on_time(
    cluster: tuple[str, list[subprocess.Popen[bytes]]], tmp_path: Path
) -> None:
    address, workers = cluster
    out = tmp_path / "r.json"
    t0 = time.monotonic()
    proc = subprocess.Popen(
        [sys.executable, "-m", "hqts", "solve", "--time-limit", f"{LIMIT_S:g}", "--seed", "1",
         "--workers", "2", "--scheduler", address, "--json", str(out), "--quiet"],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        time.sleep(LIMIT_S / 2)  # both actors are searching (the demo's epochs take ~3 s)
        workers[1].kill()
        stdout, stderr = proc.communicate(timeout=LIMIT_S + 60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    took = time.monotonic() - t0
    print(stdout, stderr, f"took {took:.1f} s", sep="\n")  # shown with pytest -s
    assert proc.returncode == 0, stderr
    assert took < LIMIT_S + 6, took  # the limit, plus the interpreter's start and exit
    doc = json.loads(out.read_text())
    assert doc["feasible"] is True and doc["parallel"]["scheduler"] == address
    assert doc["parallel"]["workers"] == 2 and len(doc["parallel"]["lost"]) == 1
    assert "lost worker" in stderr and "(1 lost)" in stdout
    # The survivor searched on after the loss: it ran more iterations than the lost one.
    lost = int(next(iter(doc["parallel"]["lost"])))
    its = doc["parallel"]["iterations"]
    assert its[1 - lost] > its[lost] > 0
