"""D-Wave's hybrid nonlinear solver (``LeapHybridNLSampler``) for the models of :mod:`hqts.nl`.

It runs only in D-Wave's cloud and needs a token (``DWAVE_API_TOKEN`` or the dwave config
file). It follows the rules of the ``leap`` CQM sampler (:mod:`hqts.cqm.samplers.leap`) and
reuses its helpers from :mod:`hqts.cqm.samplers.cloud` as they are: the token comes from
:func:`~hqts.cqm.samplers.cloud.require_token`, network errors are retried a bounded number
of times by :func:`~hqts.cqm.samplers.cloud.with_retries` and then raise
:class:`~hqts.cqm.samplers.cloud.SolverConnectionError`, and the token is redacted from
everything kept.

The deadline: the NL solver always runs for the whole time limit it is sent, and never for
less than its estimated minimum (5 s by default). A call that cannot end before the deadline
is therefore not made: before connecting (with the solver's default estimate), and again
before each attempt (with the solver's own estimate), the sampler checks that the minimum time
limit plus ``overhead_s`` (upload, queue, download) fits in the time left, and raises
:class:`NLDeadlineError` otherwise, without sending anything. The retries obey the same
rule: an attempt that no longer fits is not made (the error is then the deadline's).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from hqts.base.errors import HQTSError, SolverUnavailableError
from hqts.cqm.samplers.cloud import redact, require_token, with_retries
from hqts.nl.models import TSPTWNLModel

log = logging.getLogger(__name__)

#: The solver's default minimum time limit (``min_time_limit`` in dwave-system 1.36, used when
#: the solver's properties do not give one).
DEFAULT_MIN_TIME_LIMIT_S = 5.0
#: Keys of the solver's result info worth keeping (no secret in them).
_KEEP_INFO = ("problem_id", "problem_label", "problem_data_id")


class MissingTokenError(SolverUnavailableError):
    """No Leap token is configured (the message says how to set one)."""


class NLDeadlineError(HQTSError):
    """The call was not made: the solver's minimum time limit does not fit before the deadline.

    Attributes
    ----------
    minimum_s
        The solver's minimum time limit, estimated for the model.
    left_s
        Seconds left before the deadline, less the allowance for overheads.
    """

    def __init__(self, minimum_s: float, left_s: float) -> None:
        self.minimum_s = minimum_s
        self.left_s = left_s
        super().__init__(
            f"not sent: the NL solver needs at least {minimum_s:.2f} s and only "
            f"{max(left_s, 0.0):.2f} s are left before the deadline"
        )


def default_min_time_limit(model: Any) -> float:
    """The minimum time limit by dwave-system's formula with its default coefficients.

    The same formula as ``LeapHybridNLSampler.estimated_min_time_limit`` when the solver's
    properties are not known (no connection yet); at least :data:`DEFAULT_MIN_TIME_LIMIT_S`.
    """
    nn = float(model.num_nodes())
    ss = float(model.state_size())
    est = 8.306792043756981e-05 * nn + 2.8379674360396316e-10 * ss
    est += 2.1097317822863966e-12 * nn * ss + 0.012671678446550175
    return max(est, DEFAULT_MIN_TIME_LIMIT_S)


@dataclass(frozen=True)
class NLSampleResult:
    """What a solve left: the states are in the model itself.

    Attributes
    ----------
    num_states
        States the solver returned (read them with :meth:`TSPTWNLModel.verdict`).
    info
        ``sampler``, ``status``, ``attempts``, ``time_limit_s`` (sent),
        ``min_time_limit_s``, ``runtime_s``, the solver's ``problem_id`` and timing fields.
    """

    num_states: int
    info: dict[str, object] = field(default_factory=dict)


@runtime_checkable
class NLSampler(Protocol):
    """Anything that solves an NL route model and leaves its answers as the model's states."""

    name: str

    def sample(
        self,
        nl: TSPTWNLModel,
        time_limit_s: float | None = None,
        budget_s: float | None = None,
    ) -> NLSampleResult: ...


def _nl_sampler(token: str) -> Any:
    # Imported here: dwave-system is an optional extra, and the tests patch this class (the
    # outermost client class, as for LeapHybridCQMSampler).
    try:
        from dwave.system import LeapHybridNLSampler
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SolverUnavailableError(
            "the nl sampler needs dwave-system: pip install 'hqts[leap]'"
        ) from exc
    return LeapHybridNLSampler(token=token)


@dataclass
class LeapNLSampler:
    """Leap's hybrid nonlinear solver.

    Parameters
    ----------
    token
        API token; ``None`` reads ``DWAVE_API_TOKEN`` or the dwave config file at sample time.
    retries
        Attempts before giving up on network errors.
    backoff_s
        Wait before the second attempt, doubled each time.
    overhead_s
        Seconds allowed beyond the solver's time limit for connecting, uploading, queueing and
        downloading. Not measured here (no token on the development machine).
    label
        Problem label shown in the Leap dashboard.

    Notes
    -----
    ``sample(nl, time_limit_s, budget_s)``: ``time_limit_s`` is the solver time asked for
    (``None``: the solver's estimated minimum); ``budget_s`` is the time left for the whole
    call (``None``: no deadline). The limit sent is ``max(minimum, min(time_limit_s, left))``
    with ``left = budget - elapsed - overhead_s``; when ``minimum > left`` nothing is sent and
    :class:`NLDeadlineError` is raised. The solver takes no seed.
    """

    token: str | None = None
    retries: int = 3
    backoff_s: float = 1.0
    overhead_s: float = 2.0
    label: str = "hqts"
    name: str = "nl"

    def sample(
        self,
        nl: TSPTWNLModel,
        time_limit_s: float | None = None,
        budget_s: float | None = None,
    ) -> NLSampleResult:
        start = time.perf_counter()
        try:
            token = require_token(self.token)
        except SolverUnavailableError as exc:
            raise MissingTokenError(
                f"{exc}; with --router nl, --fallback highs solves the tsptw-arrival CQM "
                "locally instead (and says so)"
            ) from None
        deadline = None if budget_s is None else start + float(budget_s)

        def left() -> float:
            assert deadline is not None
            return deadline - time.perf_counter() - self.overhead_s

        estimate = default_min_time_limit(nl.model)
        if deadline is not None and estimate > left():
            raise NLDeadlineError(estimate, left())
        sent: dict[str, float] = {}

        def request() -> Any:
            if deadline is not None and estimate > left():
                raise NLDeadlineError(estimate, left())
            sampler = _nl_sampler(token)  # connects: the client and the solver's properties
            try:
                minimum = float(sampler.estimated_min_time_limit(nl.model))
                limit = max(minimum, float(time_limit_s) if time_limit_s else minimum)
                if deadline is not None:
                    room = left()
                    if minimum > room:
                        raise NLDeadlineError(minimum, room)
                    limit = max(minimum, min(limit, room))
                sent.update(time_limit_s=limit, min_time_limit_s=minimum)
                # Block here (the result, then the states' download), so that network errors
                # surface inside the retries.
                result = sampler.sample(nl.model, time_limit=limit, label=self.label).result()
                nl.model.states.resolve()
                return result
            finally:
                close = getattr(sampler, "close", None)
                if close is not None:
                    close()

        # The same deadline rules as the leap sampler: no attempt or back-off past it, and an
        # attempt still unanswered at it is abandoned (cloud.call_before).
        remote, attempts = with_retries(
            "D-Wave Leap (NL)", request, token, retries=self.retries, backoff_s=self.backoff_s,
            deadline=deadline,
        )  # fmt: skip
        raw = dict(getattr(remote, "info", {}) or {})
        info: dict[str, object] = {
            k: redact(str(raw[k]), token) if isinstance(raw[k], str) else raw[k]
            for k in _KEEP_INFO
            if k in raw
        }
        timing = raw.get("timing")
        if isinstance(timing, dict):
            info.update({f"timing_{k}": v for k, v in timing.items() if isinstance(v, int | float)})
        warnings = raw.get("warnings")
        if warnings:
            info["warnings"] = redact("; ".join(map(str, warnings)), token)
        info.update(
            sampler=self.name,
            status="sampled",
            attempts=attempts,
            runtime_s=time.perf_counter() - start,
            **sent,
        )
        n = nl.num_states()
        log.info("nl: %d states in %d attempt(s)", n, attempts)
        return NLSampleResult(n, info)
