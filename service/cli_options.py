"""The flags of ``airspring fit`` for the fit options, derived from :mod:`fitting.options`.

:func:`with_fit_options` gives a command one flag per field of
:class:`fitting.FitOptions`, with the option's flag, placeholder, limits,
default and description; the command receives the options that were given.
Only :mod:`fitting.options` is imported, not the numerics, so the command line
still starts quickly.
"""

from __future__ import annotations

import functools
import inspect
import typing
from collections.abc import Callable, Mapping
from typing import Annotated, Any

import typer

from fitting.options import FitOptions, Option, option_specs, parse_option
from model.errors import OptionError

__all__ = ["fit_option_parameters", "given_options", "with_fit_options"]


def _check_text(name: str) -> Callable[[Any], Any]:
    """A callback that refuses text the option's grammar cannot read, as a usage error."""

    def check(value: Any) -> Any:
        if value:
            try:
                parse_option(name, value)
            except OptionError as exc:
                raise typer.BadParameter(str(exc)) from None
        return value

    return check


def _check_number(name: str, spec: Option, whole: bool) -> Callable[[Any], Any]:
    """A callback that refuses a number outside the option's limits, as a usage error."""

    def check(value: Any) -> Any:
        if value is not None:
            try:
                spec.check_number(name, value, whole=whole)
            except OptionError as exc:
                raise typer.BadParameter(str(exc)) from None
        return value

    return check


def _help(spec: Option, default: Any) -> str:
    if spec.grammar in ("values", "ranges"):
        return f"{spec.description} (repeatable)"
    if spec.grammar == "range" or isinstance(default, bool):
        return spec.description
    return f"{spec.description} [default: {default}]"


def _parameter(name: str, spec: Option, default: Any, hint: Any) -> inspect.Parameter:
    """The typer parameter of one option; ``None`` (not given) unless it is a switch."""
    flags = spec.flag
    info: dict[str, Any] = {"help": _help(spec, default), "show_default": hint is bool}
    if spec.grammar != "value":
        kind: Any = list[str] | None if spec.grammar in ("values", "ranges") else str | None
        info.update(metavar=spec.metavar, callback=_check_text(name))
        return _keyword(name, kind, None, typer.Option(flags, **info))
    if hint is bool:
        return _keyword(name, bool, default, typer.Option(flags, **info))
    if typing.get_origin(hint) is typing.Literal:
        return _keyword(name, hint | None, None, typer.Option(flags, **info))
    info.update(min=spec.minimum, max=spec.maximum, callback=_check_number(name, spec, hint is int))
    return _keyword(name, hint | None, None, typer.Option(flags, **info))


def _keyword(name: str, kind: Any, default: Any, option: Any) -> inspect.Parameter:
    annotation = Annotated[kind, option]
    return inspect.Parameter(
        name, inspect.Parameter.KEYWORD_ONLY, default=default, annotation=annotation
    )


def fit_option_parameters() -> list[inspect.Parameter]:
    """One keyword parameter per fit option, annotated for typer."""
    hints = typing.get_type_hints(FitOptions)
    return [
        _parameter(name, spec, default, hints[name])
        for name, (spec, default) in option_specs().items()
    ]


def given_options(values: Mapping[str, Any]) -> dict[str, Any]:
    """The options that were given, as :class:`~fitting.FitOptions` takes them (text parsed)."""
    specs = option_specs()
    out: dict[str, Any] = {}
    for name, value in values.items():
        if value is None or value == []:
            continue
        if specs[name][0].grammar != "value":
            value = parse_option(name, value)
        out[name] = value
    return out


def with_fit_options(command: Callable[..., None]) -> Callable[..., None]:
    """``command`` with a flag per fit option in place of its parameter ``options``.

    ``command`` receives ``options``, the fit options given on the command
    line (:func:`given_options`), and ``option_text``, the text of ``fixed``
    and ``bounds`` as typed (the form fields of an upload to a service).
    """
    signature = inspect.signature(command, eval_str=True)
    own = [p for p in signature.parameters.values() if p.name not in ("options", "option_text")]
    at = list(signature.parameters).index("options")
    generated = fit_option_parameters()
    names = [p.name for p in generated]

    @functools.wraps(command)
    def run(*args: Any, **kwargs: Any) -> None:
        given = {n: kwargs.pop(n) for n in names}
        text = {n: given[n] or [] for n in ("fixed", "bounds")}
        command(*args, options=given_options(given), option_text=text, **kwargs)

    later = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in own[at:]]
    parameters = own[:at] + generated + later
    run.__signature__ = signature.replace(parameters=parameters)  # type: ignore[attr-defined]
    run.__annotations__ = {p.name: p.annotation for p in parameters}
    return run
