"""Forgetting old rows: ``AIRSPRING_RETENTION_DAYS``."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import Connection, Engine, delete, exists, select, update

from service.store.fits import FINAL_STATES
from service.store.tables import batches, fits, labels, measurements

__all__ = ["purge"]


def purge(engine: Engine, before: datetime) -> dict[str, int]:
    """Remove what was finished or made before ``before``: finished fits, measurements no
    queued or running fit still needs, and batches left without fits.

    Returns
    -------
    dict
        How many ``fits``, ``measurements`` and ``batches`` were removed.
    """
    old_fits = select(fits.c.id).where(fits.c.status.in_(FINAL_STATES), fits.c.finished_at < before)
    needed = exists().where(
        fits.c.measurement_id == measurements.c.id, fits.c.status.in_(("queued", "running"))
    )
    old_measurements = select(measurements.c.id).where(measurements.c.created_at < before, ~needed)
    with engine.begin() as connection:
        fit_ids = list(connection.execute(old_fits).scalars())
        measurement_ids = list(connection.execute(old_measurements).scalars())
        _remove(connection, "fit", fit_ids)
        _remove(connection, "measurement", measurement_ids)
        empty = ~exists().where(fits.c.batch_id == batches.c.id)
        gone_batches = connection.execute(
            delete(batches).where(batches.c.created_at < before, empty)
        ).rowcount
    return {"fits": len(fit_ids), "measurements": len(measurement_ids), "batches": gone_batches}


def _remove(connection: Connection, resource: str, ids: list[str]) -> None:
    """Delete rows and their labels, 500 ids a statement; fits keep their results when
    their measurement goes."""
    table = fits if resource == "fit" else measurements
    for start in range(0, len(ids), 500):
        chunk = ids[start : start + 500]
        owned = (labels.c.resource == resource, labels.c.resource_id.in_(chunk))
        connection.execute(delete(labels).where(*owned))
        if resource == "measurement":
            made = fits.c.measurement_id.in_(chunk)
            connection.execute(update(fits).where(made).values(measurement_id=None))
        connection.execute(delete(table).where(table.c.id.in_(chunk)))
