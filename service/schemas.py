"""Request and response bodies of the HTTP API (pydantic models).

Field names are part of the API contract. Omitted suspension values take the
paper's nominal set (``model.SuspensionParameters()``); the model, not these
schemas, decides which values are physical, and its
:class:`~model.ParameterError` names the field. An identification never assumes
a mass or a stiffness: both are required.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
import numpy.typing as npt
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from fitting import DEFAULT_AVERAGES
from model import (
    DIMENSIONLESS_NAMES,
    STANDARD_ATMOSPHERE_PA,
    AirSpringConstants,
    ParameterError,
    SuspensionParameters,
    parameters_at_load,
)
from service.constant_schemas import (
    AtLoadSharing,
    ConstantName,
    ConstantsIn,
    ConstantsUncertaintyIn,
)
from service.diagnosis_schemas import DiagnosisOut
from service.option_schemas import FitOptionsIn, FitSetup, OptionsUsed
from service.schema_types import Finite, Frequency, Positive, StrictModel

__all__ = [
    "MAX_SWEEP_VALUES",
    "AirSpringDataResponse",
    "AirSpringModelResponse",
    "AirSpringRequest",
    "AirSpringResponse",
    "AirSpringToDataRequest",
    "AirSpringToModelRequest",
    "AlternativeOut",
    "AlternativeStatistics",
    "CorrelationOut",
    "DerivedOut",
    "DimensionalOut",
    "DynamicStiffnessResponse",
    "Equation",
    "EstimateOut",
    "EstimatedName",
    "FieldProblem",
    "FitDerivedOut",
    "FitOptionsIn",
    "FitSetup",
    "FitStatistics",
    "FittedName",
    "FrequencyGrid",
    "Health",
    "IdentifyRequest",
    "IdentifyResponse",
    "MeasurementIn",
    "ModelInfo",
    "OptionsUsed",
    "ParameterInfo",
    "Parameters",
    "PredictRequest",
    "PredictResponse",
    "Problem",
    "Provenance",
    "Readiness",
    "ResidualsOut",
    "SuspensionAtLoadIn",
    "SuspensionIn",
    "SweepCurve",
    "SweepRequest",
    "SweepResponse",
    "SweptName",
    "TransmissibilityResponse",
]

FloatArray = npt.NDArray[np.float64]

_NOMINAL = SuspensionParameters()

#: Most values one sweep may take.
MAX_SWEEP_VALUES = 200

SweptName = Literal["alpha", "beta1", "beta2", "xi1", "xi2"]
#: Parameters that can be fixed: the five dimensionless ones.
FittedName = Literal["alpha", "beta1", "beta2", "xi1", "xi2"]


# --- errors ----------------------------------------------------------------------------


class FieldProblem(BaseModel):
    """One invalid field of a request."""

    field: str | None = Field(description="Dotted path in the request body, e.g. `grid.points`.")
    message: str


class Problem(BaseModel):
    """An error, as RFC 9457 problem details (`application/problem+json`).

    `type` is `about:blank` for plain HTTP errors (then `title` is the status
    phrase) or one of `/problems/invalid-request`, `/problems/invalid-parameter`,
    `/problems/invalid-measurement`, `/problems/not-identifiable`,
    `/problems/identification-failed`, `/problems/invalid-input`, `/problems/busy`.
    """

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "type": "/problems/invalid-parameter",
                    "title": "Invalid parameter",
                    "status": 422,
                    "detail": "parameters.alpha: must be positive, got -1.0",
                    "field": "parameters.alpha",
                }
            ]
        },
    )

    type: str = Field(default="about:blank", description="Problem type (URI reference).")
    title: str = Field(description="Short summary of the problem type.")
    status: int = Field(description="HTTP status code.")
    detail: str = Field(description="What went wrong here, in words a person can act on.")
    field: str | None = Field(default=None, description="Offending field of the request body.")
    errors: list[FieldProblem] | None = Field(
        default=None, description="Every invalid field (validation errors)."
    )
    row: int | None = Field(default=None, description="1-based line of a CSV problem.")
    column: str | None = Field(default=None, description="Column of a CSV problem.")
    file: str | None = Field(
        default=None, description="The uploaded file of a CSV problem, where several are sent."
    )
    accepted: list[str] | None = Field(default=None, description="Media types offered (406).")
    index: int | None = Field(
        default=None, description="0-based index in a list of the request body, when known."
    )
    max_bytes: int | None = Field(default=None, description="Largest body accepted (413).")
    request_id: str | None = Field(default=None, description="Request ID of a server error.")
    resource: str | None = Field(
        default=None, description="The kind of stored resource not found (404)."
    )
    id: str | None = Field(default=None, description="The id of the stored resource not found.")
    idempotency_key: str | None = Field(
        default=None, description="The Idempotency-Key used before with another request."
    )
    limit: int | None = Field(default=None, description="The limit reached (429).")


# --- suspension ------------------------------------------------------------------------


class Parameters(StrictModel):
    """The five dimensionless parameters of the suspension (Fig. 2)."""

    alpha: Finite = Field(
        default=_NOMINAL.alpha,
        description="Volume ratio V/V_aux of air bag over reservoir, eq. (3) [-]; positive.",
    )
    beta1: Finite = Field(
        default=_NOMINAL.beta1,
        description="Effective-area stiffness over air-spring stiffness, k1/k [-]; may be "
        "negative while beta1 + alpha/(1+alpha) and 1 + beta1 stay positive.",
    )
    beta2: Finite = Field(
        default=_NOMINAL.beta2,
        description="Rubber spring stiffness over air-spring stiffness, k2/k [-]; positive.",
    )
    xi1: Finite = Field(
        default=_NOMINAL.xi1,
        description="Orifice damping ratio c1/(2 sqrt(k m)) [-]; positive.",
    )
    xi2: Finite = Field(
        default=_NOMINAL.xi2,
        description="Rubber spring damping ratio c2/(2 sqrt(k m)) [-]; positive.",
    )


class SuspensionIn(StrictModel):
    """A suspension: the dimensionless parameters, the body mass and the air-spring stiffness."""

    parameters: Parameters = Field(default_factory=Parameters)
    mass: Finite = Field(
        default=_NOMINAL.mass, description="Quarter-car body mass m [kg]; positive."
    )
    stiffness: Finite = Field(
        default=_NOMINAL.stiffness,
        description="Air-spring stiffness k = A_ef^2 p n / V, eq. (2) [N/m]; positive.",
    )

    def to_model(self, prefix: tuple[str, ...] = ()) -> SuspensionParameters:
        """The model's parameter set; a :class:`ParameterError` names the body field.

        Parameters
        ----------
        prefix : tuple of str
            Where this object sits in the request body (``("base",)`` in a sweep).
        """
        try:
            return SuspensionParameters(
                **self.parameters.model_dump(), mass=self.mass, stiffness=self.stiffness
            )
        except ParameterError as exc:
            inner = ("parameters",) if exc.field in DIMENSIONLESS_NAMES else ()
            field = ".".join((*prefix, *inner, exc.field))
            raise ParameterError(field, exc.reason) from exc

    @classmethod
    def from_model(cls, params: SuspensionParameters) -> SuspensionIn:
        """The body form of a model parameter set."""
        return cls(
            parameters=Parameters(**params.dimensionless()),
            mass=params.mass,
            stiffness=params.stiffness,
        )


class SuspensionAtLoadIn(SuspensionIn):
    """A suspension given either by its parameters (and k) or by the air spring's
    constants at a load (mass and gauge pressure): exactly one of the two."""

    constants: ConstantsIn | None = Field(
        default=None,
        description="The air spring's six constants (a load-case fit's), instead of "
        "parameters and stiffness; with gauge_pressure_pa and mass.",
    )
    gauge_pressure_pa: Positive | None = Field(
        default=None, description="Gauge pressure p_g of the bag at this load [Pa]; with constants."
    )
    ambient_pressure_pa: Positive = Field(
        default=STANDARD_ATMOSPHERE_PA, description="p_atm [Pa]; with constants."
    )
    constants_uncertainty: ConstantsUncertaintyIn | None = Field(
        default=None,
        description="The constants' stderr and correlation (a load-case fit's): the answer "
        "then carries the 95 % band of the curve.",
    )
    sharing: dict[ConstantName, AtLoadSharing] = Field(
        default_factory=dict,
        description="As in the load-case fit: proportional_to_pressure scales "
        "orifice_damping_n_s_per_m by p / p_atm; with constants.",
    )

    def to_model(self, prefix: tuple[str, ...] = ()) -> SuspensionParameters:
        """The model's parameter set, from the parameters or from the constants at the load.

        Raises
        ------
        ParameterError
            Both ways given, or constants without a gauge pressure (the field is named).
        """
        if self.constants is None:
            for name in ("gauge_pressure_pa", "constants_uncertainty", "sharing"):
                if getattr(self, name):
                    raise ParameterError(name, "is given with constants only; give constants too")
            return super().to_model(prefix)
        given = sorted(self.model_fields_set & {"parameters", "stiffness"})
        if given:
            raise ParameterError(
                "constants",
                f"give parameters (and stiffness) or constants (and gauge_pressure_pa), not "
                f"both: {' and '.join(given)} given too",
            )
        if self.gauge_pressure_pa is None:
            raise ParameterError("gauge_pressure_pa", "is required with constants [Pa]")
        try:
            return parameters_at_load(
                AirSpringConstants(**self.constants.model_dump()),
                mass=self.mass,
                gauge_pressure_pa=self.gauge_pressure_pa,
                ambient_pressure_pa=self.ambient_pressure_pa,
                sharing=self.sharing,
            )
        except ParameterError as exc:
            field = (
                exc.field
                if exc.field == "mass" or exc.field.startswith("sharing.")
                else ("constants")
            )
            raise ParameterError(field, f"at this load: {exc}") from exc


# --- frequencies -----------------------------------------------------------------------


class FrequencyGrid(StrictModel):
    """Frequencies spaced evenly on a log or linear scale, both ends included."""

    start_hz: Frequency = Field(default=0.1, description="First frequency [Hz].")
    stop_hz: Frequency = Field(
        default=10.0,
        validate_default=True,  # a start_hz above the default stop_hz is refused too
        description="Last frequency [Hz], above start_hz.",
    )
    points: int = Field(default=200, ge=2, description="Number of frequencies.")
    spacing: Literal["log", "linear"] = Field(
        default="log", validate_default=True, description="Spacing of the grid."
    )

    @field_validator("stop_hz")
    @classmethod
    def _above_start(cls, value: float, info: ValidationInfo) -> float:
        start = info.data.get("start_hz")
        if start is not None and value <= start:
            raise ValueError(f"must be above start_hz ({start})")
        return value

    @field_validator("spacing")
    @classmethod
    def _log_needs_positive_start(cls, value: str, info: ValidationInfo) -> str:
        if value == "log" and info.data.get("start_hz") == 0:
            raise ValueError("log spacing needs start_hz > 0")
        return value

    def frequencies(self) -> FloatArray:
        """The grid [Hz]."""
        make = np.geomspace if self.spacing == "log" else np.linspace
        return np.asarray(make(self.start_hz, self.stop_hz, self.points), dtype=np.float64)


class _Frequencies(StrictModel):
    frequency_hz: list[Frequency] | None = Field(
        default=None,
        min_length=1,
        description="Frequencies [Hz], >= 0; instead of grid. Default: the default grid.",
    )
    grid: FrequencyGrid | None = Field(
        default=None,
        description="A frequency grid, instead of frequency_hz (default 0.1-10 Hz, "
        "200 log-spaced points).",
    )

    @field_validator("grid")
    @classmethod
    def _not_both(cls, value: FrequencyGrid | None, info: ValidationInfo) -> FrequencyGrid | None:
        if value is not None and info.data.get("frequency_hz") is not None:
            raise ValueError("give frequency_hz or grid, not both")
        return value

    def frequencies(self) -> FloatArray:
        """The requested frequencies [Hz]."""
        if self.frequency_hz is not None:
            return np.asarray(self.frequency_hz, dtype=np.float64)
        return (self.grid or FrequencyGrid()).frequencies()

    def frequency_count(self) -> tuple[int, tuple[str, ...]]:
        """How many frequencies were asked for, and the body field that says so."""
        if self.frequency_hz is not None:
            return len(self.frequency_hz), ("frequency_hz",)
        return (self.grid or FrequencyGrid()).points, ("grid", "points")


# --- predict ---------------------------------------------------------------------------


class ParameterCorrelationIn(StrictModel):
    """A correlation matrix of the estimated parameters and the order of its rows."""

    names: list[FittedName] = Field(
        min_length=1, max_length=5, description="The parameters estimated (fixed ones are not)."
    )
    matrix: list[list[Finite]] = Field(min_length=1, max_length=5)


class ParametersUncertaintyIn(StrictModel):
    """The parameters' uncertainty as an identification reports it (the ``stderr`` of
    each estimate and the ``correlation`` block). With it, the answer carries the 95 %
    band of the curve (mass and stiffness taken as exact)."""

    stderr: dict[FittedName, Annotated[float, Field(ge=0, allow_inf_nan=False)]] = Field(
        description="Standard error of each estimated parameter [-]."
    )
    correlation: ParameterCorrelationIn


class PredictRequest(_Frequencies, SuspensionAtLoadIn):
    """A suspension and the frequencies at which to evaluate it."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "parameters": {
                        "alpha": 0.6,
                        "beta1": 0.1,
                        "beta2": 4.0,
                        "xi1": 0.2,
                        "xi2": 0.3,
                    },
                    "mass": 9600.0,
                    "stiffness": 1.2e6,
                    "grid": {"start_hz": 0.1, "stop_hz": 10.0, "points": 200, "spacing": "log"},
                },
                {"parameters": {"alpha": 1.0}, "frequency_hz": [0.5, 1.0, 1.2, 2.0, 5.0]},
                {
                    "quantity": "dynamic_stiffness",
                    "grid": {"start_hz": 0.0, "stop_hz": 5.0, "points": 51, "spacing": "linear"},
                },
            ]
        },
    )

    quantity: Literal["transmissibility", "dynamic_stiffness"] = Field(
        default="transmissibility",
        description="transmissibility H_z = z/z0 (body over bogie) or the complex dynamic "
        "stiffness k K(j lambda) [N/m].",
    )
    parameters_uncertainty: ParametersUncertaintyIn | None = Field(
        default=None,
        description="The parameters' stderr and correlation (an identification's): the answer "
        "then carries the 95 % band of the curve; with parameters, not constants.",
    )


class DerivedOut(BaseModel):
    """Figures read off the transmissibility (``model.derived_figures``)."""

    equivalent_stiffness: float = Field(description="Static stiffness k_e, eq. (11) [N/m].")
    natural_frequency_hz: float = Field(description="sqrt(k_e/m)/(2 pi) [Hz].")
    resonance_frequency_hz: float = Field(description="Frequency of the peak of |H_z| [Hz].")
    peak_transmissibility: float = Field(description="max |H_z| [-].")
    isolation_frequency_hz: float = Field(
        description="Frequency above resonance where |H_z| falls through 1 [Hz]."
    )


class _Prediction(SuspensionIn):
    model_config = ConfigDict(extra="ignore")

    derived: DerivedOut
    frequency_hz: list[float] = Field(description="Frequencies [Hz].")


class TransmissibilityResponse(_Prediction):
    """The transmissibility H_z = z/z0 (exp(j omega t) convention: a lag is negative)."""

    quantity: Literal["transmissibility"] = "transmissibility"
    magnitude: list[float] = Field(description="|H_z| [-].")
    magnitude_db: list[float] = Field(description="20 log10 |H_z| [dB].")
    phase_deg: list[float] = Field(description="Phase of H_z, unwrapped [deg].")
    magnitude_db_low: list[float] | None = Field(
        default=None, description="95 % band of magnitude_db, low end [dB] (with uncertainty)."
    )
    magnitude_db_high: list[float] | None = Field(default=None, description="Its high end [dB].")
    phase_deg_low: list[float] | None = Field(
        default=None, description="95 % band of phase_deg, low end [deg] (with uncertainty)."
    )
    phase_deg_high: list[float] | None = Field(default=None, description="Its high end [deg].")


class DynamicStiffnessResponse(_Prediction):
    """The complex dynamic stiffness F/(z0 - z) between bogie and body."""

    quantity: Literal["dynamic_stiffness"] = "dynamic_stiffness"
    dynamic_stiffness_n_per_m: list[float] = Field(description="Modulus |k K| [N/m].")
    loss_angle_deg: list[float] = Field(
        description="Argument of the stiffness [deg]; positive: force leads displacement."
    )
    real: list[float] = Field(description="Real part (storage stiffness) [N/m].")
    imag: list[float] = Field(description="Imaginary part (loss stiffness) [N/m].")
    dynamic_stiffness_n_per_m_low: list[float] | None = Field(
        default=None, description="95 % band of the modulus, low end [N/m] (with uncertainty)."
    )
    dynamic_stiffness_n_per_m_high: list[float] | None = Field(
        default=None, description="Its high end [N/m]."
    )
    loss_angle_deg_low: list[float] | None = Field(
        default=None, description="95 % band of loss_angle_deg, low end [deg]."
    )
    loss_angle_deg_high: list[float] | None = Field(default=None, description="Its high end.")


PredictResponse = Annotated[
    TransmissibilityResponse | DynamicStiffnessResponse, Field(discriminator="quantity")
]


# --- sweep -----------------------------------------------------------------------------


class SweepRequest(_Frequencies):
    """One parameter over several values, the others at ``base`` (the paper's Figs. 3-8)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"parameter": "alpha", "values": [0.3, 0.6, 1.0], "plot": "transmissibility"},
                {"parameter": "beta1", "start": 0.0, "stop": 0.5, "steps": 51, "plot": "stiffness"},
                {
                    "parameter": "beta2",
                    "values": [2.0, 8.0],
                    "base": {"parameters": {"xi1": 0.25}, "mass": 9600.0, "stiffness": 1.2e6},
                    "grid": {"start_hz": 0.05, "stop_hz": 5.0, "points": 300, "spacing": "linear"},
                },
            ]
        },
    )

    parameter: SweptName = Field(description="The parameter to vary.")
    values: list[Finite] | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_SWEEP_VALUES,
        description=f"Its values [-] (at most {MAX_SWEEP_VALUES}); or start, stop and steps.",
    )
    start: Finite | None = Field(default=None, description="First value, with stop and steps.")
    stop: Finite | None = Field(default=None, description="Last value, with start and steps.")
    steps: int | None = Field(
        default=None,
        ge=2,
        le=MAX_SWEEP_VALUES,
        description="Number of evenly spaced values from start to stop (default 5).",
    )
    base: SuspensionIn = Field(
        default_factory=SuspensionIn, description="The other values (default: nominal set)."
    )
    plot: Literal["stiffness", "transmissibility"] = Field(
        default="transmissibility",
        description="View for CSV and images: k_e/k against the value (Figs. 3-5) or the "
        "|H_z| curves (Figs. 6-8).",
    )

    @model_validator(mode="after")
    def _values_or_range(self) -> SweepRequest:
        ranged = (self.start, self.stop, self.steps)
        if self.values is not None and any(v is not None for v in ranged):
            raise ValueError("give values, or start, stop and steps, not both")
        if self.values is None and (self.start is None or self.stop is None):
            raise ValueError("give values, or start and stop (and steps)")
        return self

    def swept_values(self) -> FloatArray:
        """The values of the swept parameter [-]."""
        if self.values is not None:
            return np.asarray(self.values, dtype=np.float64)
        assert self.start is not None and self.stop is not None
        return np.linspace(self.start, self.stop, self.steps or 5)

    def value_count(self) -> int:
        """How many values were asked for."""
        return len(self.values) if self.values is not None else (self.steps or 5)


class SweepCurve(BaseModel):
    """The |H_z| curve at one value of the swept parameter."""

    value: float = Field(description="Value of the swept parameter [-].")
    magnitude: list[float] = Field(description="|H_z| at frequency_hz [-].")
    resonance_frequency_hz: float = Field(description="Frequency of the peak [Hz].")
    peak_transmissibility: float = Field(description="max |H_z| [-].")


class SweepResponse(BaseModel):
    """k_e/k and the |H_z| curves as one parameter varies."""

    parameter: SweptName
    values: list[float] = Field(description="Values of the swept parameter [-].")
    stiffness_ratio: list[float] = Field(description="k_e/k at each value, eq. (11) [-].")
    natural_frequency_hz: list[float] = Field(description="sqrt(k_e/m)/(2 pi) at each value [Hz].")
    frequency_hz: list[float] = Field(description="Frequencies of the curves [Hz].")
    curves: list[SweepCurve]
    base: SuspensionIn = Field(description="The values of the other parameters.")


# --- air spring ------------------------------------------------------------------------

_GAUGE = (
    "Gauge pressure p_g in the bag (above ambient) [Pa]; positive. The effective-area term "
    "k1 = p_g dA_ef/dz uses the gauge pressure; the gas-law term k = A_ef^2 p n / V, "
    "eq. (2), uses the absolute pressure p = p_g + p_atm."
)
_AMBIENT = (
    "Ambient pressure p_atm [Pa]; positive. Added to p_g for the gas-law (absolute) pressure."
)
_INDEX = (
    "Polytropic index n [-]; positive: 1 isothermal (below ~0.1 Hz) to 1.4 adiabatic (above ~3 Hz)."
)


class AirSpringToModelRequest(StrictModel):
    """Air-spring data to map to the model parameters, eq. (1)-(4)."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "direction": "to_model",
                    "effective_area_m2": 0.25,
                    "gauge_pressure_pa": 5e5,
                    "bag_volume_m3": 0.1,
                    "reservoir_volume_m3": 0.2,
                    "rubber_stiffness_n_per_m": 4e6,
                    "area_slope_m": 0.05,
                }
            ]
        },
    )

    direction: Literal["to_model"]
    effective_area_m2: Finite = Field(
        description="Effective (load-carrying) area A_ef [m^2]; positive."
    )
    gauge_pressure_pa: Finite = Field(description=_GAUGE)
    ambient_pressure_pa: Finite = Field(default=STANDARD_ATMOSPHERE_PA, description=_AMBIENT)
    polytropic_index: Finite = Field(default=1.4, description=_INDEX)
    bag_volume_m3: Finite = Field(description="Air bag volume V [m^3]; positive.")
    reservoir_volume_m3: Finite = Field(
        description="Auxiliary reservoir volume V_aux [m^3]; positive."
    )
    area_slope_m: Finite = Field(
        default=0.0,
        description="dA_ef/dz, change of effective area per compression [m]; may be negative.",
    )
    rubber_stiffness_n_per_m: Finite = Field(
        description="Rubber spring stiffness k2 [N/m]; positive."
    )


class AirSpringToDataRequest(StrictModel):
    """Model parameters to map back to air-spring volumes, area slope and rubber stiffness."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "direction": "to_air_spring",
                    "stiffness": 1.2e6,
                    "alpha": 0.6,
                    "beta1": 0.1,
                    "beta2": 4.0,
                    "effective_area_m2": 0.25,
                    "gauge_pressure_pa": 5e5,
                }
            ]
        },
    )

    direction: Literal["to_air_spring"]
    stiffness: Finite = Field(description="Air-spring stiffness k [N/m]; positive.")
    alpha: Finite = Field(description="V/V_aux [-]; positive.")
    beta1: Finite = Field(description="k1/k [-]; may be zero or negative.")
    beta2: Finite = Field(description="k2/k [-]; positive.")
    effective_area_m2: Finite = Field(description="Effective area A_ef [m^2]; positive.")
    gauge_pressure_pa: Finite = Field(description=_GAUGE)
    polytropic_index: Finite = Field(default=1.4, description=_INDEX)
    ambient_pressure_pa: Finite = Field(default=STANDARD_ATMOSPHERE_PA, description=_AMBIENT)


AirSpringRequest = Annotated[
    AirSpringToModelRequest | AirSpringToDataRequest, Field(discriminator="direction")
]


class AirSpringModelResponse(BaseModel):
    """Model parameters implied by air-spring data (``model.model_from_air_spring``).

    Every value is a finite number, and positive but for ``beta1`` and ``k1``: inputs
    whose results are not are refused with 422 (a NaN or infinity never reaches the JSON).
    """

    direction: Literal["to_model"] = "to_model"
    stiffness: Positive = Field(description="k = A_ef^2 p n / V with absolute p, eq. (2) [N/m].")
    alpha: Positive = Field(description="V/V_aux, eq. (3) [-].")
    beta1: Finite = Field(description="k1/k with k1 = p_g dA_ef/dz (gauge p_g) [-].")
    beta2: Positive = Field(description="k2/k [-].")
    k_aux: Positive = Field(description="Reservoir stiffness alpha k, eq. (4) [N/m].")
    k1: Finite = Field(description="Effective-area stiffness p_g dA_ef/dz [N/m].")
    supported_mass_kg: Positive = Field(description="Mass carried, p_g A_ef / g [kg].")


class AirSpringDataResponse(BaseModel):
    """Air-spring data implied by model parameters (``model.air_spring_data_from_model``).

    Every value is a finite number, and positive but for ``area_slope_m``: inputs whose
    results are not are refused with 422 (a NaN or infinity never reaches the JSON).
    """

    direction: Literal["to_air_spring"] = "to_air_spring"
    effective_area_m2: Positive = Field(description="A_ef [m^2] (as given).")
    gauge_pressure_pa: Positive = Field(description="p_g [Pa] (as given).")
    bag_volume_m3: Positive = Field(description="V = A_ef^2 p n / k, absolute p [m^3].")
    reservoir_volume_m3: Positive = Field(description="V_aux = V / alpha [m^3].")
    rubber_stiffness_n_per_m: Positive = Field(description="k2 = beta2 k [N/m].")
    area_slope_m: Finite = Field(description="dA_ef/dz = beta1 k / p_g, gauge p_g [m].")
    polytropic_index: Positive = Field(description="n [-] (as given).")
    ambient_pressure_pa: Positive = Field(description="p_atm [Pa] (as given).")


AirSpringResponse = Annotated[
    AirSpringModelResponse | AirSpringDataResponse, Field(discriminator="direction")
]


# --- identify --------------------------------------------------------------------------

#: Parameters that can be bounded or given a prior: the five, and k when it is estimated.
EstimatedName = Literal["alpha", "beta1", "beta2", "xi1", "xi2", "stiffness"]


Values = Annotated[list[Finite], Field(description="One value per frequency.")]
OneOrMany = Finite | list[Finite]


class MeasurementIn(StrictModel):
    """A measured transmissibility H_z (car body over bogie), as arrays of equal length.

    Give the frequencies and exactly one of `magnitude`, `magnitude_db`, or
    `real` with `imag`; a phase (`phase_deg` or `phase_rad`) is optional and
    narrows every interval. Weights: `sigma` (standard deviation of ln|H|), or
    `coherence` with `averages`; without them all points weigh the same and the
    noise is estimated from the residuals.

    Or a dynamic stiffness K = F / (z0 - z) of the suspension alone
    (`quantity: dynamic_stiffness`, implied by its fields): `dynamic_stiffness_n_per_m`
    or `storage_stiffness_n_per_m` with `loss_angle_deg`, or `real` with `imag` [N/m];
    it is fitted through H = K / (K - m omega^2), and `sigma` is then of ln|K|.
    """

    frequency_hz: Values = Field(description="Frequencies [Hz], positive and distinct.")
    magnitude: Values | None = Field(default=None, description="|H_z| [-], positive.")
    magnitude_db: Values | None = Field(default=None, description="20 log10 |H_z| [dB].")
    real: Values | None = Field(default=None, description="Re H_z [-], with imag.")
    imag: Values | None = Field(default=None, description="Im H_z [-], with real.")
    phase_deg: Values | None = Field(
        default=None, description="Phase of H_z [deg], exp(j omega t): a lag is negative."
    )
    phase_rad: Values | None = Field(default=None, description="Phase of H_z [rad].")
    coherence: Values | None = Field(default=None, description="Coherence gamma^2 in (0, 1] [-].")
    averages: OneOrMany | None = Field(
        default=None, description=f"Averages behind the coherence [-] (default {DEFAULT_AVERAGES})."
    )
    sigma: OneOrMany | None = Field(
        default=None, description="Standard deviation of ln|H| [-] (0.01 is 1 %), one or per point."
    )
    sigma_phase: OneOrMany | None = Field(
        default=None, description="Standard deviation of the phase [rad] (default: sigma)."
    )
    quantity: Literal["transmissibility", "dynamic_stiffness"] | None = Field(
        default=None,
        description="What the arrays hold: H_z (the default), or the dynamic stiffness K [N/m].",
    )
    dynamic_stiffness_n_per_m: Values | None = Field(
        default=None, description="|K| [N/m], positive, with loss_angle_deg."
    )
    storage_stiffness_n_per_m: Values | None = Field(
        default=None, description="Re K [N/m], positive, with loss_angle_deg."
    )
    loss_angle_deg: Values | None = Field(
        default=None, description="Loss angle of K [deg], within +-90 (the force leads)."
    )


EXAMPLE_MEASUREMENT: dict[str, Any] = {
    "frequency_hz": [0.2, 0.2479, 0.3072, 0.3807, 0.4719, 0.5848, 0.7248, 0.8983,
                     1.1133, 1.3797, 1.71, 2.1193, 2.6265, 3.2552, 4.0344, 5.0],
    "magnitude": [1.0306, 1.0477, 1.0751, 1.1197, 1.1956, 1.3323, 1.6087, 2.3099,
                  4.8204, 2.4411, 0.9628, 0.5057, 0.3015, 0.1923, 0.1276, 0.0866],
    "phase_deg": [-0.06, -0.12, -0.23, -0.45, -0.91, -1.91, -4.32, -11.58,
                  -50.05, -135.74, -151.1, -154.4, -154.99, -154.83, -154.65, -154.78],
}  # fmt: skip


class IdentifyRequest(FitSetup):
    """A measured transmissibility, the body mass and air-spring stiffness, and how to fit."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "measurement": EXAMPLE_MEASUREMENT,
                    "mass": 9600.0,
                    "stiffness": 1.2e6,
                    "options": {"intervals": "wald", "max_starts": 64},
                },
                {
                    "measurement": EXAMPLE_MEASUREMENT,
                    "mass": 9600.0,
                    "stiffness": 1.2e6,
                    "fixed": {"beta2": 4.0},
                    "bounds": {"alpha": [0.1, 2.0]},
                    "options": {"priors": {"xi2": [0.3, 0.1]}, "band_hz": [0.2, None]},
                },
            ]
        },
    )

    measurement: MeasurementIn
    mass: Positive = Field(description="Quarter-car body mass m [kg]; required, never assumed.")
    stiffness: Positive = Field(
        description="Air-spring stiffness k [N/m] (A_ef^2 p n / V, eq. (2)); required: the data "
        "cannot tell it apart from the five (docs/fitting.md)."
    )


class EstimateOut(BaseModel):
    """One parameter of one solution."""

    value: float = Field(description="The estimate [-] (stiffness in N/m).")
    stderr: float | None = Field(
        description="Standard error from the Fisher information (delta method from log space); "
        "null when fixed or not determined."
    )
    ci95: tuple[float | None, float | None] = Field(
        description="95 % interval (profile likelihood by default); an end the data do not "
        "bound inside the bounds is null."
    )
    fixed: bool = Field(description="Held at its value.")
    identifiable: bool = Field(
        description="Whether the data determine it (closed interval, full-rank information, "
        "not almost perfectly correlated, not at merged twins)."
    )
    ci95_within_bounds: tuple[float | None, float | None] = Field(
        default=(None, None),
        description="The profile interval with the other parameters' bounds taken as known: "
        "equal to ci95 except where another parameter's bound, not the data, sets an end "
        "(ci95 leaves that end null and a warning names the bound).",
    )


Estimates = Annotated[
    dict[EstimatedName, EstimateOut],
    Field(description="alpha, beta1, beta2, xi1, xi2, and stiffness when estimated."),
]


class AlternativeStatistics(BaseModel):
    """How an alternative compares with the best."""

    chi2: float | None = Field(description="Its (weighted) sum of squares.")
    delta_chi2: float | None = Field(description="Above the lowest of all solutions.")


class AlternativeOut(BaseModel):
    """Another parameter set that the data cannot tell apart from the reported one."""

    parameters: Estimates
    statistics: AlternativeStatistics
    reason: str = Field(description="Why it is reported: the twin, or another local minimum.")
    warnings: list[str] = Field(
        default_factory=list,
        description="What the data cannot tell about this solution's own parameters (open or "
        "bound-set interval ends, parameters on a bound, the band's limits), in plain words; "
        "the top-level warnings are about the whole result and the reported solution.",
    )
    plausibility: int = Field(
        description="Points of physical plausibility 0-2 (beta2 > 1, alpha < 1), the first key "
        "of the ranking."
    )


class FitStatistics(BaseModel):
    """Goodness of fit of the reported solution."""

    n_points: int = Field(description="Frequencies fitted.")
    n_residuals: int = Field(description="Residual rows (magnitude, and phase when measured).")
    n_free: int = Field(description="Free parameters.")
    rmse_db: float | None = Field(description="RMS magnitude residual [dB].")
    r_squared: float | None = Field(description="R^2 of the magnitude in dB [-].")
    chi2: float | None = Field(description="Sum of squares (weighted when the noise is known).")
    chi2_reduced: float | None = Field(description="chi2 over its degrees of freedom.")
    aic: float | None = Field(description="Akaike information criterion.")
    bic: float | None = Field(description="Bayesian information criterion.")
    noise_sd: float | None = Field(description="Noise level of ln|H| used [-].")
    phase_noise_sd_rad: float | None = Field(
        default=None,
        description="Noise level of the phase used [rad]; null for magnitude-only data.",
    )
    noise_estimated: bool = Field(description="Whether the noise was estimated from residuals.")


class FitDerivedOut(BaseModel):
    """Figures read off the transmissibility of the reported solution (null where not finite)."""

    equivalent_stiffness: float | None = Field(description="Static stiffness k_e, eq. (11) [N/m].")
    natural_frequency_hz: float | None = Field(description="sqrt(k_e/m)/(2 pi) [Hz].")
    resonance_frequency_hz: float | None = Field(description="Frequency of the peak of |H_z| [Hz].")
    peak_transmissibility: float | None = Field(description="max |H_z| [-].")
    isolation_frequency_hz: float | None = Field(
        description="Frequency above resonance where |H_z| falls through 1 [Hz]."
    )


class DimensionalOut(BaseModel):
    """The reported solution in physical units (null where not finite)."""

    k: float | None = Field(description="Air-spring stiffness [N/m].")
    k_aux: float | None = Field(description="Reservoir stiffness alpha k [N/m].")
    k1: float | None = Field(description="Effective-area stiffness beta1 k [N/m].")
    k2: float | None = Field(description="Rubber spring stiffness beta2 k [N/m].")
    c1: float | None = Field(description="Orifice damping [N s/m].")
    c2: float | None = Field(description="Rubber spring damping [N s/m].")


class CorrelationOut(BaseModel):
    """Correlations of the free log-parameters of the reported solution."""

    names: list[str]
    matrix: list[list[float | None]]


class ResidualsOut(BaseModel):
    """Residuals of the reported solution at the fitted frequencies."""

    frequency_hz: list[float] = Field(description="Frequencies fitted [Hz].")
    log_magnitude: list[float | None] = Field(description="ln|H_meas| - ln|H_model| [-].")
    phase_rad: list[float | None] | None = Field(
        description="Phase residual, wrapped [rad]; null for magnitude-only data."
    )


class Provenance(BaseModel):
    """What produced the result: enough to repeat it."""

    version: str = Field(description="airspring-id version.")
    input_sha256: str = Field(description="Hash of the uploaded bytes (or of the arrays).")
    options: OptionsUsed
    seed: int
    mass: float = Field(description="Body mass m [kg].")
    stiffness: float = Field(description="Air-spring stiffness k [N/m] given.")


class IdentifyResponse(BaseModel):
    """The identified parameters, every solution the data cannot tell apart, and how well they fit.

    The JSON form of `fitting.FitResult` (docs/fitting.md says how to read it).
    """

    parameters: Estimates = Field(description="The top-ranked solution.")
    alternatives: list[AlternativeOut] = Field(
        description="Other solutions inside the bounds that fit equally well (the twin among "
        "them), ranked by physical plausibility."
    )
    statistics: FitStatistics
    derived: FitDerivedOut
    dimensional: DimensionalOut
    correlation: CorrelationOut
    residuals: ResidualsOut
    warnings: list[str] = Field(description="Everything the data cannot tell, in plain words.")
    notes: list[str] = Field(description="What was done to the data on the way in.")
    converged: bool = Field(description="Whether the search finished within its budgets.")
    message: str = Field(description="What happened, in words a person can act on.")
    nfev: int = Field(description="Model evaluations.")
    n_starts: int = Field(description="Starting points of the global search.")
    elapsed_s: float = Field(description="Wall time of the identification [s].")
    provenance: Provenance
    diagnosis: DiagnosisOut | None = Field(
        default=None,
        description="When the model does not describe the data and a common mistake "
        "(conjugate phase, units, a delay, mixed quantities) explains it: the mistake, the "
        "fit with it undone and the fix; null otherwise.",
    )


# --- model description and health ------------------------------------------------------


class ParameterInfo(BaseModel):
    """One parameter of the model."""

    name: str = Field(description="Field name in requests and responses.")
    symbol: str
    meaning: str
    unit: str
    default: float = Field(description="Nominal value (the paper's).")
    bounds: tuple[float, float] | None = Field(
        description="Default search bounds of the identification, or null."
    )


class Equation(BaseModel):
    """One equation of the model, as text."""

    name: str
    reference: str = Field(description="Where it comes from (the paper's number).")
    text: str


class ModelInfo(BaseModel):
    """The parameters of the model and the equations the service evaluates."""

    parameters: list[ParameterInfo]
    equations: list[Equation]
    conventions: list[str]


class Health(BaseModel):
    """The service is up."""

    status: Literal["ok"] = "ok"
    version: str


class Readiness(BaseModel):
    """Whether the worker pool takes identifications now, and its state."""

    status: Literal["ready", "not ready"] = Field(
        description="`ready` while every worker slot has a live process; `not ready` while a "
        "lost worker is replaced or the service is shutting down."
    )
    workers: int = Field(description="Worker slots (identifications that run at once).")
    busy: int = Field(description="Slots running an identification now.")
    queued: int = Field(description="Identifications waiting for a free slot.")
    restarts: int = Field(description="Worker processes replaced since start (lost or killed).")
