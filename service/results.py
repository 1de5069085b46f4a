"""What the model-only requests compute, and how each result is shown.

Shared by the routes and the command line: a request schema goes in, a result
comes out that gives its JSON body (:mod:`service.schemas`), its CSV text and
its figure (:mod:`service.formats`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from dataclasses import field as dataclass_field
from functools import lru_cache
from typing import Any, Literal, cast

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from fitting.uff_writer import write_uff
from model import (
    DIMENSIONLESS_NAMES,
    AirSpringConstants,
    AirSpringData,
    DerivedFigures,
    ParameterError,
    StiffnessSweep,
    SuspensionParameters,
    TransmissibilitySweep,
    air_spring_data_from_model,
    derived_figures,
    dynamic_stiffness,
    model_from_air_spring,
    stiffness_sweep,
    transmissibility,
    transmissibility_sweep,
    unwrapped_phase,
)
from service.errors import NotAcceptableError, field_error
from service.formats import CURVE_REPRESENTATIONS, csv_text, json_bytes
from service.plots import (
    bode_figure,
    dynamic_stiffness_figure,
    stiffness_sweep_figure,
    transmissibility_sweep_figure,
)
from service.schemas import (
    AirSpringDataResponse,
    AirSpringModelResponse,
    AirSpringToDataRequest,
    AirSpringToModelRequest,
    DerivedOut,
    DynamicStiffnessResponse,
    FrequencyGrid,
    PredictRequest,
    SuspensionIn,
    SweepCurve,
    SweepRequest,
    SweepResponse,
    SweptName,
    TransmissibilityResponse,
)

__all__ = ["Prediction", "Sweep", "air_spring", "predict", "sweep"]

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]


def _header(params: SuspensionParameters) -> list[str]:
    return [f"{name} = {value!r}" for name, value in params.as_dict().items()]


@dataclass(frozen=True, slots=True)
class Prediction:
    """A transmissibility or dynamic stiffness curve of one suspension.

    Attributes
    ----------
    params : SuspensionParameters
        The suspension evaluated.
    quantity : {"transmissibility", "dynamic_stiffness"}
        What ``values`` holds.
    frequency_hz : ndarray
        Frequencies [Hz].
    values : ndarray of complex
        ``H_z`` [-] or ``k K(j lambda)`` [N/m] at ``frequency_hz``.
    derived : DerivedFigures
        Static stiffness and characteristic frequencies.
    band : dict of str to ndarray, optional
        The 95 % band (``magnitude_db_low``, ``magnitude_db_high``, ``phase_deg_low``,
        ``phase_deg_high``, or ``dynamic_stiffness_n_per_m_low`` ... ``loss_angle_deg_high``)
        of a suspension given by constants with their uncertainty.
    columns : dict of str to ndarray
        The curve as the response's columns (``magnitude [-], magnitude_db [dB],
        phase_deg [deg]`` or ``dynamic_stiffness_n_per_m, real, imag [N/m],
        loss_angle_deg [deg]``), computed once from ``values``, then the band's.
    """

    params: SuspensionParameters
    quantity: Literal["transmissibility", "dynamic_stiffness"]
    frequency_hz: FloatArray
    values: ComplexArray
    derived: DerivedFigures
    band: dict[str, FloatArray] | None = None
    columns: dict[str, FloatArray] = dataclass_field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", {**self._columns(), **(self.band or {})})

    def _columns(self) -> dict[str, FloatArray]:
        v = self.values
        if self.quantity == "transmissibility":
            magnitude = np.abs(v)
            with np.errstate(divide="ignore"):
                db = 20.0 * np.log10(magnitude)
            return {
                "magnitude": magnitude,
                "magnitude_db": db,
                "phase_deg": np.degrees(unwrapped_phase(v)),
            }
        return {
            "dynamic_stiffness_n_per_m": np.abs(v),
            "loss_angle_deg": np.degrees(np.angle(v)),
            "real": np.ascontiguousarray(v.real, dtype=np.float64),
            "imag": np.ascontiguousarray(v.imag, dtype=np.float64),
        }

    def to_json(self) -> TransmissibilityResponse | DynamicStiffnessResponse:
        """The response body."""
        suspension = SuspensionIn.from_model(self.params)
        columns = {name: col.tolist() for name, col in self.columns.items()}
        common = {
            "parameters": suspension.parameters,
            "mass": suspension.mass,
            "stiffness": suspension.stiffness,
            "derived": DerivedOut(**self.derived.as_dict()),
            "frequency_hz": self.frequency_hz.tolist(),
        }
        if self.quantity == "transmissibility":
            return TransmissibilityResponse(**common, **columns)
        return DynamicStiffnessResponse(**common, **columns)

    def to_json_bytes(self) -> bytes:
        """The response body of :meth:`to_json`, encoded: the same fields, order and numbers.

        Built from the arrays directly, without validating a schema object: the
        JSON answer of ``POST /v1/predict``.
        """
        p = self.params
        body: dict[str, Any] = {
            "parameters": p.dimensionless(),
            "mass": p.mass,
            "stiffness": p.stiffness,
            "derived": self.derived.as_dict(),
            "frequency_hz": np.ascontiguousarray(self.frequency_hz, dtype=np.float64),
            "quantity": self.quantity,
            **self.columns,
        }
        return json_bytes(body)

    def to_csv(self) -> str:
        """Parameters and derived values as ``#`` lines, then the curve."""
        comments = [f"quantity = {self.quantity}", *_header(self.params)]
        comments += [f"{name} = {value!r}" for name, value in self.derived.as_dict().items()]
        return csv_text(comments, {"frequency_hz": self.frequency_hz, **self.columns})

    def to_uff(self) -> bytes:
        """``H_z`` as a UFF dataset 58 file (type 5); a dynamic stiffness is no
        transmissibility (406)."""
        if self.quantity != "transmissibility":
            raise NotAcceptableError([r.value for r in CURVE_REPRESENTATIONS])
        p = self.params
        description = (
            f"H_z predicted: alpha={p.alpha:g} beta1={p.beta1:g} beta2={p.beta2:g} "
            f"xi1={p.xi1:g} xi2={p.xi2:g} m={p.mass:g} k={p.stiffness:g}"
        )
        return write_uff(self.frequency_hz, self.values, description=description)

    def figure(self) -> Figure:
        """A Bode plot of ``H_z``, or modulus and loss angle of the stiffness."""
        if self.quantity == "dynamic_stiffness":
            return dynamic_stiffness_figure(self.frequency_hz, self.values)
        d = self.derived
        label = (
            f"alpha={self.params.alpha:g}, beta1={self.params.beta1:g}, "
            f"beta2={self.params.beta2:g}, xi1={self.params.xi1:g}, xi2={self.params.xi2:g}"
        )
        title = (
            f"Transmissibility $H_z$: resonance {d.resonance_frequency_hz:.3g} Hz, "
            f"peak {d.peak_transmissibility:.3g}"
        )
        return bode_figure(self.frequency_hz, [(label, self.values)], title=title, band=self.band)


def _check_finite(
    arrays: dict[str, npt.ArrayLike], loc: tuple[str | int, ...], params: SuspensionParameters
) -> None:
    """Refuse inputs so extreme that the model's results overflow (1e300 Hz, a 1e-300 N/m k).

    The model accepts any positive finite value, but ``lambda = 2 pi f sqrt(m/k)`` then
    leaves the range of floats, and a curve of infinities or NaN is no answer.
    """
    for name, values in arrays.items():
        if isinstance(values, float):
            finite = math.isfinite(values)
        else:
            finite = bool(np.isfinite(np.asarray(values, dtype=np.float64)).all())
        if not finite:
            raise field_error(
                loc,
                f"{name} is not finite for these inputs: the frequencies, mass "
                f"({params.mass:g} kg) and stiffness ({params.stiffness:g} N/m) are too extreme "
                "for floating-point arithmetic; give them in Hz, kg and N/m",
            )


def _check_points(count: int, loc: tuple[str | int, ...], max_points: int | None) -> None:
    if max_points is not None and count > max_points:
        raise field_error(loc, f"{count} points asked for; at most {max_points} are allowed")


#: Most points of a frequency grid kept in the cache of :func:`_grid_frequencies`.
_CACHED_GRID_POINTS = 10_000
_DEFAULT_GRID = FrequencyGrid()


@lru_cache(maxsize=32)
def _grid_frequencies(
    start_hz: float, stop_hz: float, points: int, spacing: Literal["log", "linear"]
) -> FloatArray:
    """``FrequencyGrid(...).frequencies()`` [Hz], computed once per grid, read-only."""
    grid = FrequencyGrid(start_hz=start_hz, stop_hz=stop_hz, points=points, spacing=spacing)
    f = grid.frequencies()
    f.setflags(write=False)
    return f


def _frequencies(request: PredictRequest) -> FloatArray:
    """The request's frequencies [Hz]; those of a grid of up to 10 000 points from a cache
    (most requests ask for the default grid or one of a few)."""
    grid = request.grid or _DEFAULT_GRID
    if request.frequency_hz is not None or grid.points > _CACHED_GRID_POINTS:
        return request.frequencies()
    return _grid_frequencies(grid.start_hz, grid.stop_hz, grid.points, grid.spacing)


def predict(request: PredictRequest, *, max_points: int | None = None) -> Prediction:
    """Evaluate the curve a predict request asks for.

    Parameters
    ----------
    request : PredictRequest
        The suspension, the frequencies and the quantity.
    max_points : int, optional
        Most frequencies allowed; ``None`` for no limit.

    Raises
    ------
    ParameterError
        If the suspension is not physical (the field is named as in the body).
    model.RequestFieldError
        If more than ``max_points`` frequencies are asked for, or if the inputs are
        so extreme that the results are not finite (the frequencies are named).
    """
    count, loc = request.frequency_count()
    _check_points(count, loc, max_points)
    params = request.to_model()
    f = _frequencies(request)
    with np.errstate(all="ignore"):
        values = (
            transmissibility(params, f)
            if request.quantity == "transmissibility"
            else dynamic_stiffness(params, f)
        )
        prediction = Prediction(params, request.quantity, f, values, derived_figures(params))
        if request.constants_uncertainty or request.parameters_uncertainty:
            band = _band(request, params, f, prediction.columns)
            prediction = replace(prediction, band=band)
        _check_finite(
            {"frequency_hz": f, **prediction.columns, **prediction.derived.as_dict()},
            loc[:1],
            params,
        )
    return prediction


def _constants_sd(request: PredictRequest, f: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The band's standard deviations of a suspension given by constants with their
    uncertainty (a load-case fit's)."""
    from fitting.load_case_band import curve_band, log_covariance

    assert request.constants is not None and request.constants_uncertainty is not None
    assert request.gauge_pressure_pa is not None  # to_model has checked
    u = request.constants_uncertainty
    constants = request.constants.model_dump()
    try:
        cov = log_covariance(constants, u.stderr, u.correlation.names, u.correlation.matrix)
    except ParameterError as exc:
        raise ParameterError(f"constants_uncertainty.{exc.field}", exc.reason) from exc
    return curve_band(
        AirSpringConstants(**constants), cov, mass=request.mass,
        gauge_pressure_pa=request.gauge_pressure_pa, frequency_hz=f,
        ambient_pressure_pa=request.ambient_pressure_pa, quantity=request.quantity,
        sharing=request.sharing,
    )  # fmt: skip


def _parameters_sd(
    request: PredictRequest, params: SuspensionParameters, f: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The band's standard deviations of a suspension given by its parameters with their
    uncertainty (an identification's)."""
    from fitting.curve_band import log_covariance, parameter_band

    u = request.parameters_uncertainty
    assert u is not None
    if request.constants is not None:
        raise ParameterError(
            "parameters_uncertainty", "is given with parameters only: a suspension given by "
            "constants takes constants_uncertainty"
        )  # fmt: skip
    try:
        stderr = cast("dict[str, float | None]", u.stderr)
        names, matrix = u.correlation.names, u.correlation.matrix
        cov = log_covariance(
            params.dimensionless(), stderr, names, matrix, order=DIMENSIONLESS_NAMES
        )
    except ParameterError as exc:
        raise ParameterError(f"parameters_uncertainty.{exc.field}", exc.reason) from exc
    return parameter_band(params, cov, frequency_hz=f, quantity=request.quantity)


def _band(
    request: PredictRequest,
    params: SuspensionParameters,
    f: FloatArray,
    columns: dict[str, FloatArray],
) -> dict[str, FloatArray]:
    """The 95 % band of the curve (``columns``) of a suspension given with its uncertainty
    (constants or parameters): ``<column>_low`` and ``<column>_high`` of the modulus and
    the phase."""
    from fitting.curve_band import Z95

    if request.constants_uncertainty and request.parameters_uncertainty:
        raise ParameterError(
            "parameters_uncertainty", "give constants_uncertainty (with constants) or "
            "parameters_uncertainty (with parameters), not both"
        )  # fmt: skip
    if request.constants_uncertainty is not None:
        source, (sd_mod, sd_arg) = "constants_uncertainty", _constants_sd(request, f)
    else:
        source, (sd_mod, sd_arg) = "parameters_uncertainty", _parameters_sd(request, params, f)
    if not (np.all(np.isfinite(sd_mod)) and np.all(np.isfinite(sd_arg))):
        raise ParameterError(
            f"{source}.stderr", "the band is not finite for these standard errors: "
            "give the stderr of a fit, in the units of its values"
        )  # fmt: skip
    transmissibility_band = request.quantity == "transmissibility"
    modulus, phase = (
        ("magnitude_db", "phase_deg") if transmissibility_band
        else ("dynamic_stiffness_n_per_m", "loss_angle_deg")
    )  # fmt: skip
    if transmissibility_band:  # dB: an additive band
        half = 20.0 / math.log(10.0) * Z95 * sd_mod
        low, high = columns[modulus] - half, columns[modulus] + half
    else:
        low, high = (
            columns[modulus] * np.exp(-Z95 * sd_mod),
            columns[modulus] * np.exp(Z95 * sd_mod),
        )
    half_arg = np.degrees(Z95 * sd_arg)
    return {
        f"{modulus}_low": low,
        f"{modulus}_high": high,
        f"{phase}_low": columns[phase] - half_arg,
        f"{phase}_high": columns[phase] + half_arg,
    }


@dataclass(frozen=True, slots=True)
class Sweep:
    """A parameter sweep: ``k_e/k`` and the ``|H_z|`` curves per value.

    Attributes
    ----------
    base : SuspensionParameters
        The values of the other parameters.
    stiffness : StiffnessSweep
        ``k_e/k`` and natural frequency per value (Figs. 3-5).
    curves : TransmissibilitySweep
        ``H_z`` curves with their resonance and peak (Figs. 6-8).
    view : {"stiffness", "transmissibility"}
        What the CSV and the figure show.
    """

    base: SuspensionParameters
    stiffness: StiffnessSweep
    curves: TransmissibilitySweep
    view: Literal["stiffness", "transmissibility"]

    def to_json(self) -> SweepResponse:
        """The response body."""
        c = self.curves
        return SweepResponse(
            parameter=cast(SweptName, self.stiffness.parameter),
            values=self.stiffness.values.tolist(),
            stiffness_ratio=self.stiffness.stiffness_ratio.tolist(),
            natural_frequency_hz=self.stiffness.natural_frequency_hz.tolist(),
            frequency_hz=c.frequency_hz.tolist(),
            curves=[
                SweepCurve(
                    value=float(value),
                    magnitude=np.abs(h).tolist(),
                    resonance_frequency_hz=float(res),
                    peak_transmissibility=float(peak),
                )
                for value, h, res, peak in zip(
                    c.values,
                    c.transmissibility,
                    c.resonance_frequency_hz,
                    c.peak_transmissibility,
                    strict=True,
                )
            ],
            base=SuspensionIn.from_model(self.base),
        )

    def to_csv(self) -> str:
        """The base as ``#`` lines, then the per-value table or the ``|H_z|`` curves."""
        name = self.stiffness.parameter
        base = {k: v for k, v in self.base.as_dict().items() if k != name}
        comments = [f"parameter = {name}", *(f"{k} = {v!r}" for k, v in base.items())]
        per_value = {
            name: self.stiffness.values,
            "stiffness_ratio": self.stiffness.stiffness_ratio,
            "natural_frequency_hz": self.stiffness.natural_frequency_hz,
            "resonance_frequency_hz": self.curves.resonance_frequency_hz,
            "peak_transmissibility": self.curves.peak_transmissibility,
        }
        if self.view == "stiffness":
            return csv_text(comments, per_value)
        for i, value in enumerate(self.stiffness.values.tolist()):
            figures = ", ".join(f"{k} = {float(v[i])!r}" for k, v in list(per_value.items())[1:])
            comments.append(f"{name} = {value!r}: {figures}")
        comments.append(f"columns after frequency_hz: |H_z| [-] at each value of {name}")
        columns: dict[str, FloatArray] = {"frequency_hz": self.curves.frequency_hz}
        for value, h in zip(self.curves.values.tolist(), self.curves.transmissibility, strict=True):
            columns[f"{name}={value!r}"] = np.abs(h)
        return csv_text(comments, columns)

    def figure(self) -> Figure:
        """``k_e/k`` against the value, or the ``|H_z|`` curves."""
        if self.view == "stiffness":
            return stiffness_sweep_figure(self.stiffness)
        return transmissibility_sweep_figure(self.curves)


def _check_swept(request: SweepRequest, base: SuspensionParameters) -> None:
    """Name the first swept value (or end of the range) that is not physical."""
    candidates: list[tuple[str, float | None]]
    if request.values is not None:
        candidates = [(f"values.{i}", v) for i, v in enumerate(request.values)]
    else:
        candidates = [("start", request.start), ("stop", request.stop)]
    for field, value in candidates:
        if value is None:
            continue
        try:
            base.with_values(**{request.parameter: value})
        except ParameterError as exc:
            raise ParameterError(field, str(exc)) from exc


def sweep(request: SweepRequest, *, max_points: int | None = None) -> Sweep:
    """Evaluate a sweep request.

    Parameters
    ----------
    request : SweepRequest
        The parameter, its values, the base suspension and the frequencies.
    max_points : int, optional
        Most values x frequencies allowed; ``None`` for no limit.

    Raises
    ------
    ParameterError
        If a swept or base value is not physical.
    model.RequestFieldError
        If more than ``max_points`` values x frequencies are asked for, or if the
        inputs are so extreme that the results are not finite.
    """
    count, loc = request.frequency_count()
    _check_points(request.value_count() * count, loc, max_points)
    base = request.base.to_model(("base",))
    _check_swept(request, base)
    values = request.swept_values()
    f = request.frequencies()
    with np.errstate(all="ignore"):
        result = Sweep(
            base=base,
            stiffness=stiffness_sweep(request.parameter, values, base),
            curves=transmissibility_sweep(request.parameter, values, f, base),
            view=request.plot,
        )
        c = result.curves
        _check_finite(
            {
                "frequency_hz": f,
                "stiffness_ratio": result.stiffness.stiffness_ratio,
                "natural_frequency_hz": result.stiffness.natural_frequency_hz,
                "|H_z|": np.abs(c.transmissibility),
                "resonance_frequency_hz": c.resonance_frequency_hz,
                "peak_transmissibility": c.peak_transmissibility,
            },
            loc[:1],
            base,
        )
    return result


def air_spring(
    request: AirSpringToModelRequest | AirSpringToDataRequest,
) -> AirSpringModelResponse | AirSpringDataResponse:
    """Map air-spring data to the model parameters or back, eq. (1)-(4).

    Raises
    ------
    ParameterError
        If a value is not positive or not finite, or if the values are so extreme
        that a result is not a finite number (positive where it must be); the field
        is the body field of the input that drives it out of range.
    """
    if isinstance(request, AirSpringToModelRequest):
        data = AirSpringData(**request.model_dump(exclude={"direction"}))
        return AirSpringModelResponse.model_validate(model_from_air_spring(data).as_dict())
    mapped = air_spring_data_from_model(**request.model_dump(exclude={"direction"}))
    return AirSpringDataResponse.model_validate(mapped.as_dict())
