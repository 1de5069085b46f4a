"""``POST /v1/identify`` (arrays) and ``/v1/identify/upload`` (a CSV file): the five parameters.

Both run the identification in the worker pool (:mod:`service.pool`), which
also reads the measurement and encodes the answer, so the event loop only
parses the request and copies bytes; a full pool answers 503.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, File, Form, Response, UploadFile

from service import fits
from service.deps import (
    FileReadingDep,
    FitRepresentationDep,
    FitSetupFormDep,
    MetricsDep,
    PoolDep,
    SettingsDep,
)
from service.errors import problem_responses
from service.formats import TRANSMISSIBILITY_REPRESENTATIONS, Representation, openapi_content
from service.metrics import Metrics
from service.pool import WorkerPool
from service.routes._summary import SummaryRoute
from service.schemas import IdentifyRequest, IdentifyResponse

__all__ = ["router"]

router = APIRouter(prefix="/identify", tags=["identify"], route_class=SummaryRoute)

_CSV_EXAMPLE = (
    "# message = identified 5 parameters from 200 points; 1 alternative(s) fit equally well\n"
    "# solution 1 reported: alpha = 0.5893 (stderr 0.05659, 95% [0.4526, 0.7015])\n"
    "frequency_hz,magnitude,phase_deg,model_magnitude_1,model_phase_deg_1,"
    "residual_log_magnitude,residual_phase_rad\n"
    "0.1,1.008758,-0.3392396,1.00749468,-0.0074980,0.00125314,-0.00578998\n"
)

_RESPONSES: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "The parameters with their intervals, every solution the data cannot "
        "tell apart, statistics and warnings; or, with Accept: text/csv, the solutions as "
        "# lines over the data, models and residuals; or the fit-versus-data plot.",
        "content": openapi_content(TRANSMISSIBILITY_REPRESENTATIONS, csv_example=_CSV_EXAMPLE),
    },
    **problem_responses(400, 406, 413, 422, 503),
}


async def _answer(
    pool: WorkerPool, metrics: Metrics, job: fits.FitJob, representation: Representation
) -> Response:
    budget = job.options.time_budget_s
    run = pool.run(fits.answer, job, representation, budget_s=budget)
    body, media_type = await metrics.timed_fit(run)
    return Response(body, media_type=media_type)


@router.post("", response_model=IdentifyResponse, responses=_RESPONSES)
async def identify(
    body: IdentifyRequest,
    settings: SettingsDep,
    pool: PoolDep,
    metrics: MetricsDep,
    representation: FitRepresentationDep,
) -> Response:
    """Identify alpha, beta1, beta2, xi1, xi2 from a measured transmissibility given as arrays."""
    job = fits.FitJob(
        source=body.measurement.model_dump(exclude_none=True),
        mass=body.mass,
        stiffness=body.stiffness,
        options=fits.fit_options(body, time_budget_cap_s=settings.fit_time_budget_s),
        max_points=settings.max_points,
    )
    return await _answer(pool, metrics, job, representation)


@router.post("/upload", response_model=IdentifyResponse, responses=_RESPONSES)
async def identify_upload(
    file: Annotated[
        UploadFile,
        File(
            description="The measurement as CSV (format: README, 'CSV format'): a "
            "transmissibility, or time records of the bogie and the body (time, bogie, body), "
            "told from the header; or a UFF dataset 58 file (58b too): a transmissibility or "
            "FRF record with its coherence, or a bogie and body pair of time responses."
        ),
    ],
    mass: Annotated[
        float, Form(gt=0, allow_inf_nan=False, description="Body mass m [kg]; required.")
    ],
    stiffness: Annotated[
        float,
        Form(gt=0, allow_inf_nan=False, description="Air-spring stiffness k [N/m]; required."),
    ],
    settings: SettingsDep,
    pool: PoolDep,
    metrics: MetricsDep,
    representation: FitRepresentationDep,
    reading: FileReadingDep,
    setup: FitSetupFormDep,
) -> Response:
    """Identify the parameters from an uploaded file: CSV of H or of time records, or UFF 58."""
    job = fits.FitJob(
        source=await file.read(),
        mass=mass,
        stiffness=stiffness,
        options=fits.fit_options(setup, time_budget_cap_s=settings.fit_time_budget_s),
        columns=reading.columns,
        averages=reading.averages,
        max_points=settings.max_points,
        spectral=reading.spectral,
        uff=reading.uff,
        quantity=reading.quantity,
    )
    return await _answer(pool, metrics, job, representation)
