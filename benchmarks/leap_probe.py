"""Where the CPU of a ``hqts solve`` run went: its search thread, its other threads, and its
child processes (the ``leap-sim`` workers), read from ``/proc`` while it runs (issue #33).

``python benchmarks/leap_probe.py --instance RC101 --order CAAC --out probe.csv`` runs
``hqts solve --time-limit 60 --seed 1`` once per letter, one at a time: ``C`` the classical
router, ``A`` the CQM router on ``leap-sim`` (a MOCK of the Leap cloud: HiGHS answers after a
simulated latency) in async mode. Every 0.2 s it reads, for the run's process, each thread's
CPU time and run delay (``/proc/PID/task/TID/schedstat``: time spent runnable but waiting for
a CPU), and each child process's CPU time; the last reading before the exit is kept.

Per run: tabu iterations, the search (main) thread's CPU seconds and run delay, the other
threads' CPU seconds (routing threads: CQM building, serialization, answers), the workers'
CPU seconds, and the 1-minute load average before and after. Linux only.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOLOMON = ROOT.parent / "shared" / "instances" / "solomon"
if not SOLOMON.is_dir():  # a worktree under /work/wt/NAME
    SOLOMON = ROOT.parents[1] / "shared" / "instances" / "solomon"
TICK = os.sysconf("SC_CLK_TCK")
ARMS = {
    "C": ("classical", []),
    "A": ("async", ["--router", "cqm", "--sampler", "leap-sim", "--sim-latency", "5",
                    "--leap-mode", "async"]),
}  # fmt: skip
FIELDS = ("instance", "arm", "iterations", "gap_pct", "main_cpu_s", "main_run_delay_s",
          "threads_cpu_s", "workers_cpu_s", "load_before", "load_after")  # fmt: skip


def _load() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def _proc_cpu(pid: int) -> float:
    """CPU seconds (user + system) of a process, from ``/proc/PID/stat``."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (any thread of it, exited ones too)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(d.name))
            except (FileNotFoundError, ProcessLookupError, IndexError):
                pass
    return out


def _snapshot(pid: int, seen: dict[int, float]) -> dict[str, float]:
    """The run's CPU split and the search thread's run delay, now. The other threads' CPU is
    the process's (which counts exited threads too) less the main thread's."""
    task = Path(f"/proc/{pid}/task/{pid}/schedstat").read_text().split()
    main_cpu, main_delay = int(task[0]) / 1e9, int(task[1]) / 1e9
    threads = max(0.0, _proc_cpu(pid) - main_cpu)
    for child in _children(pid):  # the workers are killed at exit: keep what each had used
        try:
            seen[child] = max(seen.get(child, 0.0), _proc_cpu(child))
        except (FileNotFoundError, ProcessLookupError):
            pass
    workers = sum(seen.values())
    return {"main_cpu_s": main_cpu, "main_run_delay_s": main_delay, "threads_cpu_s": threads,
            "workers_cpu_s": workers}  # fmt: skip


def probe(instance: str, arm: str, limit: float, seed: int) -> dict[str, object]:
    """One ``hqts solve`` run, read from ``/proc`` while it runs; its row."""
    name, args = ARMS[arm]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r.json"
        cmd = [sys.executable, "-m", "hqts", "solve", str(SOLOMON / f"{instance}.vrp"),
               "--time-limit", f"{limit:g}", "--seed", str(seed), "--json", str(out),
               "--quiet", *args]  # fmt: skip
        load_before = _load()
        proc = subprocess.Popen(cmd, env=dict(os.environ, PYTHONPATH=str(ROOT)), cwd=ROOT)
        last: dict[str, float] = {}
        seen: dict[int, float] = {}
        while proc.poll() is None:
            try:
                last = _snapshot(proc.pid, seen)
            except (FileNotFoundError, ProcessLookupError, ValueError):
                pass
            time.sleep(0.2)
        doc = json.loads(out.read_text())
    return {"instance": instance, "arm": name, "iterations": doc["iterations"],
            "gap_pct": doc.get("gap_pct"), **{k: round(v, 2) for k, v in last.items()},
            "load_before": load_before, "load_after": _load()}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instance", nargs="+", default=["RC101"])
    ap.add_argument("--order", default="CAAC", help="C classical, A async, one run each")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for inst in a.instance:
            for arm in a.order:
                row = probe(inst, arm, a.time_limit, a.seed)
                w.writerow(row)
                f.flush()
                print(row, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
