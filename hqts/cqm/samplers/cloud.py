"""What the cloud samplers share: the token, bounded retries, and keeping the token secret."""

from __future__ import annotations

import logging
import math
import os
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar, cast

from hqts.base.errors import SolverUnavailableError
from hqts.base.redact import add_secret
from hqts.base.redact import install as install_redaction

log = logging.getLogger(__name__)

T = TypeVar("T")

#: The message of the error raised when no token is configured.
NO_TOKEN_MESSAGE = (
    "no D-Wave Leap API token found. Set one with `export DWAVE_API_TOKEN=...` or run "
    "`dwave config create` (it writes the token to the dwave config file); or choose a local "
    "sampler: --sampler highs (cqm) / --sampler anneal (qubo)"
)


class SolverConnectionError(SolverUnavailableError):
    """The cloud service could not be reached (after the bounded retries)."""


class DeadlineReached(SolverConnectionError):
    """The cloud could not answer before the run's deadline.

    Raised instead of starting a call (or a retry, or a back-off) that cannot end in time,
    and when a call under way has not returned at the deadline (it is then abandoned). A
    :class:`hqts.routing.cqm_router.CQMRouter` falls back, or keeps the route, on it.
    """


def time_left(deadline: float | None) -> float:
    """Seconds until ``deadline`` (a :func:`time.perf_counter` value); ``inf`` without one."""
    return math.inf if deadline is None else deadline - time.perf_counter()


def call_before(deadline: float | None, call: Callable[[], T], what: str) -> T:
    """Run ``call``, but wait for it no later than ``deadline``.

    The call runs in a daemon thread, so that a client that hangs (a dead network, a
    server that never answers) cannot hold the run past its time limit: at the deadline
    the thread is abandoned (it ends with the process) and :class:`DeadlineReached` is
    raised. Without a deadline ``call`` runs here, as before.
    """
    if deadline is None or not math.isfinite(deadline):
        return call()
    box: dict[str, Any] = {}
    done = threading.Event()

    def target() -> None:
        try:
            box["value"] = call()
        except BaseException as exc:  # noqa: BLE001 - handed to the waiting thread
            box["error"] = exc
        finally:
            done.set()

    threading.Thread(target=target, name="hqts-cloud-call", daemon=True).start()
    if not done.wait(max(0.0, time_left(deadline))):
        raise DeadlineReached(f"{what} did not answer before the time limit; call abandoned")
    if "error" in box:
        raise box["error"]
    return cast(T, box["value"])


def resolve_token() -> str | None:
    """The Leap token from ``DWAVE_API_TOKEN`` or the dwave config file, or ``None``.

    The token is never logged; a broken config file is reported without its content.
    """
    token = os.environ.get("DWAVE_API_TOKEN")
    if token:
        return token
    try:
        from dwave.cloud.config import load_config
    except ImportError:  # the `leap` extra is not installed
        return None
    try:
        config = load_config()
    except Exception as exc:  # a broken config file must not crash, nor print its content
        log.warning("could not read the dwave config file (%s)", type(exc).__name__)
        return None
    token = config.get("token")
    if not token:
        return None
    add_secret(str(token))
    return str(token)


def require_token(token: str | None = None) -> str:
    """``token``, or the one :func:`resolve_token` finds.

    Raises
    ------
    SolverUnavailableError
        When there is none, with a message that says how to set one.
    """
    found = token or resolve_token()
    if not found:
        raise SolverUnavailableError(NO_TOKEN_MESSAGE)
    # From here on the cloud client may log its configuration: keep the token out of it.
    add_secret(found)
    install_redaction()
    return found


def redact(text: str, token: str | None) -> str:
    """``text`` with every occurrence of the token replaced by ``***``."""
    return text.replace(token, "***") if token else text


def _retryable() -> tuple[type[BaseException], ...]:
    kinds: list[type[BaseException]] = [OSError, TimeoutError]
    try:
        import requests

        kinds.append(requests.exceptions.RequestException)
    except ImportError:  # pragma: no cover - requests comes with dwave-cloud-client
        pass
    try:
        from dwave.cloud import exceptions as dce

        kinds += [dce.PollingTimeout, dce.ProblemUploadError, dce.SolverOfflineError]
    except ImportError:  # pragma: no cover
        pass
    return tuple(kinds)


def _auth_errors() -> tuple[type[BaseException], ...]:
    try:
        from dwave.cloud import exceptions as dce

        return (dce.SolverAuthenticationError,)
    except ImportError:  # pragma: no cover
        return ()


def with_retries(
    what: str,
    call: Callable[[], T],
    token: str | None,
    retries: int = 3,
    backoff_s: float = 1.0,
    deadline: float | None = None,
) -> tuple[T, int]:
    """Run ``call`` with bounded retries on network errors, all before ``deadline``.

    Parameters
    ----------
    what
        Name of the service, for messages.
    call
        The request; re-run from scratch on every attempt.
    token
        Removed from every message.
    retries
        Number of attempts (at least 1).
    backoff_s
        Wait before the second attempt, doubled each time.
    deadline
        :func:`time.perf_counter` time by which everything must be over: no attempt starts
        after it, no back-off runs past it, and an attempt still running at it is abandoned
        (:func:`call_before`). ``None``: no deadline.

    Returns
    -------
    tuple
        The result and the number of attempts used.

    Raises
    ------
    SolverUnavailableError
        When the service rejects the token (not retried).
    DeadlineReached
        When the deadline came before an answer.
    SolverConnectionError
        When every attempt failed with a network error.
    """
    auth = _auth_errors()
    retryable = _retryable()
    last = ""
    attempts = max(1, int(retries))
    for attempt in range(1, attempts + 1):
        if time_left(deadline) <= 0:
            raise DeadlineReached(
                f"{what}: time limit reached after {attempt - 1} attempt(s) ({last})"
            )
        try:
            return call_before(deadline, call, what), attempt
        except auth as exc:
            raise SolverUnavailableError(
                f"{what} rejected the API token ({redact(str(exc), token)}); check "
                "DWAVE_API_TOKEN or the dwave config file"
            ) from None
        except retryable as exc:
            last = f"{type(exc).__name__}: {redact(str(exc), token)}"
            log.warning("%s attempt %d/%d failed: %s", what, attempt, attempts, last)
            if attempt < attempts:
                wait = backoff_s * 2 ** (attempt - 1)
                if wait >= time_left(deadline):
                    # Sleeping would reach the deadline: no retry could end before it.
                    raise DeadlineReached(
                        f"{what}: no time left to retry after {attempt} attempt(s) ({last})"
                    ) from None
                time.sleep(wait)
    raise SolverConnectionError(f"could not reach {what} after {attempts} attempts ({last})")
