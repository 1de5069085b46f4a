"""``airspring db``: the store's schema (``upgrade``, ``current``)."""

from __future__ import annotations

from typing import Annotated

import typer

__all__ = ["db_app", "upgraded_store_url"]

db_app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,
    help="The store of measurements and fits (AIRSPRING_DATABASE_URL; default: SQLite in "
    "the user's data folder).",
)

_URL = Annotated[
    str | None,
    typer.Option(
        "--url", envvar="AIRSPRING_DATABASE_URL", show_envvar=True, help="The store's URL."
    ),
]


def upgraded_store_url(url: str | None) -> str:
    """The store's URL, its schema upgraded to this version's (once, under a lock).

    Raises
    ------
    service.store.StoreError
        If it cannot be opened or upgraded.
    """
    from service.store import database_url, open_store, upgrade

    resolved = database_url(url)
    engine = open_store(resolved)
    try:
        upgrade(engine)
    finally:
        engine.dispose()
    return resolved


def _shown(url: str) -> str:
    from sqlalchemy.engine import make_url

    return make_url(url).render_as_string(hide_password=True)


@db_app.command()
def upgrade(url: _URL = None) -> None:
    """Bring the store's schema to this version's; rows are kept (replicas starting
    together do this once, under a lock)."""
    from service.cli import reported
    from service.store.database import head_revision

    with reported():
        resolved = upgraded_store_url(url)
    typer.echo(f"{_shown(resolved)}: schema at revision {head_revision()}")


@db_app.command()
def current(url: _URL = None) -> None:
    """Print the store's schema revision and the one this version expects."""
    from service.cli import reported
    from service.store import database_url, open_store
    from service.store.database import current_revision, head_revision

    with reported():
        resolved = database_url(url)
        engine = open_store(resolved)
        try:
            found = current_revision(engine)
        finally:
            engine.dispose()
    typer.echo(f"{_shown(resolved)}: revision {found or 'none (empty)'}, "
               f"this version expects {head_revision()}")  # fmt: skip
