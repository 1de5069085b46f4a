"""Parameter sets of the quarter-car air-spring suspension.

Two containers share the same field names:

* :class:`SuspensionParameters` holds one parameter set of scalars, validated,
  with the paper's nominal values as defaults.
* :class:`ParameterArrays` holds many parameter sets as numpy arrays that
  broadcast against each other and against a frequency axis; it is what the
  fitting layer uses to evaluate thousands of candidates in one call.

The dimensionless set (``alpha, beta1, beta2, xi1, xi2``) and the dimensional
set (``k, k_aux = alpha*k, k1, k2, c1, c2``) are related by eq. (4) and by the
damping ratios of the paper, ``xi = c / (2*sqrt(k*m))``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from model.errors import ParameterError
from model.names import DIMENSIONLESS_NAMES

__all__ = [
    "DIMENSIONLESS_NAMES",
    "DimensionalParameters",
    "ParameterArrays",
    "SuspensionParameters",
]

FloatArray = npt.NDArray[np.float64]

_POSITIVE = ("alpha", "beta2", "xi1", "xi2", "mass", "stiffness")


def _check_stiffness_signs(alpha: Any, beta1: Any) -> None:
    """Raise unless the static and high-frequency stiffness are positive.

    In units of k the air spring (without the rubber spring) has the static
    stiffness ``beta1 + alpha/(1+alpha)`` (orifice open) and the
    high-frequency stiffness ``1 + beta1`` (orifice closed). Both must be
    positive for a negative ``beta1`` to describe a usable bellows.
    """
    static = np.asarray(beta1 + alpha / (1.0 + alpha))
    high = np.asarray(1.0 + beta1)
    if not np.all(static > 0):
        raise ParameterError(
            "beta1",
            "static stiffness beta1 + alpha/(1+alpha) must be positive; "
            "beta1 is too negative for this alpha",
        )
    if not np.all(high > 0):
        raise ParameterError("beta1", "high-frequency stiffness 1 + beta1 must be positive")


@dataclass(frozen=True, slots=True)
class SuspensionParameters:
    """One parameter set of the quarter-car air-spring suspension (Fig. 2).

    Parameters
    ----------
    alpha : float
        Volume ratio ``V / V_aux`` of air bag over auxiliary reservoir, eq. (3) [-].
    beta1 : float
        Effective-area stiffness over air-spring stiffness, ``k1 / k`` [-]. May be
        zero or negative (an effective area that shrinks under compression) as
        long as the static and high-frequency stiffness stay positive.
    beta2 : float
        Rubber (safety) spring stiffness over air-spring stiffness, ``k2 / k`` [-].
    xi1 : float
        Damping ratio of the orifice between bag and reservoir,
        ``c1 / (2 sqrt(k m))`` [-].
    xi2 : float
        Damping ratio of the rubber spring, ``c2 / (2 sqrt(k m))`` [-].
    mass : float
        Quarter-car body mass ``m`` [kg].
    stiffness : float
        Air-spring pressure stiffness ``k = A_ef^2 p n / V``, eq. (2) [N/m].

    Raises
    ------
    ParameterError
        If a value is not finite, if ``alpha, beta2, xi1, xi2, mass`` or
        ``stiffness`` is not positive, or if ``beta1`` makes the static or
        high-frequency stiffness non-positive. The message names the field.

    Examples
    --------
    >>> p = SuspensionParameters()          # the paper's nominal set
    >>> p.alpha, p.stiffness
    (0.6, 1200000.0)
    """

    alpha: float = 0.6
    beta1: float = 0.1
    beta2: float = 4.0
    xi1: float = 0.2
    xi2: float = 0.3
    mass: float = 9600.0
    stiffness: float = 1.2e6

    def __post_init__(self) -> None:
        for f in fields(self):
            raw = getattr(self, f.name)
            if isinstance(raw, bool) or not isinstance(raw, int | float | np.floating | np.integer):
                raise ParameterError(f.name, f"must be a real number, got {raw!r}")
            value = float(raw)
            if not math.isfinite(value):
                raise ParameterError(f.name, f"must be finite, got {value!r}")
            if f.name in _POSITIVE and value <= 0:
                raise ParameterError(f.name, f"must be positive, got {value!r}")
            object.__setattr__(self, f.name, value)
        _check_stiffness_signs(self.alpha, self.beta1)

    @property
    def natural_circular_frequency(self) -> float:
        """``omega0 = sqrt(k/m)`` [rad/s], the frequency that makes ``lambda`` dimensionless."""
        return math.sqrt(self.stiffness / self.mass)

    def dimensionless(self) -> dict[str, float]:
        """The five dimensionless parameters as a dict, in canonical order."""
        return {name: float(getattr(self, name)) for name in DIMENSIONLESS_NAMES}

    def as_dict(self) -> dict[str, float]:
        """All seven fields as a dict of floats."""
        return {k: float(v) for k, v in asdict(self).items()}

    def with_values(self, **changes: float) -> SuspensionParameters:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)

    def to_dimensional(self) -> DimensionalParameters:
        """Convert to stiffnesses [N/m] and damping constants [N s/m]."""
        k, m = self.stiffness, self.mass
        root = 2.0 * math.sqrt(k * m)
        return DimensionalParameters(
            k=k,
            k_aux=self.alpha * k,
            k1=self.beta1 * k,
            k2=self.beta2 * k,
            c1=self.xi1 * root,
            c2=self.xi2 * root,
            mass=m,
        )

    @classmethod
    def from_dimensional(cls, dim: DimensionalParameters) -> SuspensionParameters:
        """Build from stiffnesses [N/m], damping constants [N s/m] and mass [kg]."""
        if not (math.isfinite(dim.k) and dim.k > 0):
            raise ParameterError("k", f"must be positive and finite, got {dim.k!r}")
        if not (math.isfinite(dim.mass) and dim.mass > 0):
            raise ParameterError("mass", f"must be positive and finite, got {dim.mass!r}")
        root = 2.0 * math.sqrt(dim.k * dim.mass)
        return cls(
            alpha=dim.k_aux / dim.k,
            beta1=dim.k1 / dim.k,
            beta2=dim.k2 / dim.k,
            xi1=dim.c1 / root,
            xi2=dim.c2 / root,
            mass=dim.mass,
            stiffness=dim.k,
        )


@dataclass(frozen=True, slots=True)
class DimensionalParameters:
    """The suspension of Fig. 2 in physical units.

    Parameters
    ----------
    k : float
        Air-spring stiffness from the bag volume, eq. (2) [N/m].
    k_aux : float
        Stiffness of the auxiliary reservoir volume, ``alpha*k``, eq. (4) [N/m].
    k1 : float
        Stiffness from the variation of the effective area [N/m].
    k2 : float
        Rubber spring stiffness [N/m].
    c1 : float
        Damping constant of the orifice between bag and reservoir [N s/m].
    c2 : float
        Damping constant of the rubber spring [N s/m].
    mass : float
        Quarter-car body mass [kg].
    """

    k: float
    k_aux: float
    k1: float
    k2: float
    c1: float
    c2: float
    mass: float

    def as_dict(self) -> dict[str, float]:
        """The fields as a dict of floats."""
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True, slots=True)
class ParameterArrays:
    """Many parameter sets at once, as arrays that broadcast.

    Every field is a float array; shapes must broadcast against each other and,
    in the model functions, against the frequency array. To evaluate ``N``
    parameter sets at ``M`` frequencies in one call give the parameters shape
    ``(N, 1)`` and the frequencies shape ``(M,)``: the result has shape ``(N, M)``.

    Parameters
    ----------
    alpha, beta1, beta2, xi1, xi2 : array_like
        Dimensionless parameters, as in :class:`SuspensionParameters` [-].
    mass : array_like
        Body mass [kg].
    stiffness : array_like
        Air-spring stiffness ``k`` [N/m].

    Raises
    ------
    ParameterError
        Under the same rules as :class:`SuspensionParameters`, element by
        element, or if the shapes do not broadcast.

    Examples
    --------
    >>> import numpy as np
    >>> batch = ParameterArrays.from_base(alpha=np.linspace(0.2, 2.0, 5)[:, None])
    >>> batch.shape
    (5, 1)
    """

    alpha: FloatArray
    beta1: FloatArray
    beta2: FloatArray
    xi1: FloatArray
    xi2: FloatArray
    mass: FloatArray
    stiffness: FloatArray

    def __post_init__(self) -> None:
        for f in fields(self):
            try:
                value = np.array(getattr(self, f.name), dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ParameterError(f.name, f"must be an array of real numbers ({exc})") from exc
            if not np.all(np.isfinite(value)):
                raise ParameterError(f.name, "must be finite everywhere")
            if f.name in _POSITIVE and not np.all(value > 0):
                raise ParameterError(f.name, "must be positive everywhere")
            value.setflags(write=False)
            object.__setattr__(self, f.name, value)
        try:
            np.broadcast_shapes(*(getattr(self, f.name).shape for f in fields(self)))
        except ValueError as exc:
            raise ParameterError("shape", f"parameter arrays do not broadcast ({exc})") from exc
        _check_stiffness_signs(self.alpha, self.beta1)

    @property
    def shape(self) -> tuple[int, ...]:
        """The broadcast shape of all fields."""
        return np.broadcast_shapes(*(getattr(self, f.name).shape for f in fields(self)))

    @classmethod
    def from_base(
        cls, base: SuspensionParameters | None = None, **arrays: npt.ArrayLike
    ) -> ParameterArrays:
        """Vary some fields of ``base`` (default: the nominal set) over arrays."""
        base = SuspensionParameters() if base is None else base
        unknown = set(arrays) - {f.name for f in fields(cls)}
        if unknown:
            raise ParameterError(sorted(unknown)[0], "is not a suspension parameter")
        values: dict[str, Any] = base.as_dict()
        values.update(arrays)
        return cls(**values)

    @classmethod
    def from_sets(cls, sets: list[SuspensionParameters]) -> ParameterArrays:
        """Stack scalar parameter sets along a first axis of shape ``(N, 1)``."""
        if not sets:
            raise ParameterError("sets", "at least one parameter set is needed")
        cols = {f.name: np.array([[getattr(s, f.name)] for s in sets]) for f in fields(cls)}
        return cls(**cols)

    def item(self, index: int | tuple[int, ...]) -> SuspensionParameters:
        """The parameter set at ``index`` of the broadcast shape."""
        shape = self.shape
        values = {
            f.name: float(np.broadcast_to(getattr(self, f.name), shape)[index])
            for f in fields(self)
        }
        return SuspensionParameters(**values)

    @staticmethod
    def names() -> tuple[str, ...]:
        """Field names, in order."""
        return tuple(f.name for f in fields(ParameterArrays))


def coerce_mapping(values: Mapping[str, float]) -> SuspensionParameters:
    """Build a :class:`SuspensionParameters` from a mapping, naming unknown keys."""
    known = {f.name for f in fields(SuspensionParameters)}
    for key in values:
        if key not in known:
            raise ParameterError(key, "is not a suspension parameter")
    return SuspensionParameters(**dict(values))
