"""The air spring's own constants, shared by its load cases, and the model at one load.

A test campaign measures one suspension at several loads. The levelling valve
keeps the height, so the gauge pressure rises with the load (``p_g A_ef = m g``)
while the geometry, the reservoir and the rubber spring stay the same. With
eq. (1)-(4) as :mod:`model.physical` implements them (gauge pressure for the
effective-area term, absolute pressure ``p = p_g + p_atm`` for the gas law),
six constants then describe every load:

=================================  ==================  ======  ==============================
constant                            meaning (eq.)       unit    at one load
=================================  ==================  ======  ==============================
``bag_stiffness_per_pa_m``          A_ef^2 n / V (2)    m       k = it * p
``reservoir_stiffness_per_pa_m``    A_ef^2 n / V_aux    m       alpha = it / bag_stiffness...
``area_slope_m``                    dA_ef/dz (1)        m       beta1 k = it * p_g
``orifice_damping_n_s_per_m``       c1                  N s/m   xi1 = c1 / (2 sqrt(k m))
``rubber_stiffness_n_per_m``        k2                  N/m     beta2 = k2 / k
``rubber_damping_n_s_per_m``        c2                  N s/m   xi2 = c2 / (2 sqrt(k m))
=================================  ==================  ======  ==============================

:func:`parameters_at_load` maps the constants and a load (mass, gauge
pressure) to the model's parameters; :func:`constants_from_parameters` is its
inverse for one load.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass

from model.errors import ParameterError
from model.parameters import SuspensionParameters
from model.physical import STANDARD_ATMOSPHERE_PA

__all__ = [
    "CONSTANT_NAMES",
    "SHARING_MODES",
    "AirSpringConstants",
    "constants_from_parameters",
    "mode_allowed",
    "parameters_at_load",
]

#: The six constants, in their canonical order (the JSON names).
CONSTANT_NAMES: tuple[str, ...] = (
    "bag_stiffness_per_pa_m",
    "reservoir_stiffness_per_pa_m",
    "area_slope_m",
    "orifice_damping_n_s_per_m",
    "rubber_stiffness_n_per_m",
    "rubber_damping_n_s_per_m",
)


#: How a constant may vary over the loads of a campaign, and the constants each mode is
#: for (None: any). ``shared``: one value; ``per_case``: a value per load case (none at a
#: new load); ``proportional_to_pressure``: ``c1 = c1_0 p / p_atm`` (the air's density),
#: with ``c1_0`` the value at zero gauge pressure.
SHARING_MODES: dict[str, tuple[str, ...] | None] = {
    "shared": None,
    "per_case": None,
    "proportional_to_pressure": ("orifice_damping_n_s_per_m",),
}


def mode_allowed(name: str, mode: str) -> bool:
    """Whether ``mode`` is a sharing mode of :data:`SHARING_MODES` that constant ``name`` takes."""
    if name not in CONSTANT_NAMES or mode not in SHARING_MODES:
        return False
    allowed = SHARING_MODES[mode]
    return allowed is None or name in allowed


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(name, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(name, f"must be positive and finite, got {value!r}")
    return v


@dataclass(frozen=True)
class AirSpringConstants:
    """What an air spring keeps from one load to the next.

    Parameters
    ----------
    bag_stiffness_per_pa_m : float
        ``A_ef^2 n / V`` [m]: the bag's stiffness per pascal of absolute pressure.
    reservoir_stiffness_per_pa_m : float
        ``A_ef^2 n / V_aux`` [m]: the reservoir's, likewise.
    area_slope_m : float
        ``dA_ef/dz`` [m]; ``k1 = area_slope_m * p_g`` (gauge).
    orifice_damping_n_s_per_m : float
        ``c1`` [N s/m].
    rubber_stiffness_n_per_m : float
        ``k2`` [N/m].
    rubber_damping_n_s_per_m : float
        ``c2`` [N s/m].
    """

    bag_stiffness_per_pa_m: float
    reservoir_stiffness_per_pa_m: float
    area_slope_m: float
    orifice_damping_n_s_per_m: float
    rubber_stiffness_n_per_m: float
    rubber_damping_n_s_per_m: float

    def __post_init__(self) -> None:
        for name in CONSTANT_NAMES:
            value = getattr(self, name)
            if name == "area_slope_m":
                if isinstance(value, bool) or not math.isfinite(float(value)):
                    raise ParameterError(name, f"must be a finite number, got {value!r}")
                object.__setattr__(self, name, float(value))
            else:
                object.__setattr__(self, name, _positive(name, value))

    def as_dict(self) -> dict[str, float]:
        """The six constants by JSON name."""
        return asdict(self)


def parameters_at_load(
    constants: AirSpringConstants,
    *,
    mass: float,
    gauge_pressure_pa: float,
    ambient_pressure_pa: float = STANDARD_ATMOSPHERE_PA,
    sharing: Mapping[str, str] | None = None,
) -> SuspensionParameters:
    """The model's parameters of the air spring carrying ``mass`` at ``gauge_pressure_pa``.

    Parameters
    ----------
    constants : AirSpringConstants
        The air spring.
    mass : float
        Body mass m [kg].
    gauge_pressure_pa : float
        Gauge pressure p_g of the bag at this load [Pa].
    ambient_pressure_pa : float
        p_atm [Pa] (default 101325): ``p = p_g + p_atm`` in the gas-law terms.
    sharing : mapping of str to str, optional
        A mode of :data:`SHARING_MODES` by constant (default ``"shared"``):
        ``proportional_to_pressure`` scales the orifice damping by ``p / p_atm``.

    Returns
    -------
    SuspensionParameters
        ``alpha, beta1, beta2, xi1, xi2``, ``mass`` and ``stiffness`` k [N/m].

    Raises
    ------
    ParameterError
        A mass or pressure that is not positive, parameters the model refuses, or
        a mode that has no value at a new load (``per_case``; ``sharing.<name>``).
    """
    m = _positive("mass", mass)
    p_g = _positive("gauge_pressure_pa", gauge_pressure_pa)
    p_atm = _positive("ambient_pressure_pa", ambient_pressure_pa)
    p = p_g + p_atm
    c = constants
    k = c.bag_stiffness_per_pa_m * p
    damping = 2.0 * math.sqrt(k * m)
    if not (0.0 < k < math.inf and 0.0 < damping < math.inf):  # under- or overflow
        raise ParameterError(
            "bag_stiffness_per_pa_m",
            f"gives k = {k:g} N/m and 2 sqrt(k m) = {damping:g} N s/m at this load: too "
            "extreme for floating-point arithmetic; give the constants in their units",
        )
    c1 = c.orifice_damping_n_s_per_m * _scale(sharing or {}, p / p_atm)
    return SuspensionParameters(
        alpha=c.reservoir_stiffness_per_pa_m / c.bag_stiffness_per_pa_m,
        beta1=c.area_slope_m * p_g / k,
        beta2=c.rubber_stiffness_n_per_m / k,
        xi1=c1 / damping,
        xi2=c.rubber_damping_n_s_per_m / damping,
        mass=m,
        stiffness=k,
    )


def _scale(sharing: Mapping[str, str], ratio: float) -> float:
    """The factor on the orifice damping at ``p / p_atm = ratio``; a mode refused by name."""
    for name, mode in sharing.items():
        if mode == "per_case" or not mode_allowed(name, mode):
            raise ParameterError(
                f"sharing.{name}",
                f"{mode!r} gives no value at a load: give shared, or proportional_to_pressure "
                "for orifice_damping_n_s_per_m",
            )
    scaled = sharing.get("orifice_damping_n_s_per_m") == "proportional_to_pressure"
    return ratio if scaled else 1.0


def constants_from_parameters(
    params: SuspensionParameters,
    *,
    gauge_pressure_pa: float,
    ambient_pressure_pa: float = STANDARD_ATMOSPHERE_PA,
) -> AirSpringConstants:
    """The constants of a suspension known at one load: the inverse of :func:`parameters_at_load`.

    Parameters
    ----------
    params : SuspensionParameters
        The model at this load (its ``mass`` and ``stiffness`` included).
    gauge_pressure_pa, ambient_pressure_pa : float
        The load's gauge pressure and the ambient pressure [Pa].
    """
    p_g = _positive("gauge_pressure_pa", gauge_pressure_pa)
    p = p_g + _positive("ambient_pressure_pa", ambient_pressure_pa)
    k, m = params.stiffness, params.mass
    damping = 2.0 * math.sqrt(k * m)
    return AirSpringConstants(
        bag_stiffness_per_pa_m=k / p,
        reservoir_stiffness_per_pa_m=params.alpha * k / p,
        area_slope_m=params.beta1 * k / p_g,
        orifice_damping_n_s_per_m=params.xi1 * damping,
        rubber_stiffness_n_per_m=params.beta2 * k,
        rubber_damping_n_s_per_m=params.xi2 * damping,
    )
