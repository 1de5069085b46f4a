"""The store's refusals, each answered by its own problem type (``service.errors``)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from sqlalchemy.exc import InterfaceError, OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError

__all__ = [
    "IdempotencyConflictError",
    "NotFoundError",
    "QueuedPerKeyError",
    "StateConflictError",
    "StoreError",
    "StoreUnavailableError",
    "reachable",
]


class StoreError(Exception):
    """Base of the store's refusals."""


class NotFoundError(StoreError):
    """No such resource for this API key (404): it never existed, was deleted, or is
    another key's.

    Parameters
    ----------
    kind : str
        ``"measurement"`` or ``"fit"``.
    resource_id : str
        The id asked for.
    """

    def __init__(self, kind: str, resource_id: str) -> None:
        self.kind = kind
        self.resource_id = resource_id
        super().__init__(f"no {kind} with id {resource_id!r}")


class StateConflictError(StoreError):
    """The resource is not in a state that allows this (409): deleting a fit that is
    still running, cancelling one that has finished."""


class IdempotencyConflictError(StoreError):
    """An ``Idempotency-Key`` used before with a different request (422)."""

    def __init__(self, key: str) -> None:
        self.key = key
        super().__init__(
            f"the Idempotency-Key {key!r} was used before with a different request; use a "
            "new key for a new request"
        )


class QueuedPerKeyError(StoreError):
    """The API key has as many fits queued as it may (429, ``Retry-After``).

    Parameters
    ----------
    limit : int
        ``AIRSPRING_MAX_QUEUED_PER_KEY``.
    retry_after_s : int
        Seconds after which some of them are likely done.
    """

    def __init__(self, limit: int, retry_after_s: int) -> None:
        self.limit = limit
        self.retry_after_s = retry_after_s
        super().__init__(
            f"this API key has {limit} fits queued, as many as it may "
            f"(AIRSPRING_MAX_QUEUED_PER_KEY); retry in {retry_after_s} s"
        )


class StoreUnavailableError(StoreError):
    """The database did not answer or refused the operation (503, ``Retry-After``)."""

    retry_after_s = 5


@contextmanager
def reachable() -> Iterator[None]:
    """Turn a database that cannot be reached (or refuses the connection) into
    :class:`StoreUnavailableError`, with the driver's first line of explanation."""
    try:
        yield
    except PoolTimeoutError:
        raise StoreUnavailableError(
            "every connection to the store is in use; try again shortly"
        ) from None
    except (OperationalError, InterfaceError) as exc:
        reason = str(exc.orig).strip().splitlines()
        raise StoreUnavailableError(
            f"the store did not answer: {reason[0] if reason else type(exc.orig).__name__}"
        ) from exc
