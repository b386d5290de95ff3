"""``hqts solve --workers N``: refusals in one line, the summary, and signals end every child."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hqts.cli import main
from tests.cli.test_solve_fleet import small_files

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    ("extra", "says"),
    [
        (["--router", "cqm", "--sampler", "highs"], "classical router only"),
        (["--no-improvement", "50"], "--no-improvement"),
        (["--workers", "100000"], "at most"),
    ],
)
def test_unsupported_options_are_refused_in_one_line(
    extra: list[str], says: str, capsys: pytest.CaptureFixture[str]
) -> None:
    workers = [] if "--workers" in extra else ["--workers", "2"]
    rc = main(["solve", "--iterations", "10", "--quiet", *workers, *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert says in err[0] and "--workers" in err[0]


def test_a_fleet_is_refused_with_workers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    vrp, _ = small_files(tmp_path, dims=1)
    rc = main(["solve", str(vrp), "--iterations", "10", "--quiet", "--workers", "2"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "fleet" in err[0] and "--workers" in err[0]


def test_summary_and_json_name_the_workers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.json"
    rc = main(["solve", "--iterations", "4100", "--seed", "1", "--quiet", "--workers", "2",
               "--json", str(out)])  # fmt: skip
    assert rc == 0
    assert "workers 2" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["parallel"]["workers"] == 2 and doc["parallel"]["exchanges"] == 1
    assert doc["parallel"]["lost"] == {} and doc["iterations"] == 8200


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(x) for x in path.read_text().split()] if path.exists() else []


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_to_the_parent_ends_every_child(tmp_path: Path, sig: int) -> None:
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    out = tmp_path / "r.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "hqts", "solve", "--time-limit", "120", "--quiet",
         "--workers", "2", "--json", str(out)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 90
        while len(_children(proc.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
        kids = _children(proc.pid)
        assert len(kids) >= 2, "the workers never started"
        time.sleep(4)  # the workers are searching
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    gone = time.monotonic() + 5  # multiprocessing's resource tracker ends after its parent
    while time.monotonic() < gone and not all(_ended(k) for k in kids):
        time.sleep(0.1)
    assert all(_ended(k) for k in kids), [_cmd(k) for k in kids if not _ended(k)]
    # The best solution the workers reported is still written, marked interrupted.
    doc = json.loads(out.read_text())
    assert doc["interrupted"] is True and doc["feasible"] is True
    assert proc.returncode in (0, 1, 130, 143), err


def _ended(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
    except OSError:
        return True


def _cmd(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_text().replace("\0", " ")[:120]
    except OSError:
        return "?"


@pytest.mark.slow
def test_an_unreachable_scheduler_is_one_line_within_the_limit(
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("distributed")
    t0 = time.perf_counter()
    rc = main(["solve", "--time-limit", "6", "--quiet", "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "cannot reach the Dask scheduler" in err[0]
    assert time.perf_counter() - t0 < 12
