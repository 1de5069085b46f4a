"""What ``POST /v1/identify/load-cases`` (and its upload) computes, in a worker process.

A :class:`LoadCaseJob` holds each case's source (the arrays of a JSON body or
the bytes of an uploaded file), its load and the fit's settings, as data a
worker can receive. :func:`answer` reads each case (an error names the case's
field, ``cases.1.measurement.magnitude``, or its file), fits the constants with
:func:`fitting.identify_load_cases` and encodes the answer as JSON, CSV (the
constants as ``#`` lines, then one block of rows per case) or a plot (one Bode
panel per case and the constants' table).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from fitting import LoadCase, LoadCaseResult, Measurement, identify_load_cases, read_measurement
from fitting.reading import holds_time_records
from fitting.spectral import SpectralOptions
from fitting.uff_writer import write_uff
from model import MeasurementError, OptionError, SuspensionParameters, transmissibility
from service.errors import BodyMeasurementError
from service.fits import capped_budget, read_body_measurement
from service.formats import Representation, csv_text, encode
from service.load_case_plots import load_case_figure
from service.load_case_schemas import LoadCasesResponse

__all__ = [
    "CaseSource",
    "LoadCaseJob",
    "LoadCasesFit",
    "answer",
    "in_file",
    "job_from_body",
    "job_from_setup",
    "run",
    "setup_of",
    "with_budget",
]


@dataclass(frozen=True)
class CaseSource:
    """One case as received: its measurement's source and its load.

    Attributes
    ----------
    source : bytes or mapping
        The bytes of an uploaded file, or the arrays of a JSON body.
    mass, gauge_pressure_pa : float
        The load: body mass [kg] and gauge pressure [Pa].
    label : str
        The case's name.
    where : str
        Where an error points: the body field (``cases.1.measurement``) or the file name.
    """

    source: bytes | Mapping[str, Any]
    mass: float
    gauge_pressure_pa: float
    label: str
    where: str


@dataclass(frozen=True)
class LoadCaseJob:
    """A load-case fit as data: the cases, the ambient pressure, the constants fixed, bounds,
    sharing modes and options (the fields of ``LoadCasesSetup``), and how to read the cases
    that are time records (``spectral``); ``progress`` is told each stage of the fit
    (:func:`fitting.identify_load_cases`), picklable as the job is."""

    cases: list[CaseSource]
    ambient_pressure_pa: float
    fixed: dict[str, float] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    sharing: dict[str, str] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    max_points: int = 100_000
    spectral: SpectralOptions | None = None
    progress: Callable[[Mapping[str, Any]], None] | None = None


def job_from_setup(
    cases: list[CaseSource], setup: Mapping[str, Any], max_points: int
) -> LoadCaseJob:
    """The job of the cases and the fields of a validated ``LoadCasesSetup`` (a dump)."""
    return LoadCaseJob(
        cases,
        setup["ambient_pressure_pa"],
        dict(setup["fixed"]),
        {k: (v[0], v[1]) for k, v in setup["bounds"].items()},
        dict(setup["sharing"]),
        dict(setup["options"]),
        max_points,
    )


def setup_of(job: LoadCaseJob) -> dict[str, Any]:
    """The fields of ``LoadCasesSetup`` a job was made from (:func:`job_from_setup`), as JSON."""
    return {
        "ambient_pressure_pa": job.ambient_pressure_pa,
        "fixed": dict(job.fixed),
        "bounds": {k: list(v) for k, v in job.bounds.items()},
        "sharing": dict(job.sharing),
        "options": dict(job.options),
    }


def job_from_body(request: Mapping[str, Any], max_points: int) -> LoadCaseJob:
    """The job of a validated JSON body (``LoadCasesRequest.model_dump(mode="json")``)."""
    cases = [
        CaseSource(c["measurement"], c["mass"], c["gauge_pressure_pa"], c["label"],
                   f"cases.{i}.measurement")
        for i, c in enumerate(request["cases"])
    ]  # fmt: skip
    return job_from_setup(cases, request, max_points)


def _read(case: CaseSource, max_points: int, spectral: SpectralOptions | None) -> Measurement:
    if isinstance(case.source, Mapping):
        return read_body_measurement(case.source, field=case.where, max_points=max_points)
    spectral = spectral if holds_time_records(case.source) else None
    try:
        return read_measurement(case.source, max_points=max_points, spectral=spectral)
    except MeasurementError as exc:
        raise in_file(exc, case.where) from exc


def in_file(exc: MeasurementError, name: str) -> MeasurementError:
    """A file's read error with that file named (its row and column kept), so that a
    problem among several uploaded files says which one."""
    return MeasurementError(exc.reason, row=exc.row, column=exc.column, file=name)


def _cases(job: LoadCaseJob) -> list[LoadCase]:
    cases, total = [], 0
    for case in job.cases:
        measurement = _read(case, job.max_points, job.spectral)
        total += measurement.n_points
        if total > job.max_points:
            message = (
                f"the cases up to this one hold {total} points together; at most "
                f"{job.max_points} are accepted (AIRSPRING_MAX_POINTS)"
            )
            if isinstance(case.source, Mapping):
                raise BodyMeasurementError(message, field=f"{case.where}.frequency_hz")
            raise MeasurementError(message, file=case.where)
        cases.append(LoadCase(measurement, case.mass, case.gauge_pressure_pa, case.label))
    return cases


def with_budget(job: LoadCaseJob, cap_s: float) -> tuple[LoadCaseJob, float]:
    """The job with its time budget [s] (:func:`service.fits.capped_budget`), and that
    budget."""
    budget = capped_budget(job.options.get("time_budget_s"), cap_s)
    return replace(job, options={**job.options, "time_budget_s": budget}), budget


def run(job: LoadCaseJob) -> LoadCasesFit:
    """Read the cases and fit the constants (a worker's or the CLI's job)."""
    cases = _cases(job)
    options = {k: v for k, v in job.options.items() if v is not None}  # None: the default
    try:
        result = identify_load_cases(
            cases, ambient_pressure_pa=job.ambient_pressure_pa, fixed=job.fixed,
            bounds=job.bounds, sharing=job.sharing, progress=job.progress, **options,
        )  # fmt: skip
    except OptionError as exc:  # an option's field is under "options" in a request
        if exc.field.split(".")[0] not in job.options:
            raise
        raise OptionError(f"options.{exc.field}", exc.reason) from None
    return LoadCasesFit(cases, result)


def answer(job: LoadCaseJob, representation: Representation) -> tuple[bytes, str]:
    """Run in a worker: the fit's body in ``representation``, and its media type."""
    return encode(representation, run(job))


@dataclass(frozen=True)
class LoadCasesFit:
    """A load-case fit and the cases it was fitted to: its CSV and its figure."""

    cases: list[LoadCase]
    result: LoadCaseResult

    def labels(self) -> list[str]:
        """Each case's label, or ``case N`` (1-based) where it has none."""
        return [c.label or f"case {i}" for i, c in enumerate(self.cases, start=1)]

    def case_models(self) -> list[SuspensionParameters]:
        """Each case's fitted model at its load."""
        return [
            SuspensionParameters(
                **{k: v["value"] for k, v in case["parameters"].items()},
                mass=case["mass"],
                stiffness=case["stiffness"]["value"],
            )
            for case in self.result.cases
        ]

    def to_json(self) -> LoadCasesResponse:
        """The response body: :meth:`fitting.LoadCaseResult.to_dict` as the schema declares it."""
        return LoadCasesResponse.model_validate(self.result.to_dict())

    def to_csv(self) -> str:
        """The constants, statistics and warnings as ``#`` lines; then one block per case:
        ``case, frequency_hz, magnitude, phase_deg, model_magnitude, model_phase_deg,
        residual_log_magnitude, residual_phase_rad``."""
        d = self.result.to_dict()
        comments = [f"message = {d['message']}", f"converged = {d['converged']}"]
        comments += [f"constant {k} = {_estimate(v)}" for k, v in d["constants"].items()]
        for label, case in zip(self.labels(), d["cases"], strict=True):
            comments.append(
                f"case {label}: mass = {case['mass']!r} kg, gauge_pressure_pa = "
                f"{case['gauge_pressure_pa']!r}, stiffness = {_estimate(case['stiffness'])} N/m"
            )
        comments += [f"{k} = {v!r}" for k, v in d["statistics"].items()]
        comments += [f"warning: {w}" for w in d["warnings"]]
        blocks: dict[str, list[Any]] = {}
        for label, case, params, report in zip(
            self.labels(), self.cases, self.case_models(), d["cases"], strict=True
        ):
            for name, values in _case_columns(label, case, params, report).items():
                blocks.setdefault(name, []).extend(values)
        return csv_text(comments, blocks)

    def to_uff(self) -> bytes:
        """Each case's model at its fitted frequencies, one UFF 58 record (type 5) per case."""
        out = []
        for label, case, params in zip(self.labels(), self.cases, self.case_models(), strict=True):
            f = case.measurement.frequency_hz
            out.append(write_uff(f, transmissibility(params, f), description=f"H_z model, {label}"))
        return b"".join(out)

    def figure(self) -> Figure:
        """One Bode panel per case (data and fit) and the constants' table."""
        panels = [
            (label, case.measurement, params)
            for label, case, params in zip(
                self.labels(), self.cases, self.case_models(), strict=True
            )
        ]
        table = [(k, _estimate(v.to_dict(), exact=False)) for k, v in self.result.constants.items()]
        return load_case_figure(panels, table, title=self.result.message)


def _estimate(e: Mapping[str, Any], exact: bool = True) -> str:
    """``value (stderr s, 95% [low, high])``: the value exact (repr) or to 5 digits."""
    low, high = ("-" if v is None else f"{v:.6g}" for v in e["ci95"])
    stderr = "-" if e["stderr"] is None else f"{e['stderr']:.4g}"
    value = repr(e["value"]) if exact else f"{e['value']:.5g}"
    return f"{value} (stderr {stderr}, 95% [{low}, {high}])"


def _case_columns(
    label: str, case: LoadCase, params: SuspensionParameters, report: Mapping[str, Any]
) -> dict[str, list[Any]]:
    m, residuals = case.measurement, report["residuals"]
    h = transmissibility(params, m.frequency_hz)
    n = m.n_points
    columns: dict[str, list[Any]] = {
        "case": [label] * n,
        "frequency_hz": m.frequency_hz.tolist(),
        "magnitude": m.magnitude.tolist(),
        "phase_deg": [""] * n if m.phase_rad is None else np.degrees(m.phase_rad).tolist(),
        "model_magnitude": np.abs(h).tolist(),
        "model_phase_deg": np.degrees(np.unwrap(np.angle(h))).tolist(),
        "residual_log_magnitude": residuals["log_magnitude"],
        "residual_phase_rad": residuals["phase_rad"] or [""] * n,
    }
    return columns
