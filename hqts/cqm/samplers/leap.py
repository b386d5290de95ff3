"""D-Wave's Leap hybrid CQM solver (``LeapHybridCQMSampler``) as a :class:`CQMSampler`.

Needs the ``leap`` extra and a token (``DWAVE_API_TOKEN`` or the dwave config file). Network
errors are retried a bounded number of times, then :class:`SolverConnectionError` is raised;
:class:`hqts.routing.cqm_router.CQMRouter` can fall back to a local sampler on that error and
records that it did. The token never reaches a log line, an error message or ``info``.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import dimod

from hqts.base.errors import SolverUnavailableError
from hqts.cqm.samplers.cloud import (
    redact,
    require_token,
    time_left,
    with_retries,
)
from hqts.cqm.samplers.ledger import LeapLedger
from hqts.cqm.samplers.pending import NotSubmitted, RemoteCall

log = logging.getLogger(__name__)

#: Keys of the solver's sample-set info that are worth keeping (and hold no secret).
_KEEP_INFO = ("problem_id", "problem_label", "run_time", "charge_time", "qpu_access_time")


def _hybrid_sampler(token: str, timeout_s: float | None = None) -> Any:
    # Imported here: dwave-system is an optional extra, and tests patch this class.
    try:
        from dwave.system import LeapHybridCQMSampler
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SolverUnavailableError(
            "the leap sampler needs dwave-system: pip install 'hqts[leap]'"
        ) from exc
    if timeout_s is None:
        return LeapHybridCQMSampler(token=token)
    # With a deadline, the client's own timeouts end its requests and polling by then too,
    # so that an abandoned call (see cloud.call_before) does not linger.
    timeout_s = max(1.0, timeout_s)
    return LeapHybridCQMSampler(token=token, request_timeout=timeout_s, polling_timeout=timeout_s)


def _close_later(sampler: Any) -> None:
    """Close the sampler's dwave-cloud-client ``Client`` in a daemon thread, once its one
    problem is answered, refused or cancelled.

    Each problem makes its own ``LeapHybridCQMSampler`` (its timeouts are the time left in
    the run), and each makes a ``Client`` with its own worker threads (17 with
    dwave-cloud-client 0.14.8). Left open, a 10 s run that sent 9 problems ended with 153
    idle threads alive. ``close()`` joins the client's queues and threads, so it runs beside
    the search, which never waits for it.
    """
    client = getattr(sampler, "client", None)
    close = getattr(client, "close", None)
    if callable(close):
        threading.Thread(target=_quiet_close, args=(close,), name="leap-close", daemon=True).start()


def _quiet_close(close: Any) -> None:
    try:
        close()
    except Exception as exc:  # noqa: BLE001 - a failed close must not end the run
        log.debug("leap: closing the cloud client failed: %s", type(exc).__name__)


@dataclass
class LeapSampler:
    """Leap hybrid CQM solver.

    Parameters
    ----------
    token
        API token; ``None`` reads ``DWAVE_API_TOKEN`` or the dwave config file at sample time.
    retries
        Attempts before giving up on network errors.
    backoff_s
        Wait before the second attempt, doubled each time.
    label
        Problem label shown in the Leap dashboard.
    overhead_s
        Seconds kept, with a deadline, for upload, queueing and download beyond the
        solver's run time.
    ledger
        Where problems and Leap's timing are counted, and the ``--leap-budget`` is kept
        (:class:`hqts.cqm.samplers.ledger.LeapLedger`); shared by concurrent calls.

    Notes
    -----
    The time limit sent is ``max(time_limit_s, sampler.min_time_limit(cqm))``; both are in
    ``info`` (``time_limit_s``, ``min_time_limit_s``), with ``attempts``, ``status``
    (``"sampled"``) and the solver's ``problem_id``/``run_time``/``charge_time`` when given.
    The hybrid solver takes no seed: ``seed`` is recorded but cannot make runs repeat.
    """

    token: str | None = None
    retries: int = 3
    backoff_s: float = 1.0
    label: str = "hqts"
    overhead_s: float = 2.0
    ledger: LeapLedger | None = None
    name: str = "leap"
    #: :meth:`sample` takes ``deadline`` (see :func:`hqts.cqm.samplers.protocol.sample`).
    takes_deadline: ClassVar[bool] = True
    #: :meth:`sample` takes ``call``, a :class:`RemoteCall` to cancel the problem by.
    takes_call: ClassVar[bool] = True

    def sample(
        self,
        cqm: dimod.ConstrainedQuadraticModel,
        time_limit_s: float | None = None,
        seed: int | None = None,
        deadline: float | None = None,
        call: RemoteCall | None = None,
    ) -> dimod.SampleSet:
        """Solve ``cqm`` on Leap; see the class notes.

        Parameters
        ----------
        cqm
            The model.
        time_limit_s
            Run time asked of the hybrid solver (raised to its minimum for the model).
        seed
            Recorded only: the hybrid solver takes none.
        deadline
            :func:`time.perf_counter` time by which the call must be over, retries and
            back-off included. A problem is submitted only when its run time plus
            ``overhead_s`` (upload, queue, download) ends before it; its run time is cut to
            fit. Else :class:`hqts.cqm.samplers.cloud.DeadlineReached` is raised.
        call
            Handle to cancel the problem by, from another thread (the routing phase, at
            the run's end); a cancelled call submits nothing.

        Raises
        ------
        hqts.cqm.samplers.ledger.LeapBudgetSpent
            When the problem's time limit could take the run past the ledger's budget:
            it is not submitted.
        """
        token = require_token(self.token)
        sent: dict[str, float] = {}

        def request() -> dimod.SampleSet:
            sampler = _hybrid_sampler(token, None if deadline is None else time_left(deadline))
            try:
                return attempt(sampler)
            finally:
                _close_later(sampler)

        def attempt(sampler: Any) -> dimod.SampleSet:
            minimum = float(sampler.min_time_limit(cqm))
            # No limit (or an infinite one, from a run bounded by iterations): the minimum.
            asked = float(time_limit_s or 0.0)
            limit = max(asked if math.isfinite(asked) else 0.0, minimum)
            if deadline is not None:
                room = time_left(deadline) - self.overhead_s
                if room < minimum:
                    # Leap would charge for a run whose answer comes after the deadline.
                    raise NotSubmitted(
                        f"D-Wave Leap not called: it needs at least {minimum:g} s for this "
                        f"model, {max(0.0, room):.1f} s are left before the time limit"
                    )
                limit = min(limit, room)
            sent.update(time_limit_s=limit, min_time_limit_s=minimum)
            if call is not None and call.cancelled:
                raise NotSubmitted("D-Wave Leap not called: the call was cancelled")
            # Leap charges about the time limit: reserve it against --leap-budget first.
            reserved = self.ledger.reserve(limit) if self.ledger is not None else 0.0
            try:
                ss = sampler.sample_cqm(cqm, time_limit=limit, label=self.label)
                if call is not None:
                    call.limit_s = limit
                    call.attach(ss)  # from here on the problem can be cancelled
                ss.resolve()  # block here, so that network errors surface in the retry loop
            except BaseException:
                if self.ledger is not None:
                    self.ledger.settle(reserved, None)
                raise
            if self.ledger is not None:
                self.ledger.settle(reserved, ss.info)
            return ss

        start = time.perf_counter()
        remote, attempts = with_retries(
            "D-Wave Leap",
            request,
            token,
            retries=self.retries,
            backoff_s=self.backoff_s,
            deadline=deadline,
        )
        info: dict[str, object] = {
            k: redact(str(v), token) if isinstance(v, str) else v
            for k, v in remote.info.items()
            if k in _KEEP_INFO
        }
        info.update(
            sampler=self.name,
            status="sampled",
            attempts=attempts,
            runtime_s=time.perf_counter() - start,
            seed=seed,
            **sent,
        )
        # Recompute feasibility here: the project trusts dimod's check over the remote flag.
        ss = (
            dimod.SampleSet.from_samples_cqm((remote.record.sample, remote.variables), cqm)
            if len(remote)
            else dimod.SampleSet.from_samples_cqm([], cqm)
        )
        ss.info.update(info)
        log.info("leap: %d samples in %d attempt(s)", len(ss), attempts)
        return ss
