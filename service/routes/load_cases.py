"""``POST /v1/identify/load-cases`` (arrays) and ``/upload`` (files and a table of cases).

Both run the fit in the worker pool, which also reads the measurements and
encodes the answer: JSON, CSV (the constants as ``#`` lines, one block of rows
per case) or a plot (one Bode panel per case and the constants' table).
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, File, Form, Response, UploadFile

from service import load_case_fits
from service.deps import FitRepresentationDep, MetricsDep, PoolDep, SettingsDep, SpectralFormDep
from service.errors import field_error, problem_responses
from service.formats import TRANSMISSIBILITY_REPRESENTATIONS, Representation, openapi_content
from service.load_case_schemas import LoadCasesRequest, LoadCasesResponse
from service.load_case_upload import job_from_form
from service.metrics import Metrics
from service.pool import WorkerPool
from service.routes._summary import SummaryRoute

__all__ = ["router"]

router = APIRouter(prefix="/identify/load-cases", tags=["identify"], route_class=SummaryRoute)

_CSV_EXAMPLE = (
    "# message = identified the 6 constants from 3 load cases (1200 residuals)\n"
    "# constant bag_stiffness_per_pa_m = 2.3912 (stderr 0.01787, 95% [2.3564, 2.42646])\n"
    "case,frequency_hz,magnitude,phase_deg,model_magnitude,model_phase_deg,"
    "residual_log_magnitude,residual_phase_rad\n"
    "tare,0.1,1.007863,-0.3898437,1.00659793,-0.0096720,0.00125599,-0.00663525\n"
)

_RESPONSES: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "The constants with their intervals, each case at its load, statistics "
        "and warnings; or, with Accept: text/csv, the constants as # lines over one block of "
        "rows per case (data, model, residuals); or the plot of every case.",
        "content": openapi_content(TRANSMISSIBILITY_REPRESENTATIONS, csv_example=_CSV_EXAMPLE),
    },
    **problem_responses(400, 406, 413, 422, 503),
}


async def _answer(
    pool: WorkerPool,
    metrics: Metrics,
    job: load_case_fits.LoadCaseJob,
    representation: Representation,
    cap_s: float,
) -> Response:
    job, budget_s = load_case_fits.with_budget(job, cap_s)
    run = pool.run(load_case_fits.answer, job, representation, budget_s=budget_s)
    content, media_type = await metrics.timed_fit(run)
    return Response(content, media_type=media_type)


def _text(content: bytes) -> str:
    """The text of a ``cases`` file part (UTF-8, a byte-order mark dropped)."""
    try:
        return content.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise field_error(("cases",), "is not UTF-8 text: save the table as UTF-8") from None


@router.post("", response_model=LoadCasesResponse, responses=_RESPONSES)
async def identify_load_cases(
    body: LoadCasesRequest,
    settings: SettingsDep,
    pool: PoolDep,
    metrics: MetricsDep,
    representation: FitRepresentationDep,
) -> Response:
    """Identify the six constants of an air spring from load cases at different pressures."""
    job = load_case_fits.job_from_body(body.model_dump(mode="json"), settings.max_points)
    return await _answer(pool, metrics, job, representation, settings.fit_time_budget_s)


@router.post("/upload", response_model=LoadCasesResponse, responses=_RESPONSES)
async def identify_load_cases_upload(
    file: Annotated[
        list[UploadFile],
        File(
            description="The measurement files, one part per load case: CSV of H, time "
            "records (read with the time-record fields) or UFF 58, told by their content."
        ),
    ],
    cases: Annotated[
        UploadFile | str,
        Form(
            description="The load of each file: CSV rows under the header file, mass, "
            "gauge_pressure_pa, label (a manifest of airspring fit-cases), or a JSON array "
            "of such objects; matched to the parts by file name. A text field or a file part "
            "(curl -F cases=@manifest.csv)."
        ),
    ],
    settings: SettingsDep,
    pool: PoolDep,
    metrics: MetricsDep,
    representation: FitRepresentationDep,
    spectral: SpectralFormDep,
    ambient_pressure_pa: Annotated[
        float | None, Form(gt=0, allow_inf_nan=False, description="p_atm [Pa] (101325).")
    ] = None,
    fixed: Annotated[
        list[str] | None,
        Form(description="NAME=VALUE, repeated for each constant held at a value."),
    ] = None,
    sharing: Annotated[
        list[str] | None,
        Form(
            description="NAME=MODE, repeated: shared, per_case, or proportional_to_pressure "
            "(orifice_damping_n_s_per_m)."
        ),
    ] = None,
    bounds: Annotated[
        list[str] | None,
        Form(
            description="NAME=LOW:HIGH, repeated for each constant: bounds replacing the defaults."
        ),
    ] = None,
    options: Annotated[
        str | None,
        Form(
            description="How to fit, as a JSON object (the options of POST "
            "/v1/identify/load-cases)."
        ),
    ] = None,
) -> Response:
    """Identify the six constants from uploaded files, one per load case (multipart)."""
    parts = [(part.filename, await part.read()) for part in file]
    table = cases if isinstance(cases, str) else _text(await cases.read())
    assignments = {"fixed": fixed or [], "bounds": bounds or [], "sharing": sharing or []}
    job = job_from_form(
        parts, table, ambient_pressure_pa=ambient_pressure_pa, assignments=assignments,
        options=options, max_points=settings.max_points, spectral=spectral,
    )  # fmt: skip
    return await _answer(pool, metrics, job, representation, settings.fit_time_budget_s)
