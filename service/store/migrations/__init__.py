"""The store's Alembic migrations (``env.py``, ``versions/``)."""
