"""The schemas of the fit options, derived from their one definition in :mod:`fitting.options`.

Each field of :class:`fitting.FitOptions` becomes a field of the request
schemas (``fixed`` and ``bounds`` of :class:`FitSetup`, the others in
:class:`FitOptionsIn`) and of the :class:`OptionsUsed` echo, with the option's
type, limits and description; nothing about an option is written here.
Whatever the schema cannot check (an order, a combination) the options check
themselves, and :func:`service.fits.fit_options` names the request field.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model

from fitting.options import FitOptions, Option, option_specs
from service.schema_types import Finite, StrictModel

__all__ = [
    "SERVICE_NOTES",
    "SETUP_OPTIONS",
    "FitOptionsIn",
    "FitSetup",
    "OptionsUsed",
    "request_path",
]

#: The options given beside ``options`` in a request, not inside it.
SETUP_OPTIONS = ("fixed", "bounds")

#: The service's own words on an option, after the definition's.
SERVICE_NOTES = {
    "time_budget_s": "Default and upper limit AIRSPRING_FIT_TIME_BUDGET_S "
    "(a larger value is lowered to it).",
}


def _schema_type(hint: Any, spec: Option) -> Any:
    """The pydantic type of an option's Python type: floats finite, mappings keyed by name."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is float:
        return Finite
    if origin is Mapping:
        names = Literal.__getitem__(spec.names)
        return dict[names, _schema_type(args[1], spec)]  # type: ignore[misc, valid-type]
    if origin is tuple:
        return tuple[tuple(_schema_type(a, spec) for a in args)]  # type: ignore[misc]
    if origin in (typing.Union, types.UnionType):
        return typing.Union[tuple(_schema_type(a, spec) for a in args)]  # noqa: UP007
    return hint


def _field(name: str, *, required: bool = False) -> tuple[Any, Any]:
    """``(type, Field)`` of option ``name``: a request field with its default, or a required one."""
    spec, default = option_specs()[name]
    hint = typing.get_type_hints(FitOptions)[name]
    numeric = hint in (int, float)  # a pair's limits the options check themselves
    limits = {"ge": spec.minimum, "le": spec.maximum, "gt": spec.exclusive_minimum}
    if not numeric:
        limits = {}
    description = " ".join(filter(None, (spec.description, SERVICE_NOTES.get(name))))
    kwargs: dict[str, Any] = {k: v for k, v in limits.items() if v is not None}
    if required:
        return _schema_type(hint, spec), Field(description=description)
    if name in SERVICE_NOTES:  # the service's setting decides the default
        return _schema_type(hint, spec) | None, Field(None, description=description, **kwargs)
    if isinstance(default, Mapping):
        return _schema_type(hint, spec), Field(
            default_factory=dict, description=description, **kwargs
        )
    return _schema_type(hint, spec), Field(default, description=description, **kwargs)


class _FitOptionsBase(StrictModel):
    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "priors": {"xi2": [0.3, 0.1]},
                    "band_hz": [0.2, 8.0],
                    "intervals": "wald",
                    "max_starts": 64,
                    "seed": 1,
                }
            ]
        },
    )


def _model(name: str, base: type[BaseModel], doc: str, **fields: Any) -> Any:
    return create_model(name, __base__=base, __doc__=doc, __module__=__name__, **fields)


if TYPE_CHECKING:  # the type checker sees the classes; the fields are made below

    class FitOptionsIn(StrictModel): ...

    class FitSetup(StrictModel): ...

    class OptionsUsed(BaseModel): ...

else:
    FitOptionsIn = _model(
        "FitOptionsIn",
        _FitOptionsBase,
        "How to fit, besides what is fixed and bounded (`fitting.FitOptions`; docs/fitting.md).",
        **{n: _field(n) for n in option_specs() if n not in SETUP_OPTIONS},
    )
    FitSetup = _model(
        "FitSetup",
        StrictModel,
        "What is fixed, how the others are bounded, and how to fit.",
        **{n: _field(n) for n in SETUP_OPTIONS},
        options=(FitOptionsIn, Field(default_factory=FitOptionsIn)),
    )
    OptionsUsed = _model(
        "OptionsUsed",
        BaseModel,
        "The options in force, after defaults and the service's limits.",
        **{n: _field(n, required=True) for n in option_specs()},
    )


def request_path(field: str) -> tuple[str, ...]:
    """Where an option's field (``"priors.xi2"``, as an OptionError names it) is in a request."""
    path = tuple(field.split("."))
    return path if path[0] in SETUP_OPTIONS else ("options", *path)
