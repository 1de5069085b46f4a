"""Content negotiation and the CSV writer."""

from __future__ import annotations

import numpy as np
import pytest

from service.errors import NotAcceptableError
from service.formats import CURVE_REPRESENTATIONS, Representation, csv_text, negotiate

R = Representation


@pytest.mark.parametrize(
    ("accept", "chosen"),
    [
        (None, R.JSON),
        ("", R.JSON),
        ("*/*", R.JSON),
        ("garbage", R.JSON),
        ("application/json", R.JSON),
        ("text/csv", R.CSV),
        ("TEXT/CSV; charset=utf-8", R.CSV),
        ("image/*", R.PNG),
        ("image/*, image/svg+xml", R.SVG),
        ("image/png;q=0.2, image/svg+xml;q=0.8", R.SVG),
        ("text/*;q=0.9, */*;q=0.1", R.CSV),
        ("application/json;q=0, */*", R.CSV),
        ("text/html, */*;q=0.8", R.JSON),
        ("image/png;q=oops, text/csv;q=0.5", R.CSV),
    ],
)
def test_negotiate(accept: str | None, chosen: Representation) -> None:
    assert negotiate(accept, CURVE_REPRESENTATIONS) is chosen


@pytest.mark.parametrize("accept", ["application/xml", "text/html", "*/*;q=0", "image/gif"])
def test_nothing_acceptable(accept: str) -> None:
    with pytest.raises(NotAcceptableError) as info:
        negotiate(accept, CURVE_REPRESENTATIONS)
    assert info.value.offered == [r.value for r in CURVE_REPRESENTATIONS]


def test_csv_text_writes_exact_floats() -> None:
    text = csv_text(
        ["a = 1", "b = 2"],
        {"x": np.array([0.1, 1 / 3]), "name": ["p", "q,r"], "n": [1, 2]},
    )
    assert text == '# a = 1\n# b = 2\nx,name,n\n0.1,p,1\n0.3333333333333333,"q,r",2\n'
    assert float(text.splitlines()[-1].split(",")[0]) == 1 / 3


def test_csv_columns_must_have_equal_lengths() -> None:
    with pytest.raises(ValueError):
        csv_text([], {"x": [1.0, 2.0], "y": [1.0]})
