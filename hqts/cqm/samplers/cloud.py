"""What the cloud samplers share: the token, bounded retries, and keeping the token secret."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from typing import TypeVar

from hqts.errors import SolverUnavailableError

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
    return str(token) if token else None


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
) -> tuple[T, int]:
    """Run ``call`` with bounded retries on network errors.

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

    Returns
    -------
    tuple
        The result and the number of attempts used.

    Raises
    ------
    SolverUnavailableError
        When the service rejects the token (not retried).
    SolverConnectionError
        When every attempt failed with a network error.
    """
    auth = _auth_errors()
    retryable = _retryable()
    last = ""
    attempts = max(1, int(retries))
    for attempt in range(1, attempts + 1):
        try:
            return call(), attempt
        except auth as exc:
            raise SolverUnavailableError(
                f"{what} rejected the API token ({redact(str(exc), token)}); check "
                "DWAVE_API_TOKEN or the dwave config file"
            ) from None
        except retryable as exc:
            last = f"{type(exc).__name__}: {redact(str(exc), token)}"
            log.warning("%s attempt %d/%d failed: %s", what, attempt, attempts, last)
            if attempt < attempts:
                time.sleep(backoff_s * 2 ** (attempt - 1))
    raise SolverConnectionError(f"could not reach {what} after {attempts} attempts ({last})")
