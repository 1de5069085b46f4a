"""Options of an identification: each defined once, with its default, range and meaning.

:class:`FitOptions` is the definition. Each field carries an :class:`Option`
in its metadata (:func:`option_specs`), from which the rest is derived: the
checks of :class:`FitOptions` itself, the HTTP schema (``options`` in a JSON
body, ``fixed`` and ``bounds`` beside it), the multipart form fields, the
``OptionsUsed`` echo of a result and the flags of ``airspring fit`` with their
help. Adding an option is one field here (and its line in ``docs/fitting.md``).

Every refusal is an :class:`~model.OptionError` naming the option (dotted into
its entry: ``bounds.alpha``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, Literal, get_args

from model.errors import OptionError, ParameterError
from model.names import DIMENSIONLESS_NAMES

__all__ = [
    "DEFAULT_BOUNDS",
    "MAX_SEED",
    "STIFFNESS_RANGE_FACTOR",
    "FitOptions",
    "Option",
    "check_pairs",
    "option_specs",
    "parse_option",
    "split_assignment",
]

#: Default bounds of the five parameters [-].
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "alpha": (0.05, 20.0),
    "beta1": (0.001, 5.0),
    "beta2": (0.1, 100.0),
    "xi1": (0.001, 5.0),
    "xi2": (0.001, 5.0),
}

#: When ``k`` is estimated, its default bounds are ``[k/F, k*F]`` around the given value.
STIFFNESS_RANGE_FACTOR = 10.0

ALL_NAMES: tuple[str, ...] = (*DIMENSIONLESS_NAMES, "stiffness")

#: How the 95 % intervals are computed.
IntervalMethod = Literal["profile", "wald"]

#: The largest seed (a signed 64-bit integer: what JSON stores and digests portably).
MAX_SEED = 2**63 - 1

#: How an option is written as text (a CLI flag, a multipart form field).
Grammar = Literal["value", "values", "ranges", "range"]


@dataclass(frozen=True)
class Option:
    """How one option of :class:`FitOptions` is given, checked and described.

    Attributes
    ----------
    description : str
        What it does, with its unit: the schema's description and the CLI's help.
    flag : str
        The ``airspring fit`` flag (``"--max-starts"``).
    grammar : {"value", "values", "ranges", "range"}
        Its text form: one value; repeated ``NAME=VALUE``; repeated
        ``NAME=LOW:HIGH``; one ``LOW:HIGH`` whose ends may be empty.
    metavar : str, optional
        The placeholder shown in the CLI's help.
    minimum, maximum : float, optional
        Inclusive limits of a number.
    exclusive_minimum : float, optional
        A limit a number must exceed.
    names : tuple of str
        The entries a mapping option may have (parameter names).
    pair : tuple of str
        What the two numbers of a pair are (``("low", "high")``).
    """

    description: str
    flag: str
    grammar: Grammar = "value"
    metavar: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: float | None = None
    names: tuple[str, ...] = ()
    pair: tuple[str, str] = ("low", "high")

    def check_number(self, where: str, value: Any, *, whole: bool = False) -> float:
        """``value`` as a float within the limits; an :class:`~model.OptionError` at ``where``."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise OptionError(where, f"must be a number, got {value!r}")
        if whole and not isinstance(value, int):
            raise OptionError(where, f"must be a whole number, got {value!r}")
        number = float(value)
        if not math.isfinite(number):
            raise OptionError(where, f"must be finite, got {value!r}")
        if self.minimum is not None and number < self.minimum:
            raise OptionError(where, f"must be at least {self.minimum:g}, got {value!r}")
        if self.maximum is not None and number > self.maximum:
            raise OptionError(where, f"must be at most {self.maximum:g}, got {value!r}")
        if self.exclusive_minimum is not None and number <= self.exclusive_minimum:
            raise OptionError(where, f"must be above {self.exclusive_minimum:g}, got {value!r}")
        return number


def _option(default: Any = None, *, factory: Any = None, **spec: Any) -> Any:
    """A dataclass field of :class:`FitOptions` carrying its :class:`Option`."""
    metadata = {"option": Option(**spec)}
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    return field(default=default, metadata=metadata)


@functools.cache
def option_specs() -> dict[str, tuple[Option, Any]]:
    """Every option by name: its :class:`Option` and its default, in definition order.

    Made once (the schemas, the form and the CLI flags read it); not to be changed.
    """
    defaults = FitOptions()
    return {f.name: (f.metadata["option"], getattr(defaults, f.name)) for f in fields(FitOptions)}


#: Parameters whose value may be zero or negative (a falling effective area); the
#: others, and their bounds, must be positive.
SIGNED_NAMES = frozenset({"beta1"})


@dataclass(frozen=True)
class FitOptions:
    """Everything that shapes an identification besides the data, mass and stiffness.

    Parameters
    ----------
    fixed : mapping of str to float
        Parameters held at a value (any of ``alpha, beta1, beta2, xi1, xi2``) [-].
    bounds : mapping of str to (float, float)
        Bounds replacing :data:`DEFAULT_BOUNDS` for some parameters [-]; for
        ``stiffness`` [N/m] when it is estimated.
    priors : mapping of str to (float, float)
        Gaussian priors ``(mean, standard deviation)`` on parameters, in the
        parameter's own unit (``stiffness`` in N/m).
    band_hz : (float or None, float or None)
        Only points with ``low <= f <= high`` [Hz] are fitted.
    weighting : bool
        Use the measurement's standard deviations (sigma or coherence) as
        weights; when off, or when the measurement has none, all points weigh
        the same and the noise is estimated from the residuals.
    robust : bool
        Soft-L1 loss in the final fit, so a few outliers do not pull it.
    estimate_stiffness : bool
        Estimate ``k`` as well. Refused unless the Fisher information has full
        rank, which needs a prior on ``stiffness`` or one of the five fixed.
    intervals : {"profile", "wald"}
        95 % intervals from the profile likelihood (default, honest in curved
        valleys) or from the curvature in log-parameter space (faster).
    max_starts : int
        Quasi-random starting points of the global search.
    max_nfev : int
        Largest number of model evaluations (one parameter set at all
        frequencies counts one).
    time_budget_s : float
        Wall-time budget [s]; past it the result is marked not converged.
    seed : int
        Seed of the quasi-random starts: the same input gives the same output.
    diagnose : bool
        When the model does not describe the data, try the common mistakes
        (:mod:`fitting.diagnosis`: conjugate phase, units, a delay, mixed
        quantities) and name the one that explains it, at the cost of a few
        more fits within the same time budget.

    Raises
    ------
    model.OptionError
        Naming the first option that is invalid, and why.
    model.ParameterError
        For a fixed value the model refuses (``fixed.alpha``: must be positive).
    """

    fixed: Mapping[str, float] = _option(
        factory=dict,
        description="Hold a parameter at a value [-], e.g. beta2=4 from the rubber spring's "
        "data sheet; fixing alpha, beta2, xi1 or xi2 resolves the twins.",
        flag="--fix",
        grammar="values",
        metavar="NAME=VALUE",
        names=DIMENSIONLESS_NAMES,
    )
    bounds: Mapping[str, tuple[float, float]] = _option(
        factory=dict,
        description="Bounds [low, high] replacing the defaults for some parameters; "
        "stiffness [N/m] only with estimate_stiffness.",
        flag="--bounds",
        grammar="ranges",
        metavar="NAME=LOW:HIGH",
        names=ALL_NAMES,
    )
    priors: Mapping[str, tuple[float, float]] = _option(
        factory=dict,
        description="A Gaussian prior [mean, standard deviation] in the parameter's unit "
        "(stiffness in N/m, only with estimate_stiffness).",
        flag="--prior",
        grammar="ranges",
        metavar="NAME=MEAN:SD",
        names=ALL_NAMES,
        pair=("mean", "standard deviation"),
    )
    band_hz: tuple[float | None, float | None] = _option(
        (None, None),
        description="Fit only points with low <= f <= high [Hz]; an open end is null "
        "(empty on the command line: 0.2:).",
        flag="--band",
        grammar="range",
        metavar="LOW:HIGH",
        minimum=0.0,
    )
    weighting: bool = _option(
        True,
        description="Weight by sigma or coherence when the measurement has them.",
        flag="--weighting/--no-weighting",
    )
    robust: bool = _option(
        False, description="Soft-L1 loss in the final fit (outliers).", flag="--robust/--no-robust"
    )
    estimate_stiffness: bool = _option(
        False,
        description="Estimate k too; refused as not identifiable unless a prior on stiffness "
        "or one of the five fixed pins the combination the data cannot tell.",
        flag="--estimate-stiffness/--no-estimate-stiffness",
    )
    intervals: IntervalMethod = _option(
        "profile",
        description="95 % intervals from the profile likelihood (honest in curved valleys) "
        "or from the curvature in log-parameter space (faster).",
        flag="--intervals",
    )
    max_starts: int = _option(
        384,
        description="Quasi-random starting points of the global search.",
        flag="--max-starts",
        minimum=1,
        maximum=100_000,
    )
    max_nfev: int = _option(
        200_000,
        description="Most model evaluations (one parameter set at all frequencies counts one).",
        flag="--max-nfev",
        minimum=10,
        maximum=10_000_000,
    )
    time_budget_s: float = _option(
        10.0,
        description="Wall-time budget [s]; past it the result says converged: false.",
        flag="--time-budget",
        exclusive_minimum=0.0,
        maximum=3600,
    )
    seed: int = _option(
        0,
        description="Seed of the quasi-random starts: same input, same output.",
        flag="--seed",
        minimum=0,
        maximum=MAX_SEED,
    )
    diagnose: bool = _option(
        True,
        description="When the model does not describe the data, try the common mistakes "
        "(conjugate phase, units, a delay, mixed quantities) and name the one that explains "
        "it; a few more fits, within the same time budget.",
        flag="--diagnose/--no-diagnose",
    )

    def __post_init__(self) -> None:
        specs = {f.name: f.metadata["option"] for f in fields(self)}
        checked = {
            "fixed": _fixed(specs["fixed"], self.fixed),
            "bounds": check_pairs("bounds", specs["bounds"], self.bounds),
            "priors": check_pairs("priors", specs["priors"], self.priors),
            "band_hz": _band(specs["band_hz"], self.band_hz),
            "time_budget_s": specs["time_budget_s"].check_number(
                "time_budget_s", self.time_budget_s
            ),
        }
        for name in ("max_starts", "max_nfev", "seed"):
            specs[name].check_number(name, getattr(self, name), whole=True)
        for name in ("weighting", "robust", "estimate_stiffness", "diagnose"):
            if not isinstance(getattr(self, name), bool):
                raise OptionError(name, f"must be true or false, got {getattr(self, name)!r}")
        choices = get_args(IntervalMethod)
        if self.intervals not in choices:
            raise OptionError(
                "intervals", f"choose from {', '.join(choices)}; got {self.intervals!r}"
            )
        _check_together(self, checked)
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def bounds_of(self, name: str, stiffness: float) -> tuple[float, float]:
        """The bounds in force for ``name``."""
        if name in self.bounds:
            return self.bounds[name]
        if name == "stiffness":
            return stiffness / STIFFNESS_RANGE_FACTOR, stiffness * STIFFNESS_RANGE_FACTOR
        return DEFAULT_BOUNDS[name]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form, for the provenance of a result."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, Mapping):
                value = {k: list(v) if isinstance(v, tuple) else v for k, v in value.items()}
            out[f.name] = list(value) if isinstance(value, tuple) else value
        return out


def _entries(name: str, spec: Option, mapping: Any) -> list[tuple[str, Any]]:
    if not isinstance(mapping, Mapping):
        raise OptionError(name, f"give a mapping of parameter names, got {mapping!r}")
    for key in mapping:
        if key not in spec.names:
            raise OptionError(
                name, f"{key!r} is not a parameter; choose from {', '.join(spec.names)}"
            )
    return list(mapping.items())


def _fixed(spec: Option, mapping: Any) -> dict[str, float]:
    out = {}
    for key, value in _entries("fixed", spec, mapping):
        out[key] = spec.check_number(f"fixed.{key}", value)
        if key not in SIGNED_NAMES and out[key] <= 0:  # the model's rule: a ParameterError
            raise ParameterError(f"fixed.{key}", f"must be positive, got {value!r}")
    return out


def _pair(where: str, spec: Option, value: Any) -> tuple[float, float]:
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != 2:
        raise OptionError(where, f"give [{', '.join(spec.pair)}], got {value!r}")
    return spec.check_number(where, value[0]), spec.check_number(where, value[1])


def check_pairs(name: str, spec: Option, mapping: Any) -> dict[str, tuple[float, float]]:
    """The pairs of a mapping option (bounds ``[low, high]``, priors ``[mean, sd]``), checked
    against ``spec``: known names, two numbers, low below high (and positive where the
    parameter is), a positive standard deviation.

    Raises
    ------
    model.OptionError
        Naming the entry (``priors.xi2``) and what is wrong.
    """
    out = {}
    for key, value in _entries(name, spec, mapping):
        where = f"{name}.{key}"
        first, second = _pair(where, spec, value)
        if spec.pair == ("low", "high"):
            if not first < second:
                raise OptionError(where, f"low {first:g} must be below high {second:g}")
            if key not in SIGNED_NAMES and first <= 0:
                raise OptionError(where, f"must be positive, got low {first:g}")
        elif not second > 0:
            raise OptionError(where, f"the {spec.pair[1]} must be positive, got {second:g}")
        out[key] = (first, second)
    return out


def _band(spec: Option, value: Any) -> tuple[float | None, float | None]:
    if isinstance(value, str | bytes) or not isinstance(value, Sequence) or len(value) != 2:
        raise OptionError(
            "band_hz", f"give [low, high] in Hz (null for an open end), got {value!r}"
        )
    low, high = (None if v is None else spec.check_number("band_hz", v) for v in value)
    if low is not None and high is not None and not low < high:
        raise OptionError("band_hz", f"low {low:g} must be below high {high:g}")
    return low, high


def _check_together(options: FitOptions, checked: Mapping[str, Any]) -> None:
    """What one option says about another."""
    for name in checked["fixed"]:
        if name in checked["priors"]:
            raise OptionError(f"priors.{name}", f"{name} is also fixed; fix it or give a prior")
    if not options.estimate_stiffness:
        for name in ("bounds", "priors"):
            if "stiffness" in checked[name]:
                raise OptionError(f"{name}.stiffness", "applies only with estimate_stiffness")


def split_assignment(text: str, what: str) -> tuple[str, str]:
    """``("name", "value")`` of ``"name=value"``.

    Raises
    ------
    ValueError
        Saying what was expected (``what`` names the form: ``"NAME=VALUE"``).
    """
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise ValueError(f"give {what}, got {text!r}")
    return name.strip(), value.strip()


def _text_number(where: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise OptionError(where, f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise OptionError(where, f"{text!r} is not finite")
    return value


def _text_range(
    where: str, text: str, *, open_ends: bool = False, form: str = "LOW:HIGH"
) -> tuple[Any, Any]:
    low, sep, high = text.partition(":")
    if not sep:
        raise OptionError(where, f"give {form}, got {text!r}")
    if open_ends:
        ends = [_text_number(where, t) if t.strip() else None for t in (low, high)]
        return ends[0], ends[1]
    return _text_number(where, low), _text_number(where, high)


def parse_option(name: str, text: str | Sequence[str]) -> Any:
    """The value of option ``name`` from its text form: a CLI flag, a multipart form field.

    Parameters
    ----------
    name : str
        An option whose grammar is not ``"value"`` (``fixed``, ``bounds``,
        ``priors``, ``band_hz``).
    text : str or sequence of str
        One ``LOW:HIGH``, or the repeated ``NAME=VALUE`` / ``NAME=LOW:HIGH`` items.

    Returns
    -------
    dict or tuple
        What :class:`FitOptions` takes for ``name``, still to be checked by it.

    Raises
    ------
    model.OptionError
        Naming the option (and its entry) that cannot be read.
    """
    spec, _ = option_specs()[name]
    if spec.grammar == "range":
        return _text_range(name, str(text), open_ends=True)
    items = [text] if isinstance(text, str) else list(text)
    out: dict[str, Any] = {}
    for item in items:
        try:
            key, value = split_assignment(item, spec.metavar or "NAME=VALUE")
        except ValueError as exc:
            raise OptionError(name, str(exc)) from None
        where = f"{name}.{key}"
        form = (spec.metavar or "NAME=LOW:HIGH").partition("=")[2]
        out[key] = (
            _text_number(where, value)
            if spec.grammar == "values"
            else _text_range(where, value, form=form)
        )
    return out
