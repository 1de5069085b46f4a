"""The request schemas, the form and the echo of the fit options agree with their definition."""

from __future__ import annotations

import typing
from typing import Any

import pytest

from fitting import FitOptions
from fitting.options import option_specs
from service.fits import fit_options, setup_from_form
from service.option_schemas import SETUP_OPTIONS, FitOptionsIn, FitSetup, OptionsUsed
from service.schemas import IdentifyResponse

SPECS = option_specs()


def _property(name: str) -> dict[str, Any]:
    schema = FitSetup.model_json_schema()
    if name in SETUP_OPTIONS:
        return dict(schema["properties"][name])
    return dict(schema["$defs"]["FitOptionsIn"]["properties"][name])


@pytest.mark.parametrize("name", list(SPECS))
def test_each_option_is_in_the_request_schema_as_defined(name: str) -> None:
    spec, default = SPECS[name]
    prop = _property(name)
    assert prop["description"].startswith(spec.description)
    if name == "time_budget_s":  # the service's setting is the default
        assert prop["default"] is None
        limits = next(p for p in prop["anyOf"] if p.get("type") == "number")
        assert limits["exclusiveMinimum"] == spec.exclusive_minimum
        assert limits["maximum"] == spec.maximum
        return
    if not isinstance(default, dict):
        assert prop["default"] == (list(default) if isinstance(default, tuple) else default)
    for key, value in (("minimum", spec.minimum), ("maximum", spec.maximum)):
        if value is not None and name != "band_hz":
            assert prop[key] == value, (name, key)
    if spec.names:
        assert prop["propertyNames"]["enum"] == list(spec.names)


def test_the_schemas_hold_every_option_and_nothing_else() -> None:
    names = set(SPECS)
    assert set(FitOptionsIn.model_fields) == names - set(SETUP_OPTIONS)
    assert set(FitSetup.model_fields) == set(SETUP_OPTIONS) | {"options"}
    assert set(OptionsUsed.model_fields) == names
    assert all(f.is_required() for f in OptionsUsed.model_fields.values())


def test_the_echo_of_every_option_is_what_the_options_hold() -> None:
    options = FitOptions(bounds={"alpha": (0.1, 10.0)}, priors={"xi2": (0.3, 0.1)}, seed=4)
    used = OptionsUsed.model_validate(options.as_dict())
    assert used.model_dump(mode="json") == options.as_dict()
    assert IdentifyResponse.model_fields["provenance"].annotation is not None


def test_json_and_form_give_the_same_options() -> None:
    json_setup = FitSetup.model_validate(
        {
            "fixed": {"beta2": 4},
            "bounds": {"alpha": [0.1, 10]},
            "options": {"band_hz": [0.2, None], "max_starts": 32, "intervals": "wald"},
        }
    )
    form_setup = setup_from_form(
        ["beta2=4"],
        ["alpha=0.1:10"],
        '{"band_hz": [0.2, null], "max_starts": 32, "intervals": "wald"}',
    )
    a = fit_options(json_setup, time_budget_cap_s=10.0)
    b = fit_options(form_setup, time_budget_cap_s=10.0)
    assert a == b
    assert a.fixed == {"beta2": 4.0} and a.max_starts == 32 and a.band_hz == (0.2, None)


def test_the_service_caps_the_time_budget() -> None:
    setup = FitSetup.model_validate({"options": {"time_budget_s": 60}})
    assert fit_options(setup, time_budget_cap_s=10.0).time_budget_s == 10.0
    assert fit_options(FitSetup(), time_budget_cap_s=7.0).time_budget_s == 7.0


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"bounds": {"alpha": [2, 1]}}, ("bounds", "alpha")),
        ({"options": {"priors": {"xi2": [0.3, 0]}}}, ("options", "priors", "xi2")),
        ({"bounds": {"stiffness": [1e5, 1e7]}}, ("bounds", "stiffness")),
        ({"options": {"band_hz": [5, 1]}}, ("options", "band_hz")),
    ],
)
def test_a_refusal_of_the_options_names_the_request_field(
    body: dict[str, Any], field: tuple[str, ...]
) -> None:
    from model import RequestFieldError

    with pytest.raises(RequestFieldError) as info:
        fit_options(FitSetup.model_validate(body), time_budget_cap_s=10.0)
    assert info.value.errors[0][0] == field


def test_option_types_follow_the_definition() -> None:
    hints = typing.get_type_hints(FitOptions)
    assert FitOptionsIn.model_fields["max_starts"].annotation is hints["max_starts"]
    assert FitOptionsIn.model_fields["robust"].annotation is hints["robust"]
