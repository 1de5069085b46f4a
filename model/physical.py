"""From air-spring data to the model parameters and back, eq. (1)-(4).

Eq. (1) splits the air-spring stiffness ``d(p A_ef)/dz`` into two terms, and
each needs its own pressure:

* the effective-area term ``k1 = p_g dA_ef/dz`` carries the load, so it uses the
  **gauge** pressure ``p_g`` (the load is ``p_g A_ef``);
* the gas-law term ``k = A_ef^2 p n / V`` of eq. (2) comes from ``dp/dz`` of a
  polytropic gas, ``p V^n = const``, so it uses the **absolute** pressure
  ``p = p_g + p_atm``; likewise ``alpha k = A_ef^2 p n / V_aux``, eq. (4).

Give the gauge pressure and the ambient pressure (default 101325 Pa).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from model.errors import ParameterError

__all__ = [
    "STANDARD_ATMOSPHERE_PA",
    "STANDARD_GRAVITY",
    "AirSpringData",
    "AirSpringModel",
    "air_spring_data_from_model",
    "model_from_air_spring",
]

#: Standard atmospheric pressure [Pa].
STANDARD_ATMOSPHERE_PA = 101_325.0
#: Standard gravity [m/s^2].
STANDARD_GRAVITY = 9.80665


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(name, f"must be a real number, got {value!r}")
    if not math.isfinite(value) or value <= 0:
        raise ParameterError(name, f"must be positive and finite, got {value!r}")
    return float(value)


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(name, f"must be a real number, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(name, f"must be finite, got {value!r}")
    return float(value)


@dataclass(frozen=True, slots=True)
class AirSpringData:
    """Physical data of an air spring with auxiliary reservoir and rubber spring.

    Parameters
    ----------
    effective_area_m2 : float
        Effective (load-carrying) area ``A_ef`` [m^2].
    gauge_pressure_pa : float
        Internal pressure above ambient ``p_g`` [Pa].
    bag_volume_m3 : float
        Air bag volume ``V`` [m^3].
    reservoir_volume_m3 : float
        Auxiliary reservoir volume ``V_aux`` [m^3].
    rubber_stiffness_n_per_m : float
        Rubber (safety) spring stiffness ``k2`` [N/m].
    area_slope_m : float
        ``dA_ef/dz``, change of effective area per unit compression [m^2/m = m];
        negative for a bellows whose area shrinks under compression. Default 0.
    polytropic_index : float
        Polytropic index ``n`` [-]: 1 isothermal (below ~0.1 Hz), 1.4 adiabatic
        (above ~3 Hz); default 1.4.
    ambient_pressure_pa : float
        Ambient pressure ``p_atm`` [Pa], default 101325.
    """

    effective_area_m2: float
    gauge_pressure_pa: float
    bag_volume_m3: float
    reservoir_volume_m3: float
    rubber_stiffness_n_per_m: float
    area_slope_m: float = 0.0
    polytropic_index: float = 1.4
    ambient_pressure_pa: float = STANDARD_ATMOSPHERE_PA

    def __post_init__(self) -> None:
        for name in (
            "effective_area_m2",
            "gauge_pressure_pa",
            "bag_volume_m3",
            "reservoir_volume_m3",
            "rubber_stiffness_n_per_m",
            "polytropic_index",
            "ambient_pressure_pa",
        ):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        object.__setattr__(self, "area_slope_m", _finite("area_slope_m", self.area_slope_m))

    @property
    def absolute_pressure_pa(self) -> float:
        """``p = p_g + p_atm`` [Pa]."""
        return self.gauge_pressure_pa + self.ambient_pressure_pa

    def as_dict(self) -> dict[str, float]:
        """The fields as a dict of floats."""
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True, slots=True)
class AirSpringModel:
    """Model parameters implied by air-spring data.

    Attributes
    ----------
    stiffness : float
        Gas-law stiffness of the bag ``k = A_ef^2 p n / V``, eq. (2) [N/m].
    alpha : float
        ``V / V_aux``, eq. (3) [-].
    beta1 : float
        ``k1 / k`` with ``k1 = p_g dA_ef/dz`` [-].
    beta2 : float
        ``k2 / k`` [-].
    k_aux : float
        Reservoir stiffness ``alpha k``, eq. (4) [N/m].
    k1 : float
        Effective-area stiffness [N/m].
    supported_mass_kg : float
        Mass carried at this pressure, ``p_g A_ef / g`` [kg].
    """

    stiffness: float
    alpha: float
    beta1: float
    beta2: float
    k_aux: float
    k1: float
    supported_mass_kg: float

    def as_dict(self) -> dict[str, float]:
        """The fields as a dict of floats."""
        return {k: float(v) for k, v in asdict(self).items()}


def model_from_air_spring(data: AirSpringData) -> AirSpringModel:
    """Model stiffness ``k`` and ``alpha, beta1, beta2`` from air-spring data, eq. (1)-(4).

    Parameters
    ----------
    data : AirSpringData
        Areas [m^2], pressures [Pa], volumes [m^3], stiffness [N/m].

    Returns
    -------
    AirSpringModel
        ``k`` [N/m] and the dimensionless ratios.

    Examples
    --------
    >>> d = AirSpringData(0.25, 5e5, 0.1, 0.2, 4e6)
    >>> round(model_from_air_spring(d).alpha, 3)
    0.5
    """
    p_abs = data.absolute_pressure_pa
    a = data.effective_area_m2
    k = a * a * p_abs * data.polytropic_index / data.bag_volume_m3
    k_aux = a * a * p_abs * data.polytropic_index / data.reservoir_volume_m3
    k1 = data.gauge_pressure_pa * data.area_slope_m
    return AirSpringModel(
        stiffness=k,
        alpha=data.bag_volume_m3 / data.reservoir_volume_m3,
        beta1=k1 / k,
        beta2=data.rubber_stiffness_n_per_m / k,
        k_aux=k_aux,
        k1=k1,
        supported_mass_kg=data.gauge_pressure_pa * a / STANDARD_GRAVITY,
    )


def air_spring_data_from_model(
    *,
    stiffness: float,
    alpha: float,
    beta1: float,
    beta2: float,
    effective_area_m2: float,
    gauge_pressure_pa: float,
    polytropic_index: float = 1.4,
    ambient_pressure_pa: float = STANDARD_ATMOSPHERE_PA,
) -> AirSpringData:
    """Volumes, area slope and rubber stiffness implied by model parameters.

    The inverse of :func:`model_from_air_spring` for a given effective area and
    pressure: ``V = A_ef^2 p n / k``, ``V_aux = V / alpha`` (the reservoir
    volume implied by an ``alpha``), ``dA_ef/dz = beta1 k / p_g``, ``k2 = beta2 k``.

    Parameters
    ----------
    stiffness : float
        ``k`` [N/m].
    alpha, beta1, beta2 : float
        Dimensionless ratios [-].
    effective_area_m2 : float
        ``A_ef`` [m^2].
    gauge_pressure_pa : float
        ``p_g`` [Pa].
    polytropic_index : float
        ``n`` [-], default 1.4.
    ambient_pressure_pa : float
        ``p_atm`` [Pa], default 101325.

    Returns
    -------
    AirSpringData
        The air-spring data that :func:`model_from_air_spring` maps back to the input.
    """
    k = _positive("stiffness", stiffness)
    alpha = _positive("alpha", alpha)
    beta2 = _positive("beta2", beta2)
    beta1 = _finite("beta1", beta1)
    a = _positive("effective_area_m2", effective_area_m2)
    p_g = _positive("gauge_pressure_pa", gauge_pressure_pa)
    n = _positive("polytropic_index", polytropic_index)
    p_atm = _positive("ambient_pressure_pa", ambient_pressure_pa)
    volume = a * a * (p_g + p_atm) * n / k
    return AirSpringData(
        effective_area_m2=a,
        gauge_pressure_pa=p_g,
        bag_volume_m3=volume,
        reservoir_volume_m3=volume / alpha,
        rubber_stiffness_n_per_m=beta2 * k,
        area_slope_m=beta1 * k / p_g,
        polytropic_index=n,
        ambient_pressure_pa=p_atm,
    )
