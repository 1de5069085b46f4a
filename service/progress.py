"""A stored fit's progress, written to the store by the worker that runs it.

:class:`StoredProgress` is the ``progress`` of a :class:`~service.fits.FitJob`
made from a stored fit: plain data that crosses to the worker process (or a
Dask worker that reaches the same database), where each stage the
identification reports after its first :data:`QUIET_S` is written to the
fit's row, and read by ``GET /v1/fits/{id}`` and its event stream.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import Engine

from service.store.database import open_store
from service.store.fits import set_progress

__all__ = ["QUIET_S", "StoredProgress"]

#: How long after a fit's start its stages begin to be written [s].
QUIET_S = 0.2

_log = logging.getLogger("service.progress")
#: One engine per database in each worker process.
_ENGINES: dict[str, Engine] = {}


@dataclass(slots=True)
class StoredProgress:
    """Writes the stages of fit ``fit_id``, run by ``worker``, to the store at ``url``.

    A stage reached within :data:`QUIET_S` of the first is not written: a fit that
    quick is done before anyone could watch it, and its writes would cost more than
    its stages tell.
    """

    url: str = field(repr=False)  # may hold the database's password
    fit_id: str
    worker: str
    started: float | None = field(default=None, compare=False)

    def __call__(self, stage: Mapping[str, Any]) -> None:
        """Record ``stage``; a failure to write is logged, never the fit's failure."""
        now = time.monotonic()
        if self.started is None:
            self.started = now
        if now - self.started < QUIET_S:
            return
        try:
            engine = _ENGINES.get(self.url)
            if engine is None:
                engine = _ENGINES[self.url] = open_store(self.url)
            set_progress(engine, self.fit_id, self.worker, stage)
        except Exception:
            _log.exception("a fit's progress could not be written")
