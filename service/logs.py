"""The service's logs: one JSON object per line on standard error.

Loggers live under ``service`` (``service.access`` for the line per request,
``service.errors`` for unexpected exceptions). Structured fields travel in
``extra={"fields": {...}}`` and become keys of the JSON object. Every line
logged while a request is handled carries its ``request_id``
(:data:`REQUEST_ID`, set by ``service.middleware.RequestContextMiddleware``).
"""

from __future__ import annotations

import logging
import sys
from contextvars import ContextVar
from datetime import UTC, datetime
from typing import Any

import orjson

__all__ = ["REQUEST_ID", "JsonFormatter", "configure_logging"]

#: The ID of the request being handled, for every log line made meanwhile.
REQUEST_ID: ContextVar[str | None] = ContextVar("airspring_request_id", default=None)


class JsonFormatter(logging.Formatter):
    """Format a record as one JSON object: time, level, logger, message and its fields."""

    def format(self, record: logging.LogRecord) -> str:
        entry: dict[str, Any] = {
            "time": datetime.fromtimestamp(record.created, tz=UTC).isoformat(
                timespec="milliseconds"
            ),
            "level": record.levelname,
            "logger": record.name,
            "message": record.getMessage(),
        }
        request_id = REQUEST_ID.get()
        if request_id is not None:
            entry["request_id"] = request_id
        fields = getattr(record, "fields", None)
        if isinstance(fields, dict):
            entry.update(fields)
        if record.exc_info:
            entry["exception"] = self.formatException(record.exc_info)
        return orjson.dumps(entry, default=str).decode()


class _StderrHandler(logging.Handler):
    """Write to whatever ``sys.stderr`` is at the time of each record."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            sys.stderr.write(self.format(record) + "\n")
            sys.stderr.flush()
        except Exception:
            self.handleError(record)


def configure_logging(level: str) -> None:
    """Send the ``service`` loggers to standard error as JSON lines at ``level``.

    Idempotent: calling it again only changes the level.
    """
    logger = logging.getLogger("service")
    logger.setLevel(level)
    if not any(isinstance(h.formatter, JsonFormatter) for h in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(JsonFormatter())
        logger.addHandler(handler)
    logger.propagate = False
