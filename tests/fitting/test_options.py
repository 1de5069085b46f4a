"""The fit options: one definition, its checks, its text forms."""

from __future__ import annotations

import pickle
from typing import Any

import pytest

from fitting import FitOptions, OptionError
from fitting.options import option_specs, parse_option
from model import ParameterError


def test_every_option_carries_its_definition() -> None:
    specs = option_specs()
    assert list(specs) == list(FitOptions.__dataclass_fields__)
    for name, (spec, default) in specs.items():
        assert spec.description.endswith((".", ")")), name
        assert spec.flag.startswith("--"), name
        assert default == getattr(FitOptions(), name)


@pytest.mark.parametrize(
    ("given", "field"),
    [
        ({"max_starts": 0}, "max_starts"),
        ({"max_starts": 2.5}, "max_starts"),
        ({"max_nfev": 10**8}, "max_nfev"),
        ({"time_budget_s": 0.0}, "time_budget_s"),
        ({"time_budget_s": float("inf")}, "time_budget_s"),
        ({"seed": -1}, "seed"),
        ({"robust": "yes"}, "robust"),
        ({"intervals": "bootstrap"}, "intervals"),
        ({"fixed": {"gamma": 1.0}}, "fixed"),
        ({"bounds": {"alpha": (2.0, 1.0)}}, "bounds.alpha"),
        ({"bounds": {"xi1": (0.0, 1.0)}}, "bounds.xi1"),
        ({"bounds": {"alpha": (1.0,)}}, "bounds.alpha"),
        ({"bounds": {"stiffness": (1e5, 1e7)}}, "bounds.stiffness"),
        ({"priors": {"xi2": (0.3, 0.0)}}, "priors.xi2"),
        ({"priors": {"stiffness": (1e6, 1e5)}}, "priors.stiffness"),
        ({"fixed": {"xi2": 0.3}, "priors": {"xi2": (0.3, 0.1)}}, "priors.xi2"),
        ({"band_hz": (5.0, 1.0)}, "band_hz"),
        ({"band_hz": (-1.0, None)}, "band_hz"),
    ],
)
def test_an_invalid_option_is_refused_naming_it(given: dict[str, Any], field: str) -> None:
    with pytest.raises(OptionError) as info:
        FitOptions(**given)
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")
    assert info.value.errors == [(tuple(field.split(".")), info.value.reason)]


def test_a_fixed_value_the_model_refuses_is_a_parameter_error() -> None:
    with pytest.raises(ParameterError, match=r"fixed\.alpha: must be positive"):
        FitOptions(fixed={"alpha": -1.0})
    assert FitOptions(fixed={"beta1": -0.1}).fixed == {"beta1": -0.1}  # beta1 may be negative


def test_the_error_survives_a_trip_to_a_worker() -> None:
    with pytest.raises(OptionError) as info:
        FitOptions(max_starts=0)
    back = pickle.loads(pickle.dumps(info.value))
    assert (back.field, back.reason, str(back)) == (
        info.value.field,
        info.value.reason,
        str(info.value),
    )


def test_text_forms_read_as_the_options_take_them() -> None:
    assert parse_option("fixed", ["beta2=4", "alpha = 0.6"]) == {"beta2": 4.0, "alpha": 0.6}
    assert parse_option("bounds", ["alpha=0.1:10"]) == {"alpha": (0.1, 10.0)}
    assert parse_option("priors", "xi2=0.3:0.1") == {"xi2": (0.3, 0.1)}
    assert parse_option("band_hz", "0.2:") == (0.2, None)
    assert parse_option("band_hz", ":8") == (None, 8.0)
    options = FitOptions(**{n: parse_option(n, t) for n, t in [("bounds", ["alpha=0.1:10"])]})
    assert options.bounds == {"alpha": (0.1, 10.0)}


@pytest.mark.parametrize(
    ("name", "text", "field"),
    [
        ("fixed", ["alpha"], "fixed"),
        ("fixed", ["alpha=big"], "fixed.alpha"),
        ("fixed", ["alpha=nan"], "fixed.alpha"),
        ("bounds", ["alpha=1"], "bounds.alpha"),
        ("priors", ["xi2=a:b"], "priors.xi2"),
        ("band_hz", "3", "band_hz"),
    ],
)
def test_unreadable_text_names_the_option(name: str, text: Any, field: str) -> None:
    with pytest.raises(OptionError) as info:
        parse_option(name, text)
    assert info.value.field == field


def test_as_dict_holds_every_option_json_ready() -> None:
    import json

    options = FitOptions(bounds={"alpha": (0.1, 10.0)}, band_hz=(0.2, None), seed=3)
    d = options.as_dict()
    assert list(d) == list(option_specs())
    assert json.loads(json.dumps(d)) == d
    assert d["bounds"] == {"alpha": [0.1, 10.0]} and d["band_hz"] == [0.2, None]
