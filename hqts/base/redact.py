"""Keep the D-Wave Leap API token out of every log record, whichever logger emits it.

dwave-cloud-client logs its whole configuration at DEBUG (``Config loaded: {'token': ...}``),
and with ``DWAVE_LOG_LEVEL`` set it installs a handler of its own on ``dwave.cloud``, whose
records also reach the handlers of the root logger. A filter on one handler would miss the
others, so :func:`install` wraps the log-record factory: every record, from any logger, is
redacted when it is made, before any handler or formatter sees it. Handlers present at
install time also get a :class:`RedactingFilter`, for records made by another factory.

What is redacted: every secret value registered with :func:`add_secret` (the token found in
``DWAVE_API_TOKEN`` and, once read, in the dwave config file), and the value of any
``token: ...`` / ``token=...`` pair (``'token': '...'``, ``X-Auth-Token: ...``,
``DWAVE_API_TOKEN=...``).
"""

from __future__ import annotations

import logging
import os
import re
import threading
from collections.abc import Callable
from typing import Any

__all__ = ["RedactingFilter", "add_secret", "install", "redact_text"]

#: What replaces a secret.
MASK = "***"

#: ``<something>token<quote?> : or = <quote?> value``; the value stops at a quote, blank,
#: comma, semicolon, ampersand or closing bracket.
_PAIR = re.compile(
    r"(?P<key>\b[\w-]*token['\"]?\s*[:=]\s*)(?P<quote>['\"]?)(?P<value>[^'\"\s,;&)}\]]+)",
    re.IGNORECASE,
)

_secrets: set[str] = set()
_lock = threading.Lock()
_installed = False


def add_secret(value: str | None) -> None:
    """Redact ``value`` from every later log record (short values are ignored).

    Parameters
    ----------
    value
        A token. Values under 6 characters are not registered: they would mask ordinary
        words and numbers, and no Leap token is that short.
    """
    if value and len(value) >= 6 and value != MASK:
        with _lock:
            _secrets.add(value)


def redact_text(text: str) -> str:
    """``text`` with every registered secret and every ``token: value`` value masked."""
    for secret in sorted(_secrets, key=len, reverse=True):  # longest first: no partial leak
        if secret in text:
            text = text.replace(secret, MASK)
    return _PAIR.sub(_mask_pair, text)


def _mask_pair(m: re.Match[str]) -> str:
    return f"{m.group('key')}{m.group('quote')}{MASK}"


def _redact_record(record: logging.LogRecord) -> None:
    """Rewrite ``record`` in place so that no field a formatter reads holds a secret."""
    try:
        message = record.getMessage()
    except Exception:  # noqa: BLE001 - a bad format string: keep its parts, redacted
        message = f"{record.msg} {record.args!r}"
    record.msg = redact_text(message)
    record.args = None
    if record.exc_info and not record.exc_text:
        record.exc_text = logging.Formatter().formatException(record.exc_info)
    if record.exc_text:
        record.exc_text = redact_text(record.exc_text)
        # Handlers that render exc_info themselves (rich, ...) would print the raw text.
        record.exc_info = None
    if record.stack_info:
        record.stack_info = redact_text(record.stack_info)


class RedactingFilter(logging.Filter):
    """A handler or logger filter that redacts each record and lets it through."""

    def filter(self, record: logging.LogRecord) -> bool:
        _redact_record(record)
        return True


def install() -> None:
    """Redact every log record from now on (idempotent; safe to call from any thread).

    Registers the token of ``DWAVE_API_TOKEN`` and wraps :func:`logging.getLogRecordFactory`;
    adds a :class:`RedactingFilter` to the handlers of the root and ``dwave`` loggers.
    """
    global _installed
    add_secret(os.environ.get("DWAVE_API_TOKEN"))
    with _lock:
        if not _installed:
            logging.setLogRecordFactory(_redacting_factory(logging.getLogRecordFactory()))
            _installed = True
    for name in ("", "dwave", "dwave.cloud"):
        for handler in logging.getLogger(name).handlers:
            if not any(isinstance(f, RedactingFilter) for f in handler.filters):
                handler.addFilter(RedactingFilter())


def _redacting_factory(
    make: Callable[..., logging.LogRecord],
) -> Callable[..., logging.LogRecord]:
    def factory(*args: Any, **kwargs: Any) -> logging.LogRecord:
        record = make(*args, **kwargs)
        _redact_record(record)
        return record

    return factory
