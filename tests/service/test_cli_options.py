"""The flags of ``airspring fit`` agree with the definition of the fit options."""

from __future__ import annotations

import re
from typing import Any

import pytest
import typer.main

from fitting.options import option_specs
from service.cli import app
from service.cli_options import given_options

SPECS = option_specs()


def _fit_command() -> Any:
    group: Any = typer.main.get_command(app)
    return group.commands["fit"]


@pytest.mark.parametrize("name", list(SPECS))
def test_each_option_has_its_flag_help_and_limits(name: str) -> None:
    spec, default = SPECS[name]
    (param,) = [p for p in _fit_command().params if p.name == name]
    assert spec.flag.split("/")[0] in param.opts
    assert param.help.startswith(spec.description)
    if isinstance(default, bool):
        assert param.default is default
    else:
        assert param.default is None  # not given: the defaults of the options (or the service)
    for attr, value in (("min", spec.minimum), ("max", spec.maximum)):
        if value is not None and spec.grammar == "value":
            assert getattr(param.type, attr) == value, (name, attr)


def test_the_help_shows_every_option_with_its_default() -> None:
    from typer.testing import CliRunner

    text = re.sub(r"\s+", " ", CliRunner().invoke(app, ["fit", "--help"]).output)
    for name, (spec, default) in SPECS.items():
        assert spec.flag.split("/")[0] in text, name
        if spec.grammar == "value" and not isinstance(default, bool):
            assert f"[default: {default}]" in text, name


def test_the_flags_give_the_options() -> None:
    given = {name: None for name in SPECS} | {
        "fixed": ["beta2=4"],
        "bounds": ["alpha=0.1:10"],
        "priors": ["xi2=0.3:0.1"],
        "band_hz": "0.2:",
        "max_starts": 32,
        "weighting": True,
    }
    assert given_options(given) == {
        "fixed": {"beta2": 4.0},
        "bounds": {"alpha": (0.1, 10.0)},
        "priors": {"xi2": (0.3, 0.1)},
        "band_hz": (0.2, None),
        "max_starts": 32,
        "weighting": True,
    }


def test_the_docs_table_lists_every_option_with_its_default() -> None:
    from pathlib import Path

    docs = (Path(__file__).parents[2] / "docs" / "fitting.md").read_text()
    table = docs[docs.index("## Options") :]
    for name, (_, default) in SPECS.items():
        row = re.search(rf"^\| `{name}` \| ([^|]+) \|", table, re.M)
        assert row, name
        if isinstance(default, bool | int | float) and not isinstance(default, tuple):
            shown = str(default).lower() if isinstance(default, bool) else f"{default:g}"
            assert row.group(1).strip() == shown, name
