"""The multipart form of a load-case upload, one dependency for every route that takes it.

``POST /v1/identify/load-cases/upload`` fits it at once; ``POST
/v1/fits/load-cases/upload`` keeps each file as a measurement and queues the fit.
Both read the same fields (:func:`load_case_form`): repeated ``file`` parts, the
``cases`` table, the time-record fields, ``ambient_pressure_pa``, repeated
``fixed``, ``sharing`` and ``bounds``, and ``options``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, File, Form, UploadFile

from fitting.spectral import SpectralOptions
from service.deps import SpectralFormDep
from service.errors import field_error
from service.load_case_fits import LoadCaseJob
from service.load_case_upload import base_name, job_from_form
from service.routes.measurements import file_media_type

__all__ = ["LoadCaseForm", "LoadCaseFormDep", "load_case_form"]


@dataclass(frozen=True)
class LoadCaseForm:
    """The fields of a load-case upload as received.

    Attributes
    ----------
    parts : list of (str or None, bytes)
        Each ``file`` part's name and bytes.
    media_types : dict of str to str
        Each named part's media type, by its name without folders
        (:func:`service.load_case_upload.base_name`).
    table : str
        The ``cases`` rows (CSV or a JSON array).
    assignments : dict of str to list of str
        The repeated ``fixed``, ``bounds`` and ``sharing`` fields.
    ambient_pressure_pa : float or None
        p_atm [Pa], None for the default.
    options : str or None
        The ``options`` JSON object.
    spectral : SpectralOptions
        How files of time records are read.
    """

    parts: list[tuple[str | None, bytes]]
    media_types: dict[str, str]
    table: str
    assignments: dict[str, list[str]]
    ambient_pressure_pa: float | None
    options: str | None
    spectral: SpectralOptions

    def job(self, max_points: int) -> LoadCaseJob:
        """The fit the form asks for, checked (:func:`service.load_case_upload.job_from_form`)."""
        return job_from_form(
            self.parts, self.table, ambient_pressure_pa=self.ambient_pressure_pa,
            assignments=self.assignments, options=self.options, max_points=max_points,
            spectral=self.spectral,
        )  # fmt: skip


def _text(content: bytes) -> str:
    """The text of a ``cases`` file part (UTF-8, a byte-order mark dropped)."""
    try:
        return content.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise field_error(("cases",), "is not UTF-8 text: save the table as UTF-8") from None


async def load_case_form(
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
) -> LoadCaseForm:
    """The load-case form of a request, its parts read."""
    parts = [(part.filename, await part.read()) for part in file]
    types = {base_name(p.filename): file_media_type(p.content_type) for p in file if p.filename}
    table = cases if isinstance(cases, str) else _text(await cases.read())
    assignments = {"fixed": fixed or [], "bounds": bounds or [], "sharing": sharing or []}
    return LoadCaseForm(parts, types, table, assignments, ambient_pressure_pa, options, spectral)


LoadCaseFormDep = Annotated[LoadCaseForm, Depends(load_case_form)]
