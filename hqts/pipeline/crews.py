"""Where the workers of ``hqts solve --workers N`` run: local processes or a Dask cluster.

A *crew* holds N :class:`~hqts.pipeline.search_worker.SearchWorker` s and runs an epoch on
all of them at once (:meth:`ProcessCrew.epoch`, :meth:`DaskCrew.epoch`): each gets its
request, and the crew waits for every answer until a wait deadline. A worker that dies, or
does not answer by then, is *lost*: it gets no more requests, and its last report stays
valid (its routes were a solution when it sent them).

* :class:`ProcessCrew`: one child process per worker, from the standard library's
  ``spawn`` context (numba's kernels load from the on-disk cache in each child), talking
  through a pipe. The children ignore SIGINT (a terminal's Ctrl-C reaches the whole process
  group; the parent decides) and die on SIGTERM, which :meth:`ProcessCrew.close` sends.
* :class:`DaskCrew`: one Dask actor per worker, placed round-robin on the cluster's
  workers (``--scheduler ADDRESS``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing
import signal
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from hqts.base.errors import SolverUnavailableError
from hqts.model.instance import Instance
from hqts.pipeline.search_worker import EpochReport, SearchWorker
from hqts.routing.protocol import Router
from hqts.search.tabu import TabuParams

log = logging.getLogger(__name__)

#: Seconds to wait for the actors to be placed and built on a cluster.
DASK_START_TIMEOUT_S = 120.0


@dataclass(frozen=True)
class Request:
    """One worker's epoch: see :meth:`SearchWorker.epoch`."""

    until: int
    deadline: float
    elite: list[tuple[int, ...]] | None = None
    elite_distance: float = math.inf


@dataclass(frozen=True)
class Setup:
    """What every worker is built from (the start comes later, see ``start``)."""

    instance: Instance
    seed: int
    params: TabuParams
    router: Router


def _serve(conn: Connection, setup: Setup, index: int) -> None:
    """A child process: build the worker from the start it is sent, then run epochs."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    worker: SearchWorker | None = None
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return  # the parent is gone
        if msg is None:
            return
        if isinstance(msg, Request):
            assert worker is not None
            reply = worker.epoch(msg.until, msg.deadline, msg.elite, msg.elite_distance)
            try:
                conn.send(reply)
            except (BrokenPipeError, OSError):
                return
        else:
            worker = SearchWorker(setup.instance, msg, setup.seed, index, setup.params,
                                  setup.router)  # fmt: skip


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Children are born ignoring SIGINT (an ignored signal survives ``exec``), so that a
    Ctrl-C during their start-up prints no traceback of theirs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class ProcessCrew:
    """N workers in child processes of this one.

    The children are started at once, so that they import the package and load the
    kernels while the parent builds the start; :meth:`start` then sends it.
    """

    def __init__(self, setup: Setup, workers: int) -> None:
        ctx = multiprocessing.get_context("spawn")
        self.lost: dict[int, str] = {}
        self._conns: dict[int, Connection] = {}
        self._procs: dict[int, Any] = {}
        with _sigint_ignored():
            for i in range(workers):
                mine, theirs = ctx.Pipe()
                proc = ctx.Process(target=_serve, args=(theirs, setup, i), daemon=True,
                                   name=f"hqts-worker-{i}")  # fmt: skip
                proc.start()
                theirs.close()
                self._conns[i], self._procs[i] = mine, proc

    @property
    def alive(self) -> list[int]:
        return [i for i in self._conns if i not in self.lost]

    def start(self, start_routes: Sequence[Sequence[int]]) -> None:
        routes = [tuple(int(c) for c in r) for r in start_routes]
        for i in self.alive:
            self._send(i, routes)

    def _send(self, i: int, msg: object) -> None:
        try:
            self._conns[i].send(msg)
        except (BrokenPipeError, OSError) as exc:
            self.lost[i] = f"process ended ({type(exc).__name__})"

    def epoch(self, requests: dict[int, Request], wait_until: float) -> dict[int, EpochReport]:
        """Send each alive worker its request; collect the answers until ``wait_until``
        (unix time; ``inf``: until each answers or dies)."""
        for i, req in requests.items():
            if i not in self.lost:
                self._send(i, req)
        waiting = {self._conns[i]: i for i in requests if i not in self.lost}
        replies: dict[int, EpochReport] = {}
        while waiting:
            left = wait_until - time.time()
            if left <= 0:
                break
            for ready in wait(list(waiting), timeout=min(left, 0.5)):
                conn = ready if isinstance(ready, Connection) else None
                assert conn is not None  # wait() gives back what it was given
                i = waiting.pop(conn)
                try:
                    replies[i] = conn.recv()
                except (EOFError, OSError):
                    self.lost[i] = f"process ended (exit code {self._procs[i].exitcode})"
            for conn, i in list(waiting.items()):
                if not self._procs[i].is_alive():
                    waiting.pop(conn)
                    self.lost[i] = f"process ended (exit code {self._procs[i].exitcode})"
        for i in waiting.values():
            self.lost[i] = "no answer by the deadline"
        return replies

    def close(self) -> None:
        """Ask every child to end; SIGTERM those still running after a second, then kill."""
        for i in self._conns:
            with contextlib.suppress(OSError, ValueError):
                self._conns[i].send(None)
        ends = time.time() + 0.5  # an idle child exits at once; a busy one is ended
        for proc in self._procs.values():
            proc.join(timeout=max(0.0, ends - time.time()))
        for proc in self._procs.values():
            if proc.is_alive():
                proc.terminate()  # SIGTERM: a child in a chunk of compiled iterations dies
        for proc in self._procs.values():
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=5)
        for conn in self._conns.values():
            conn.close()


class DaskCrew:
    """N workers as Dask actors on the cluster at ``scheduler``.

    Parameters
    ----------
    setup, workers
        As for :class:`ProcessCrew`; ``workers=None`` puts one actor on each of the
        cluster's workers.
    scheduler
        The scheduler's address (``tcp://host:port``).
    start_routes
        The run's start: an actor is built with it.
    connect_s
        Seconds to wait for the scheduler (the caller keeps it within its time limit).
    """

    def __init__(
        self,
        setup: Setup,
        workers: int | None,
        scheduler: str,
        start_routes: Sequence[Sequence[int]],
        connect_s: float = 30.0,
    ) -> None:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise SolverUnavailableError(
                "--scheduler needs dask.distributed (pip install 'hqts[cluster]')"
            ) from exc
        try:
            self.client = Client(scheduler, timeout=connect_s)
        except OSError as exc:
            why = f"cannot reach the Dask scheduler {scheduler}: {exc}"
            raise SolverUnavailableError(why) from None
        addresses = sorted(self.client.scheduler_info()["workers"])
        if not addresses:
            self.client.close()
            raise SolverUnavailableError(f"the Dask cluster at {scheduler} has no workers")
        n = len(addresses) if workers is None else workers
        routes = [tuple(int(c) for c in r) for r in start_routes]
        args = (setup.instance, routes, setup.seed)
        self._futures = [
            self.client.submit(
                SearchWorker,
                *args,
                i,
                setup.params,
                setup.router,
                actor=True,
                workers=[addresses[i % len(addresses)]],
                allow_other_workers=False,
                pure=False,
            )  # fmt: skip
            for i in range(n)
        ]
        self.placed = {i: addresses[i % len(addresses)] for i in range(n)}
        self.lost: dict[int, str] = {}
        self._actors: dict[int, Any] = {}
        for i, fut in enumerate(self._futures):
            try:
                self._actors[i] = fut.result(timeout=DASK_START_TIMEOUT_S)
            except Exception as exc:  # noqa: BLE001 - a worker lost while building
                self.lost[i] = _why(exc)

    @property
    def alive(self) -> list[int]:
        return [i for i in self._actors if i not in self.lost]

    def start(self, start_routes: Sequence[Sequence[int]]) -> None:
        return None  # the actors were built with it

    def epoch(self, requests: dict[int, Request], wait_until: float) -> dict[int, EpochReport]:
        """As :meth:`ProcessCrew.epoch`, through the actors."""
        calls = {
            i: self._actors[i].epoch(r.until, r.deadline, r.elite, r.elite_distance)
            for i, r in requests.items()
            if i in self._actors and i not in self.lost
        }
        replies: dict[int, EpochReport] = {}
        for i, call in calls.items():
            left = wait_until - time.time()
            try:
                replies[i] = call.result(timeout=None if math.isinf(left) else max(0.1, left))
            except Exception as exc:  # noqa: BLE001 - the worker died, or no answer in time
                self.lost[i] = f"{self.placed[i]}: {_why(exc)}"
        return replies

    def close(self) -> None:
        """Stop the actors' running epochs, release them, and disconnect."""
        for i in self.alive:
            with contextlib.suppress(Exception):
                self._actors[i].cancel().result(timeout=2)
        with contextlib.suppress(Exception):
            self.client.cancel(self._futures)
        with contextlib.suppress(Exception):
            self.client.close(timeout=5)


def _why(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}"[:200] if text else type(exc).__name__
