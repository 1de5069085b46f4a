"""``airspring fits``: the stored fits of a running service (``list``, ``show``)."""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer

__all__ = ["fits_app"]

fits_app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,
    help="The stored fits of a running service (POST /v1/fits, batches).",
)

_Url = Annotated[str, typer.Option(help="The service's base URL.", show_default=False)]
_Key = Annotated[
    str | None,
    typer.Option(envvar="AIRSPRING_API_KEY", help="API key for --url.", show_default=False),
]
_Json = Annotated[bool, typer.Option("--json", help="Print the JSON answer.")]


def _get(url: str, path: str, key: str | None, params: Any = None) -> Any:
    import httpx

    from service.cli import _content, _headers

    answer = httpx.get(url.rstrip("/") + path, params=params,
                       headers=_headers("application/json", key), timeout=60.0)  # fmt: skip
    return json.loads(_content(answer))


@fits_app.command("list")
def list_fits(
    url: _Url,
    api_key: _Key = None,
    status: Annotated[
        list[str] | None, typer.Option(help="Only these states (repeatable).", show_default=False)
    ] = None,
    label: Annotated[
        list[str] | None,
        typer.Option(
            metavar="KEY=VALUE", help="Only fits with this label (repeatable).", show_default=False
        ),
    ] = None,
    limit: Annotated[int, typer.Option(min=1, max=500, help="Most fits listed.")] = 50,
    as_json: _Json = False,
) -> None:
    """List the key's stored fits, newest first."""
    from service.cli import _pairs, reported

    params: list[tuple[str, Any]] = [("limit", limit)]
    params += [("status", s) for s in status or []]
    params += [(f"label.{k}", v) for k, v in _pairs(label, "KEY=VALUE")]
    with reported():
        page = _get(url, "/v1/fits", api_key, params)
    if as_json:
        typer.echo(json.dumps(page, indent=2))
        return
    typer.echo(f"{'id':<32}  {'status':<9}  {'created_at':<27}  labels")
    for f in page["items"]:
        tags = ", ".join(f"{k}={v}" for k, v in f["labels"].items())
        typer.echo(f"{f['id']:<32}  {f['status']:<9}  {f['created_at']:<27}  {tags}")


@fits_app.command("show")
def show_fit(
    fit_id: Annotated[str, typer.Argument(metavar="ID", help="The fit's id.")],
    url: _Url,
    api_key: _Key = None,
    as_json: _Json = False,
) -> None:
    """Show a stored fit: its state, and its result's report or its error."""
    from service import fits
    from service.cli import reported

    with reported():
        fit = _get(url, f"/v1/fits/{fit_id}", api_key)
    if as_json:
        typer.echo(json.dumps(fit, indent=2))
        return
    typer.echo(f"fit {fit['id']}: {fit['status']} (attempts {fit['attempts']})")
    if fit["result"] is not None and fit["kind"] == "load_cases":
        from service.load_case_manifest import report_text

        typer.echo(report_text(fit["result"]).rstrip())
    elif fit["result"] is not None:
        typer.echo(fits.report_text(fit["result"]).rstrip())
    if fit["error"] is not None:
        typer.echo(f"error: {fit['error']['title']}: {fit['error']['detail']}")
