"""On PostgreSQL, a function that holds an owner's queue and then counts its queued fits.

``airspring_queued_after_lock(owner, key)`` takes the advisory lock ``key`` for the
rest of the transaction, then counts the owner's queued fits. It is ``VOLATILE``, so at
READ COMMITTED (every session of the store is, ``service.store.database.open_store``) its
count runs on a snapshot taken after the lock was granted: an insert committed by another
request that held the lock before is counted. ``key`` is the owner's lock,
``service.store.fits._queue_key(owner)``, as the batches' transactions take it. This
lets one statement, committed on its own, check the cap of queued fits and insert a fit
(``service.store.fits``), where a transaction of the lock, the insert and their commit
took four round trips.
SQLite needs no function (one writer at a time).

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-17
"""

from __future__ import annotations

from alembic import op

revision = "0005"
down_revision: str | None = "0004"
branch_labels = None
depends_on = None

_FUNCTION = """
CREATE OR REPLACE FUNCTION airspring_queued_after_lock(p_owner text, p_key bigint)
RETURNS bigint LANGUAGE plpgsql VOLATILE AS $$
BEGIN
    PERFORM pg_advisory_xact_lock(p_key);
    RETURN (SELECT count(*) FROM fits WHERE fits.owner = p_owner AND fits.status = 'queued');
END
$$
"""


def upgrade() -> None:
    if op.get_bind().dialect.name == "postgresql":
        op.execute(_FUNCTION)


def downgrade() -> None:
    if op.get_bind().dialect.name == "postgresql":
        op.execute("DROP FUNCTION IF EXISTS airspring_queued_after_lock(text, bigint)")
