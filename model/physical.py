"""From air-spring data to the model parameters and back, eq. (1)-(4).

Eq. (1) splits the air-spring stiffness ``d(p A_ef)/dz`` into two terms, and
each needs its own pressure:

* the effective-area term ``k1 = p_g dA_ef/dz`` carries the load, so it uses the
  **gauge** pressure ``p_g`` (the load is ``p_g A_ef``);
* the gas-law term ``k = A_ef^2 p n / V`` of eq. (2) comes from ``dp/dz`` of a
  polytropic gas, ``p V^n = const``, so it uses the **absolute** pressure
  ``p = p_g + p_atm``; likewise ``alpha k = A_ef^2 p n / V_aux``, eq. (4).

Give the gauge pressure and the ambient pressure (default 101325 Pa).

Both directions accept any positive finite input but refuse one whose result is
not a finite number (or, where it must be, a positive one): a gauge pressure of
1e300 Pa with a bag volume of 1e-20 m^3 overflows the stiffness, and an
``alpha`` of 1e-300 the reservoir volume. The :class:`~model.ParameterError`
names the input that drives the result out of range, the one furthest (in
decades, in the direction of the failure) from a usual railway value, and its
message lists every input of the formula with its unit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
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


#: Each input of eq. (1)-(4): its words, its unit and a usual railway value (the
#: examples of the HTTP API), against which :func:`_checked` measures how extreme
#: an input is.
_INPUTS: Mapping[str, tuple[str, str, float]] = {
    "effective_area_m2": ("effective area", "m^2", 0.25),
    "gauge_pressure_pa": ("gauge pressure", "Pa", 5e5),
    "ambient_pressure_pa": ("ambient pressure", "Pa", STANDARD_ATMOSPHERE_PA),
    "polytropic_index": ("polytropic index", "", 1.4),
    "bag_volume_m3": ("bag volume", "m^3", 0.1),
    "reservoir_volume_m3": ("reservoir volume", "m^3", 0.2),
    "rubber_stiffness_n_per_m": ("rubber stiffness", "N/m", 4e6),
    "area_slope_m": ("area slope dA_ef/dz", "m", 0.05),
    "stiffness": ("stiffness k", "N/m", 1.2e6),
    "alpha": ("alpha", "", 0.6),
    "beta1": ("beta1", "", 0.1),
    "beta2": ("beta2", "", 4.0),
}

#: The powers of the inputs in ``A_ef^2 p n`` with ``p = p_g + p_atm``, the
#: numerator of the gas-law stiffness, eq. (2) and (4).
_GAS_LAW: Mapping[str, int] = {
    "effective_area_m2": 2,
    "gauge_pressure_pa": 1,
    "ambient_pressure_pa": 1,
    "polytropic_index": 1,
}


def _quantity(value: float, unit: str) -> str:
    return f"{value:g} {unit}" if unit else f"{value:g}"


def _push(power: int, value: float, typical: float) -> float:
    """How many decades ``value**power`` lies above ``typical**power`` [-]."""
    if value == 0:
        return -math.inf if power > 0 else math.inf
    return power * (math.log10(abs(value)) - math.log10(typical))


def _checked(
    result: str,
    unit: str,
    value: float,
    powers: Mapping[str, int],
    inputs: Mapping[str, float],
    *,
    positive: bool,
) -> float:
    """``value`` if it is a finite number, and positive when ``positive``.

    Parameters
    ----------
    result : str
        The result in words, with its formula (``"stiffness k = A_ef^2 p n / V"``).
    unit : str
        Its unit (``"N/m"``; empty for a ratio).
    value : float
        Its computed value [unit].
    powers : mapping of str to int
        The power of each input field in the formula (``-1`` for a divisor);
        the sum ``p_g + p_atm`` counts as a product of both.
    inputs : mapping of str to float
        The value of every input field, in the units of :data:`_INPUTS`.
    positive : bool
        Whether the result must be positive (a stiffness, a volume) or only
        finite (``k1``, ``beta1`` and the area slope may be zero or negative).

    Returns
    -------
    float
        ``value`` [unit].

    Raises
    ------
    ParameterError
        If ``value`` overflowed to infinity, is NaN, or underflowed to zero
        (or below) where it must be positive. The field is the input that
        pushes the result furthest, in decades from its usual value, in the
        direction in which it failed (up for an overflow, down for an underflow).
    """
    if math.isfinite(value) and (value > 0 or not positive):
        return value
    push = {name: _push(power, inputs[name], _INPUTS[name][2]) for name, power in powers.items()}
    if math.isnan(value):
        field = max(push, key=lambda name: abs(push[name]))
        what, gives = "is not a number", "gives NaN"
    elif math.isinf(value):
        field = max(push, key=lambda name: push[name])
        what, gives = "overflows", f"gives a non-finite value ({_quantity(value, unit)})"
    else:
        field = min(push, key=lambda name: push[name])
        what, gives = "underflows", f"gives {_quantity(value, unit)}, not a positive number"

    def described(name: str) -> str:
        label, input_unit, _ = _INPUTS[name]
        return f"{label} {_quantity(inputs[name], input_unit)}"

    others = [described(name) for name in powers if name != field]
    with_others = ""
    if others:
        listed = others[0] if len(others) == 1 else ", ".join(others[:-1]) + " and " + others[-1]
        with_others = f" with {listed}"
    label, input_unit, _ = _INPUTS[field]
    hint = f"is the {label} given in {input_unit}?" if input_unit else f"check {label}"
    raise ParameterError(
        field, f"the {result} {what}: {described(field)}{with_others} {gives}; {hint}"
    )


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


def _from_the_data(
    data: AirSpringData, inputs: dict[str, float]
) -> tuple[float, float, float, float]:
    """``k`` [N/m], ``k_aux`` [N/m], ``alpha`` [-] and ``k1`` [N/m] of eq. (1)-(4), the
    results that come straight from the data, each checked (:func:`_checked`) in turn."""
    p_abs = data.absolute_pressure_pa
    a = data.effective_area_m2
    n = data.polytropic_index
    k = _checked(
        "stiffness k = A_ef^2 p n / V",
        "N/m",
        a * a * p_abs * n / data.bag_volume_m3,
        {**_GAS_LAW, "bag_volume_m3": -1},
        inputs,
        positive=True,
    )
    k_aux = _checked(
        "reservoir stiffness k_aux = A_ef^2 p n / V_aux",
        "N/m",
        a * a * p_abs * n / data.reservoir_volume_m3,
        {**_GAS_LAW, "reservoir_volume_m3": -1},
        inputs,
        positive=True,
    )
    alpha = _checked(
        "volume ratio alpha = V / V_aux",
        "",
        data.bag_volume_m3 / data.reservoir_volume_m3,
        {"bag_volume_m3": 1, "reservoir_volume_m3": -1},
        inputs,
        positive=True,
    )
    k1 = _checked(
        "effective-area stiffness k1 = p_g dA_ef/dz",
        "N/m",
        data.gauge_pressure_pa * data.area_slope_m,
        {"gauge_pressure_pa": 1, "area_slope_m": 1},
        inputs,
        positive=False,
    )
    return k, k_aux, alpha, k1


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

    Raises
    ------
    ParameterError
        If a result is not a finite number, or not positive where it must be
        (every one but ``k1`` and ``beta1``): the inputs are too extreme for
        floating point (a gauge pressure of 1e300 Pa with a bag volume of
        1e-20 m^3). The field is the input that drives it out of range.

    Examples
    --------
    >>> d = AirSpringData(0.25, 5e5, 0.1, 0.2, 4e6)
    >>> round(model_from_air_spring(d).alpha, 3)
    0.5
    """
    inputs = data.as_dict()
    k, k_aux, alpha, k1 = _from_the_data(data, inputs)
    a = data.effective_area_m2
    # k1 / k = p_g dA_ef/dz V / (A_ef^2 (p_g + p_atm) n): p_g cancels but for p_atm.
    beta1 = _checked(
        "ratio beta1 = k1 / k",
        "",
        k1 / k,
        {
            "area_slope_m": 1,
            "bag_volume_m3": 1,
            "effective_area_m2": -2,
            "ambient_pressure_pa": -1,
            "polytropic_index": -1,
        },
        inputs,
        positive=False,
    )
    beta2 = _checked(
        "ratio beta2 = k2 / k",
        "",
        data.rubber_stiffness_n_per_m / k,
        {"rubber_stiffness_n_per_m": 1, "bag_volume_m3": 1, **{m: -p for m, p in _GAS_LAW.items()}},
        inputs,
        positive=True,
    )
    supported_mass = _checked(
        "supported mass p_g A_ef / g",
        "kg",
        data.gauge_pressure_pa * a / STANDARD_GRAVITY,
        {"gauge_pressure_pa": 1, "effective_area_m2": 1},
        inputs,
        positive=True,
    )
    return AirSpringModel(
        stiffness=k,
        alpha=alpha,
        beta1=beta1,
        beta2=beta2,
        k_aux=k_aux,
        k1=k1,
        supported_mass_kg=supported_mass,
    )


def _model_inputs(**values: float) -> dict[str, float]:
    """The inputs of :func:`air_spring_data_from_model`, checked: all positive but ``beta1``."""
    return {
        name: _finite(name, v) if name == "beta1" else _positive(name, v)
        for name, v in values.items()
    }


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
    effective_area_m2, gauge_pressure_pa : float
        ``A_ef`` [m^2] and ``p_g`` [Pa].
    polytropic_index, ambient_pressure_pa : float
        ``n`` [-] (default 1.4) and ``p_atm`` [Pa] (default 101325).

    Returns
    -------
    AirSpringData
        What :func:`model_from_air_spring` maps back to the input.

    Raises
    ------
    ParameterError
        An input not finite, or not positive (but ``beta1``); or a result not
        finite, or not positive where it must be (an ``alpha`` of 1e-300 gives an
        infinite volume), naming the input that drives it out of range.
    """
    inputs = _model_inputs(
        stiffness=stiffness, alpha=alpha, beta1=beta1, beta2=beta2,
        effective_area_m2=effective_area_m2, gauge_pressure_pa=gauge_pressure_pa,
        polytropic_index=polytropic_index, ambient_pressure_pa=ambient_pressure_pa,
    )  # fmt: skip
    k, a, p_g = inputs["stiffness"], inputs["effective_area_m2"], inputs["gauge_pressure_pa"]
    n, p_atm = inputs["polytropic_index"], inputs["ambient_pressure_pa"]
    gas = {**_GAS_LAW, "stiffness": -1}

    def result(what: str, unit: str, value: float, powers: dict[str, int], positive: bool) -> float:
        return _checked(what, unit, value, powers, inputs, positive=positive)

    volume = result(
        "bag volume V = A_ef^2 p n / k", "m^3", a * a * (p_g + p_atm) * n / k, gas, True
    )
    reservoir = result(
        "reservoir volume V_aux = V / alpha", "m^3", volume / inputs["alpha"],
        {**gas, "alpha": -1}, True,
    )  # fmt: skip
    rubber = result(
        "rubber stiffness k2 = beta2 k", "N/m", inputs["beta2"] * k,
        {"beta2": 1, "stiffness": 1}, True,
    )  # fmt: skip
    slope = result(
        "area slope dA_ef/dz = beta1 k / p_g", "m", inputs["beta1"] * k / p_g,
        {"beta1": 1, "stiffness": 1, "gauge_pressure_pa": -1}, False,
    )  # fmt: skip
    return AirSpringData(
        effective_area_m2=a,
        gauge_pressure_pa=p_g,
        bag_volume_m3=volume,
        reservoir_volume_m3=reservoir,
        rubber_stiffness_n_per_m=rubber,
        area_slope_m=slope,
        polytropic_index=n,
        ambient_pressure_pa=p_atm,
    )
