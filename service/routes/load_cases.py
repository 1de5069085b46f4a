"""``POST /v1/identify/load-cases`` (arrays) and ``/upload`` (files and a table of cases).

Both run the fit in the worker pool, which also reads the measurements and
encodes the answer: JSON, CSV (the constants as ``#`` lines, one block of rows
per case) or a plot (one Bode panel per case and the constants' table).
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Response

from service import load_case_fits
from service.deps import FitRepresentationDep, MetricsDep, PoolDep, SettingsDep
from service.errors import problem_responses
from service.formats import TRANSMISSIBILITY_REPRESENTATIONS, Representation, openapi_content
from service.load_case_schemas import LoadCasesRequest, LoadCasesResponse
from service.metrics import Metrics
from service.pool import WorkerPool
from service.routes._summary import SummaryRoute
from service.routes.load_case_form import LoadCaseFormDep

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
    form: LoadCaseFormDep,
    settings: SettingsDep,
    pool: PoolDep,
    metrics: MetricsDep,
    representation: FitRepresentationDep,
) -> Response:
    """Identify the six constants from uploaded files, one per load case (multipart)."""
    job = form.job(settings.max_points)
    return await _answer(pool, metrics, job, representation, settings.fit_time_budget_s)
