"""Content negotiation: JSON by default, CSV or a plot on request.

A route that computes a curve offers four representations, chosen by the
``Accept`` header (RFC 9110, with q-values): ``application/json`` (the
default, also for a missing header or ``*/*``), ``text/csv`` (the derived values
as leading ``#`` lines, then one header line and the rows), ``image/png`` and
``image/svg+xml`` (plots from :mod:`service.plots`). Routes whose curve is a
transmissibility (a prediction, a fit's model) offer ``application/x-uff`` too:
a Universal File Format dataset 58 file of type 5 (:mod:`fitting.uff_writer`).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from enum import StrEnum
from typing import Any, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt
import orjson
from fastapi import Response
from matplotlib.figure import Figure
from pydantic import BaseModel

from service.errors import NotAcceptableError
from service.plots import render

__all__ = [
    "CURVE_REPRESENTATIONS",
    "TRANSMISSIBILITY_REPRESENTATIONS",
    "Presentable",
    "Representation",
    "UffPresentable",
    "csv_text",
    "encode",
    "json_bytes",
    "json_response",
    "negotiate",
    "negotiate_media",
    "openapi_content",
    "respond",
]


class Representation(StrEnum):
    """A media type a route can answer with."""

    JSON = "application/json"
    CSV = "text/csv"
    PNG = "image/png"
    SVG = "image/svg+xml"
    UFF = "application/x-uff"


#: What routes that compute curves offer, the default first.
CURVE_REPRESENTATIONS = (
    Representation.JSON,
    Representation.CSV,
    Representation.PNG,
    Representation.SVG,
)
#: What routes whose curve is a transmissibility offer: the above and UFF 58.
TRANSMISSIBILITY_REPRESENTATIONS = (*CURVE_REPRESENTATIONS, Representation.UFF)


class Presentable(Protocol):
    """A computed result that can be shown as JSON, CSV or a figure."""

    def to_json(self) -> BaseModel:
        """The response body as a schema object."""
        ...

    def to_csv(self) -> str:
        """The result as CSV text."""
        ...

    def figure(self) -> Figure:
        """The result as a matplotlib figure."""
        ...


@runtime_checkable
class UffPresentable(Presentable, Protocol):
    """A result whose curve is a transmissibility, which can be written as UFF 58 too."""

    def to_uff(self) -> bytes:
        """The curve as a UFF dataset 58 file (function type 5)."""
        ...


def _media_ranges(accept: str) -> list[tuple[str, float]]:
    """``(media range, q)`` pairs of an ``Accept`` header, unparsable ones dropped."""
    ranges = []
    for item in accept.split(","):
        media, *params = (part.strip() for part in item.split(";"))
        if "/" not in media:
            continue
        q = 1.0
        for param in params:
            key, _, value = param.partition("=")
            if key.strip().lower() == "q":
                try:
                    q = float(value)
                except ValueError:
                    q = 0.0
        ranges.append((media.lower(), q))
    return ranges


def _quality(offer: str, ranges: Sequence[tuple[str, float]]) -> tuple[float, int]:
    """q of the most specific media range matching ``offer`` (0 when none does), and
    that specificity (2 exact, 1 ``type/*``, 0 ``*/*``)."""
    kind = offer.split("/")[0]
    best: tuple[int, float] = (-1, 0.0)
    for media, q in ranges:
        if media == offer:
            specificity = 2
        elif media == f"{kind}/*":
            specificity = 1
        elif media == "*/*":
            specificity = 0
        else:
            continue
        best = max(best, (specificity, q))
    return best[1], best[0]


def negotiate(accept: str | None, offered: Sequence[Representation]) -> Representation:
    """The representation to answer with.

    Parameters
    ----------
    accept : str or None
        The ``Accept`` header.
    offered : sequence of Representation
        What the route can produce, preferred first. Of the offers with the
        highest q, the one named most specifically wins, then the first.

    Raises
    ------
    NotAcceptableError
        If the header admits none of ``offered`` (406).
    """
    chosen = negotiate_media(accept, [o.value for o in offered])
    return next(o for o in offered if o.value == chosen)


def negotiate_media(accept: str | None, offered: Sequence[str]) -> str:
    """The media type to answer with, of ``offered`` (preferred first), as :func:`negotiate`.

    Raises
    ------
    NotAcceptableError
        If the header admits none of ``offered`` (406).
    """
    if accept is None or not accept.strip():
        return offered[0]
    ranges = _media_ranges(accept)
    if not ranges:
        return offered[0]
    # Highest q first; among equal q, the offer named most specifically, then the first.
    scored = [(*_quality(offer, ranges), -i, offer) for i, offer in enumerate(offered)]
    q, _, _, best = max(scored)
    if q <= 0:
        raise NotAcceptableError(list(offered))
    return best


def _number(value: Any) -> str:
    return repr(float(value)) if isinstance(value, float | np.floating) else str(value)


def csv_text(
    comments: Sequence[str], columns: Mapping[str, Sequence[Any] | npt.NDArray[Any]]
) -> str:
    """CSV with ``#`` comment lines, a header and one row per index of the columns.

    Floats are written in their shortest exact form (``repr``).
    """
    out = io.StringIO()
    for line in comments:
        out.write(f"# {line}\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns.keys())
    for row in zip(*columns.values(), strict=True):
        writer.writerow(_number(v) for v in row)
    return out.getvalue()


def json_bytes(content: Any) -> bytes:
    """``content`` as compact UTF-8 JSON: dicts, lists, strings, numbers and float arrays.

    Encoded by orjson; numpy arrays (C-contiguous) are written as lists without
    a detour through Python floats. Floats are written in their shortest exact
    form, as pydantic writes them. Not-finite floats become ``null``: callers
    refuse them first.
    """
    return orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY)


def json_response(body: bytes) -> Response:
    """An ``application/json`` response of an already encoded body."""
    return Response(body, media_type=Representation.JSON.value)


def respond(representation: Representation, result: Presentable) -> BaseModel | Response:
    """The response of ``result`` in ``representation`` (JSON: the schema object)."""
    if representation is Representation.JSON:
        return result.to_json()
    body, media_type = encode(representation, result)
    return Response(body, media_type=media_type)


def encode(representation: Representation, result: Presentable) -> tuple[bytes, str]:
    """The body of ``result`` in ``representation`` as bytes, and its media type.

    What a worker process returns for a route (:func:`respond` leaves the JSON
    to FastAPI instead).
    """
    if representation is Representation.JSON:
        return result.to_json().model_dump_json().encode(), representation.value
    if representation is Representation.CSV:
        return result.to_csv().encode(), "text/csv; charset=utf-8"
    if representation is Representation.UFF:
        if not isinstance(result, UffPresentable):
            raise NotAcceptableError([r.value for r in CURVE_REPRESENTATIONS])
        return result.to_uff(), representation.value
    fmt = "png" if representation is Representation.PNG else "svg"
    return render(result.figure(), fmt), representation.value


_CSV_EXAMPLE = "# equivalent_stiffness = 509497.1\nfrequency_hz,magnitude\n0.1,1.0\n"


def openapi_content(
    offered: Sequence[Representation], *, csv_example: str = _CSV_EXAMPLE
) -> dict[str, Any]:
    """The OpenAPI ``content`` of the non-JSON representations of a 200 response."""
    content: dict[str, Any] = {}
    for rep in offered:
        if rep is Representation.CSV:
            content[rep.value] = {"schema": {"type": "string"}, "example": csv_example}
        elif rep in (Representation.PNG, Representation.SVG, Representation.UFF):
            content[rep.value] = {"schema": {"type": "string", "format": "binary"}}
    return content
