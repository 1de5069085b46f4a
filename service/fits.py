"""What the identification requests compute, and how each result is shown.

The counterpart of :mod:`service.results` for ``POST /v1/identify``,
``POST /v1/identify/upload`` and ``airspring fit``. A :class:`FitJob` is plain
data (the CSV bytes, a path or the JSON arrays; mass, stiffness and
:class:`~fitting.FitOptions`), so that it crosses to a worker process, where
:func:`answer` reads the measurement, identifies and encodes the body; nothing
CPU-bound runs on the event loop. A :class:`Fit` gives its JSON body, its CSV
table and its plot (:mod:`service.formats`), and :func:`report_text` the CLI's
table, from the JSON so that a local and a remote fit print the same.

Requests are turned into options here too: :func:`fit_options` (the service's
time budget caps the request's), :func:`setup_from_form` and
:func:`columns_from_form` for the multipart fields; every refusal names the
request field.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from pydantic import ValidationError

from fitting import (
    MAPPING_KEYS,
    MAX_POINTS,
    FitOptions,
    Measurement,
    identify,
    kernels,
    read_measurement,
)
from fitting.options import parse_option, split_assignment
from fitting.spectral import SpectralOptions
from fitting.uff_reader import UffSelection
from fitting.uff_writer import write_uff
from model import (
    AirspringError,
    IdentificationError,
    MeasurementError,
    OptionError,
    ParameterError,
    SuspensionParameters,
    transmissibility,
)
from service.errors import BodyMeasurementError, field_error, validation_error
from service.formats import Representation, csv_text, encode
from service.option_schemas import SETUP_OPTIONS, request_path
from service.plots import fit_figure
from service.schemas import FitSetup, IdentifyResponse

__all__ = [
    "Fit",
    "FitJob",
    "answer",
    "capped_budget",
    "columns_from_form",
    "fit_options",
    "options_from_form",
    "read_body_measurement",
    "read_job_measurement",
    "report_text",
    "run",
    "setup_from_form",
    "warm_up",
]


@dataclass(frozen=True, slots=True)
class FitJob:
    """Everything one identification needs, as data a worker process can receive.

    Attributes
    ----------
    source : bytes, Path or mapping
        CSV bytes (an upload, standard input), the path of a CSV file (the
        CLI), or the arrays of a JSON body (keys of :data:`fitting.MAPPING_KEYS`).
    mass : float
        Body mass m [kg].
    stiffness : float
        Air-spring stiffness k [N/m].
    options : FitOptions
        Everything else that shapes the fit.
    columns : mapping of str to str, optional
        CSV role -> column, instead of guessing from the header.
    averages : float, optional
        Averages behind a coherence column [-].
    max_points : int, optional
        Most frequency points accepted.
    spectral : SpectralOptions, optional
        For a file of time records: sample rate, segment, overlap, estimator.
    uff : UffSelection, optional
        For a UFF file: which records.
    quantity : str, optional
        What a CSV file holds when its columns do not say (``dynamic_stiffness``).
    progress : callable, optional
        Told each stage of the identification (:func:`fitting.identify`'s
        ``progress``); picklable, as the job is.
    """

    source: bytes | Path | Mapping[str, Any]
    mass: float
    stiffness: float
    options: FitOptions = field(default_factory=FitOptions)
    columns: Mapping[str, str] | None = None
    averages: float | None = None
    max_points: int | None = None
    spectral: SpectralOptions | None = None
    uff: UffSelection | None = None
    quantity: str | None = None
    progress: Callable[[Mapping[str, Any]], None] | None = None


@dataclass(frozen=True, slots=True)
class Fit:
    """An identification's report and the measurement it was fitted to.

    Attributes
    ----------
    measurement : Measurement
        What was fitted.
    report : dict
        The identification as :meth:`fitting.FitResult.to_dict` gives it (the
        JSON of ``/v1/identify``, as a stored fit keeps it).
    mass, stiffness : float
        The body mass [kg] and the air-spring stiffness [N/m] of the fit.
    """

    measurement: Measurement
    report: Mapping[str, Any]
    mass: float
    stiffness: float

    def solutions(self) -> list[tuple[str, SuspensionParameters]]:
        """Every reported solution as a model parameter set, named for plots and tables."""
        named = [("1 reported", _values(self.report))]
        for i, alternative in enumerate(self.report["alternatives"], start=2):
            kind = "twin" if alternative["reason"].startswith("twin") else "local minimum"
            named.append((f"{i} {kind}", _values(alternative)))
        return [
            (name, SuspensionParameters(**{"stiffness": self.stiffness, **values}, mass=self.mass))
            for name, values in named
        ]

    def to_json(self) -> IdentifyResponse:
        """The response body: the report as the schema declares it."""
        return IdentifyResponse.model_validate(self.report)

    def to_uff(self) -> bytes:
        """The reported solution's model at the fitted frequencies, as UFF 58 (type 5)."""
        f = np.asarray(self.report["residuals"]["frequency_hz"], dtype=np.float64)
        (_, params), *_ = self.solutions()
        values = ", ".join(f"{k}={v:.4g}" for k, v in _values(self.report).items())
        return write_uff(f, transmissibility(params, f), description=f"H_z model fitted: {values}")

    def to_csv(self) -> str:
        """Solutions, statistics and warnings as ``#`` lines, then data, models and residuals.

        One row per fitted frequency: the measured ``|H|`` (and phase), each
        solution's model, and the residuals of the reported solution
        (``ln|H_meas| - ln|H_model|``, phase wrapped [rad]) as in the JSON.
        """
        d = self.report
        comments = [f"message = {d['message']}", f"converged = {d['converged']}"]
        for (name, _), parameters in zip(self.solutions(), _solution_parameters(d), strict=True):
            for key, p in parameters.items():
                comments.append(f"solution {name}: {key} = {_estimate_line(p)}")
        comments += [f"{k} = {v!r}" for k, v in d["statistics"].items()]
        comments += [f"warning: {w}" for w in d["warnings"]]
        for i, alternative in enumerate(d["alternatives"], start=2):
            comments += [f"warning (solution {i}): {w}" for w in alternative["warnings"]]
        comments += [f"note: {n}" for n in d["notes"]]
        f = np.asarray(d["residuals"]["frequency_hz"], dtype=np.float64)
        keep = np.isin(self.measurement.frequency_hz, f)
        columns: dict[str, Any] = {
            "frequency_hz": f,
            "magnitude": self.measurement.magnitude[keep],
        }
        phase = self.measurement.phase_rad
        if phase is not None:
            columns["phase_deg"] = np.degrees(phase[keep])
        for i, (_, params) in enumerate(self.solutions(), start=1):
            h = transmissibility(params, f)
            columns[f"model_magnitude_{i}"] = np.abs(h)
            if phase is not None:
                columns[f"model_phase_deg_{i}"] = np.degrees(np.unwrap(np.angle(h)))
        columns["residual_log_magnitude"] = d["residuals"]["log_magnitude"]
        if d["residuals"]["phase_rad"] is not None:
            columns["residual_phase_rad"] = d["residuals"]["phase_rad"]
        return csv_text(comments, columns)

    def figure(self) -> Figure:
        """The fit-versus-data plot with every reported solution and the residuals."""
        stats = self.report["statistics"]
        n = len(self.report["alternatives"]) + 1
        title = (
            f"Identified model vs. measurement: {n} solution(s), "
            f"RMS residual {stats['rmse_db']:.3g} dB"
        )
        band = self.report["provenance"]["options"]["band_hz"]
        return fit_figure(self.measurement, self.solutions(), band_hz=tuple(band), title=title)


def _values(solution: Mapping[str, Any]) -> dict[str, float]:
    """The values of a reported solution's parameters (fixed ones included)."""
    return {name: p["value"] for name, p in solution["parameters"].items()}


def read_job_measurement(job: FitJob) -> Measurement:
    """The job's measurement; a problem in JSON arrays names the body field."""
    cap = MAX_POINTS if job.max_points is None else job.max_points
    if not isinstance(job.source, Mapping):
        return read_measurement(
            job.source, columns=job.columns, averages=job.averages, max_points=cap,
            spectral=job.spectral, uff=job.uff, quantity=job.quantity,
        )  # fmt: skip
    return read_body_measurement(job.source, field="measurement", max_points=cap)


def read_body_measurement(arrays: Mapping[str, Any], *, field: str, max_points: int) -> Measurement:
    """The measurement of JSON arrays at ``field`` of a request body.

    Raises
    ------
    BodyMeasurementError
        Naming the body field (``field.magnitude``) and the index of the value.
    """
    try:
        return read_measurement(arrays, max_points=max_points)
    except MeasurementError as exc:
        column = exc.column if exc.column in MAPPING_KEYS else None
        raise BodyMeasurementError(
            exc.reason, field=field + (f".{column}" if column else ""), index=exc.index
        ) from exc


def run(job: FitJob) -> Fit:
    """Read the measurement and identify (CPU-bound: a worker's or the CLI's job).

    Raises
    ------
    MeasurementError
        If the measurement cannot be read (from JSON arrays: a
        :class:`~service.errors.BodyMeasurementError` naming the field).
    IdentificationError
        If the identification cannot be carried out (``NotIdentifiableError``
        when asked for what the data cannot tell).
    ParameterError
        If a fixed value is not physical.
    """
    measurement = read_job_measurement(job)
    try:
        result = identify(measurement, mass=job.mass, stiffness=job.stiffness, options=job.options,
                          progress=job.progress)  # fmt: skip
    except AirspringError:
        raise
    except (ValueError, ArithmeticError) as exc:
        # Extreme inputs (a stiffness of 1e-300 N/m, frequencies of 1e150 Hz, a prior with a
        # standard deviation of 1e-300) make the model overflow inside the search; fitting
        # does not check for that yet, so the numerical failure is reported as what it is.
        raise IdentificationError(
            "the model cannot be evaluated for these inputs: it overflows to infinity or NaN "
            f"during the fit ({type(exc).__name__}); check the units (frequencies in Hz, mass in "
            "kg, stiffness in N/m) and that fixed values, bounds, priors and sigma are of a "
            "sensible order"
        ) from exc
    return Fit(measurement, result.to_dict(), job.mass, job.stiffness)


def warm_up() -> None:
    """Load what an identification needs (the fit's compiled kernels) in a new worker, so
    that its first job does not pay for it (the pool's initializer)."""
    kernels.compile_all()


def answer(job: FitJob, representation: Representation) -> tuple[bytes, str]:
    """Run in a worker: the fit's body in ``representation``, and its media type.

    A :class:`~model.ParameterError` of a fixed value names its request field
    (``fixed.alpha``).
    """
    try:
        fit = run(job)
    except ParameterError as exc:
        if exc.field in job.options.fixed:
            raise ParameterError(f"fixed.{exc.field}", exc.reason) from exc
        raise
    return encode(representation, fit)


# --- requests to options ---------------------------------------------------------------


def fit_options(setup: FitSetup, *, time_budget_cap_s: float) -> FitOptions:
    """The :class:`~fitting.FitOptions` of a request, its time budget capped by the service's.

    Raises
    ------
    model.RequestFieldError
        Naming the request field of an option the options refuse (an order, a
        combination: what the schema does not check field by field).
    """
    given = setup.model_dump(include={*SETUP_OPTIONS, "options"})
    given.update(given.pop("options"))
    given["time_budget_s"] = capped_budget(given["time_budget_s"], time_budget_cap_s)
    try:
        return FitOptions(**given)
    except OptionError as exc:
        raise field_error(request_path(exc.field), exc.reason) from None


def capped_budget(asked_s: float | None, cap_s: float) -> float:
    """A request's time budget [s]: the one asked for, lowered to the service's ``cap_s``
    (``AIRSPRING_FIT_TIME_BUDGET_S``), which is also the default."""
    return cap_s if asked_s is None else min(float(asked_s), cap_s)


def options_from_form(text: str) -> dict[str, Any]:
    """The ``options`` field of a multipart upload: a JSON object.

    Raises
    ------
    model.RequestFieldError
        Naming ``options``: not JSON, nested too deeply, or not an object.
    """
    try:
        options = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise field_error(("options",), f"must be a JSON object: {exc}") from None
    if not isinstance(options, dict):
        raise field_error(("options",), "must be a JSON object")
    return options


def setup_from_form(fixed: Sequence[str], bounds: Sequence[str], options: str | None) -> FitSetup:
    """The setup of a multipart upload: ``name=value``, ``name=lo:hi`` and the options JSON.

    Raises
    ------
    model.RequestFieldError
        Naming the form field (``fixed``, ``bounds.alpha``, ``options.max_starts``).
    """
    body: dict[str, Any] = {}
    try:
        body["fixed"] = parse_option("fixed", fixed)
        body["bounds"] = parse_option("bounds", bounds)
    except OptionError as exc:
        raise field_error(request_path(exc.field), exc.reason) from None
    if options is not None and options.strip():
        body["options"] = options_from_form(options)
    try:
        return FitSetup.model_validate(body)
    except ValidationError as exc:
        raise validation_error(exc, body) from None


def columns_from_form(columns: Sequence[str] | None) -> dict[str, str] | None:
    """The CSV column mapping of an upload: one JSON object, or ``role=header`` items.

    Raises
    ------
    model.RequestFieldError
        Naming the ``columns`` field.
    """
    if not columns:
        return None
    if len(columns) == 1 and columns[0].lstrip().startswith("{"):
        try:
            mapping = json.loads(columns[0])
        except (ValueError, RecursionError) as exc:
            raise field_error(("columns",), f"not a JSON object: {exc}") from None
        if not isinstance(mapping, dict) or not all(
            isinstance(k, str) and isinstance(v, str | int) for k, v in mapping.items()
        ):
            raise field_error(("columns",), 'give {"role": "header", ...}')
        return {k: str(v) for k, v in mapping.items()}
    try:
        return dict(split_assignment(item, "ROLE=HEADER") for item in columns)
    except ValueError as exc:
        raise field_error(("columns",), str(exc)) from None


# --- the text report -------------------------------------------------------------------

_UNITS = {
    "equivalent_stiffness": "N/m",
    "natural_frequency_hz": "Hz",
    "resonance_frequency_hz": "Hz",
    "peak_transmissibility": "-",
    "isolation_frequency_hz": "Hz",
    "k": "N/m",
    "k_aux": "N/m",
    "k1": "N/m",
    "k2": "N/m",
    "c1": "N s/m",
    "c2": "N s/m",
}


def _g(value: Any, digits: int = 4) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def _estimate_line(p: Mapping[str, Any]) -> str:
    if p["fixed"]:
        return f"{_g(p['value'])} (fixed)"
    low, high = p["ci95"]
    within = p.get("ci95_within_bounds") or [low, high]
    shown = list(within) != [low, high]
    return (
        f"{_g(p['value'])} (stderr {_g(p['stderr'])}, 95% [{_g(low)}, {_g(high)}]"
        + (f", within the bounds of the others [{_g(within[0])}, {_g(within[1])}]" if shown else "")
        + f"{'' if p['identifiable'] else ', not identifiable'})"
    )


def _solution_parameters(d: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return [d["parameters"], *(a["parameters"] for a in d["alternatives"])]


def _table(parameters: Mapping[str, Mapping[str, Any]]) -> list[str]:
    lines = [f"  {'parameter':<10} {'value':>11} {'stderr':>11}  {'95% interval':<24} identifiable"]
    for name, p in parameters.items():
        low, high = p["ci95"]
        interval = "(fixed)" if p["fixed"] else f"[{_g(low)}, {_g(high)}]"
        flag = "fixed" if p["fixed"] else "yes" if p["identifiable"] else "NO"
        lines.append(
            f"  {name:<10} {_g(p['value']):>11} {_g(p['stderr']):>11}  {interval:<24} {flag}"
        )
        within = p.get("ci95_within_bounds")
        if not p["fixed"] and within is not None and list(within) != [low, high]:
            lines.append(
                f"  {'':<10} {'':>11} {'':>11}  within the bounds of the others: "
                f"[{_g(within[0])}, {_g(within[1])}]"
            )
    return lines


def report_text(d: Mapping[str, Any]) -> str:
    """A readable report of a result's JSON form (:meth:`fitting.FitResult.to_dict`).

    Each solution's table (value, standard error, 95 % interval, whether the
    data determine it), the statistics, the derived figures, every warning and
    note, and the message.
    """
    lines = [d["message"], ""]
    lines.append("solution 1 (reported)")
    lines += _table(d["parameters"])
    for i, alternative in enumerate(d["alternatives"], start=2):
        lines += ["", f"solution {i}: {alternative['reason']}"]
        lines += _table(alternative["parameters"])
        lines += [f"  - {w}" for w in alternative.get("warnings", [])]
    s = d["statistics"]
    lines += [
        "",
        "statistics",
        f"  points {s['n_points']}, free parameters {s['n_free']}, "
        f"RMS residual {_g(s['rmse_db'])} dB, R^2 {_g(s['r_squared'], 6)}",
        f"  chi2 {_g(s['chi2'])}, reduced {_g(s['chi2_reduced'])}, AIC {_g(s['aic'], 6)}, "
        f"BIC {_g(s['bic'], 6)}, noise sd {_g(s['noise_sd'])}"
        + (
            ""
            if s.get("phase_noise_sd_rad") is None
            else f", phase {_g(s['phase_noise_sd_rad'])} rad"
        )
        + f" ({'estimated' if s['noise_estimated'] else 'given'})",
        "",
        "derived (solution 1)",
    ]
    for group in (d["derived"], d["dimensional"]):
        for name, value in group.items():
            lines.append(f"  {name:<24} {_g(value, 6)} {_UNITS.get(name, '')}".rstrip())
    lines += ["", f"converged: {'yes' if d['converged'] else 'NO'}, {d['nfev']} model "
              f"evaluations, {d['n_starts']} starts, {d['elapsed_s']:.2f} s"]  # fmt: skip
    if d["warnings"]:
        lines += ["", "warnings"] + [f"  - {w}" for w in d["warnings"]]
    if d["notes"]:
        lines += ["", "notes"] + [f"  - {n}" for n in d["notes"]]
    return "\n".join(lines) + "\n"
