"""Where the latency double's HiGHS runs: worker processes, not the search process (issue #33).

Leap solves a problem on D-Wave's machines; the client only serializes the model, uploads it,
waits and reads the answer. :class:`hqts.cqm.samplers.leap_sim.SimLeapSampler` must cost the
search process what that client costs it, and no more: it serializes the CQM in the caller's
thread (``cqm.to_file()``, as ``LeapHybridCQMSampler.sample_cqm`` does), and the solve runs in
one of a few worker processes (:mod:`hqts.cqm.samplers.sim_worker`), standing in for D-Wave's
machines.

The workers run at the lowest CPU priority (``nice`` 19), because Leap's solving costs the
client's machine no CPU: HiGHS then takes only the CPU the search (and the machine's other
work) leaves idle. On a machine with a spare core that is all it needs; on a loaded one HiGHS
gets less, stops at the answer's due time with what it has found, or answers late
(``runtime_s`` in the answer's ``info`` says so). The workers are plain subprocesses
(``python -m``): nothing of the caller's ``__main__`` is imported again, and a daemonic
process may start them too. They start on first use (:func:`start` starts them ahead), and
are killed when this process exits, even mid-solve.
"""

from __future__ import annotations

import atexit
import os
import pickle
import queue
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import dimod

__all__ = [
    "WORKER_NICENESS", "read_frame", "solve_in_worker", "start", "worker_count", "worker_pids",
    "write_frame",
]  # fmt: skip

#: ``nice`` increment of the workers: the lowest priority.
WORKER_NICENESS = 19

_LOCK = threading.Lock()


def read_frame(stream: BinaryIO) -> Any | None:
    """The next pickled frame of ``stream``; ``None`` at its end."""
    head = stream.read(8)
    if len(head) < 8:
        return None
    size = int.from_bytes(head, "little")
    body = stream.read(size)
    if len(body) < size:
        return None
    return pickle.loads(body)


def write_frame(stream: BinaryIO, obj: object) -> None:
    """Write ``obj`` pickled behind its length, and flush."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(len(data).to_bytes(8, "little") + data)
    stream.flush()


def worker_count() -> int:
    """Worker processes: as many as the problems in flight by default (4), so that no problem
    queues for a worker; at the lowest priority, an idle or extra one costs the search no
    CPU."""
    return 4  # hqts.routing.modes.DEFAULT_CONCURRENCY (a layer above: not imported)


@dataclass
class _Worker:
    proc: subprocess.Popen[bytes]
    ready: bool = False

    @classmethod
    def spawn(cls) -> _Worker:
        # The worker imports the same hqts as this process, wherever that comes from.
        root = str(Path(__file__).resolve().parents[3])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        cmd = [sys.executable, "-m", "hqts.cqm.samplers.sim_worker", str(WORKER_NICENESS)]
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        return cls(proc)

    def wait_ready(self) -> float:
        """Wait until the worker has imported HiGHS; the seconds waited (0 once it has)."""
        if self.ready:
            return 0.0
        assert self.proc.stdout is not None
        t0 = time.time()
        hello = read_frame(self.proc.stdout)  # type: ignore[arg-type]
        if not (isinstance(hello, tuple) and hello[:1] == ("ready",)):
            raise RuntimeError(f"leap-sim worker {self.proc.pid} did not start")
        self.ready = True
        return time.time() - t0

    def ask(self, request: tuple[bytes, float, int | None]) -> Any:
        """Send one request and wait for its answer (the GIL is free meanwhile)."""
        assert self.proc.stdin is not None and self.proc.stdout is not None
        write_frame(self.proc.stdin, request)  # type: ignore[arg-type]
        answer = read_frame(self.proc.stdout)  # type: ignore[arg-type]
        if answer is None:
            raise RuntimeError(f"leap-sim worker {self.proc.pid} ended without an answer")
        return answer


@dataclass
class _Pool:
    size: int
    idle: queue.Queue[_Worker] = field(default_factory=queue.Queue)
    workers: list[_Worker] = field(default_factory=list)

    def acquire(self, cancelled: threading.Event | None) -> _Worker | None:
        """An idle worker, started if fewer than ``size`` run; ``None`` if cancelled first."""
        while True:
            try:
                return self.idle.get_nowait()
            except queue.Empty:
                pass
            with _LOCK:
                if len(self.workers) < self.size:
                    w = _Worker.spawn()
                    self.workers.append(w)
                    return w
            try:
                return self.idle.get(timeout=0.05)
            except queue.Empty:
                if cancelled is not None and cancelled.is_set():
                    return None

    def release(self, worker: _Worker, ok: bool) -> None:
        if ok and worker.proc.poll() is None:
            self.idle.put(worker)
            return
        with _LOCK:  # a worker that failed is not reused
            if worker in self.workers:
                self.workers.remove(worker)
        worker.proc.kill()


_POOL = _Pool(worker_count())
_OWNER = os.getpid()


def _pool() -> _Pool:
    """This process's pool: a forked child starts its own, never using its parent's pipes."""
    global _POOL, _OWNER
    with _LOCK:
        if _OWNER != os.getpid():
            _POOL, _OWNER = _Pool(worker_count()), os.getpid()
        return _POOL


def start() -> list[int]:
    """Start every worker now, without waiting for them to import HiGHS; their pids."""
    pool = _pool()
    with _LOCK:
        while len(pool.workers) < pool.size:
            w = _Worker.spawn()
            pool.workers.append(w)
            pool.idle.put(w)
        return [w.proc.pid for w in pool.workers]


def worker_pids() -> list[int]:
    """Pids of the workers running now."""
    pool = _pool()
    with _LOCK:
        return [w.proc.pid for w in pool.workers]


@atexit.register
def _stop() -> None:
    # At exit a solve still running is of no use: kill the workers rather than wait.
    if _OWNER != os.getpid():
        return  # a forked child: its parent's workers are the parent's to stop
    with _LOCK:
        workers, _POOL.workers[:] = list(_POOL.workers), []
    for w in workers:
        w.proc.kill()
        w.proc.wait()


def solve_in_worker(
    cqm: dimod.ConstrainedQuadraticModel,
    due_wall: float,
    seed: int | None,
    cancelled: threading.Event | None = None,
) -> tuple[dimod.SampleSet, int] | None:
    """Solve ``cqm`` in a worker with HiGHS, until :func:`time.time` ``due_wall`` at most.

    The model is serialized here, as Leap's client does before its upload; the answer is read
    back here, as the client reads Leap's. Returns the sample set and the worker's pid, or
    ``None`` when ``cancelled`` was set while every worker was busy (nothing was sent).

    Raises
    ------
    RuntimeError
        When the worker failed (what it raised is in the message).
    """
    with cqm.to_file() as f:
        payload = f.read()
    pool = _pool()
    worker = pool.acquire(cancelled)
    if worker is None:
        return None
    ok = False
    try:
        # Leap has no start-up: a worker still importing HiGHS does not take the problem's
        # time, its answer is late by that wait instead (and ``runtime_s`` says so).
        due_wall += worker.wait_ready()
        status, body = worker.ask((payload, due_wall, seed))
        ok = True
    finally:
        pool.release(worker, ok)
    if status != "ok":
        raise RuntimeError(f"leap-sim worker: {body}")
    obj, pid = body
    return dimod.SampleSet.from_serializable(obj), int(pid)
