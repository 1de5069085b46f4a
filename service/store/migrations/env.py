"""Alembic's environment: migrations run on the connection :func:`service.store.upgrade`
passes (``config.attributes["connection"]``), within its transaction and lock."""

from __future__ import annotations

from alembic import context

from service.store.tables import metadata

connection = context.config.attributes["connection"]
context.configure(connection=connection, target_metadata=metadata, render_as_batch=True)
with context.begin_transaction():
    context.run_migrations()
