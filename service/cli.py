"""The ``airspring`` command line."""

from __future__ import annotations

import typer

from model import __version__

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"airspring {__version__}")
        raise typer.Exit(code=0)


@app.callback()
def root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """System identification of railway air-spring suspensions."""


def main() -> None:
    """Entry point of the ``airspring`` console script."""
    app()
