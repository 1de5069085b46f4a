"""The JSON form of a diagnosis of a misfit (``fitting.diagnosis``), for the API's schema."""

from __future__ import annotations

from pydantic import BaseModel, Field

from fitting.diagnosis import MISTAKES

__all__ = ["DiagnosisOut", "FitSummaryOut", "MistakeTriedOut"]

_CAUSES = ", ".join(f"`{m.cause}`" for m in MISTAKES)


class FitSummaryOut(BaseModel):
    """How well a fit describes its data."""

    rmse_db: float | None = Field(description="RMS of the log-magnitude residuals [dB].")
    chi2: float | None = Field(description="Chi-square of the fit.")
    chi2_reduced: float | None = Field(description="Chi-square over the degrees of freedom.")


class MistakeTriedOut(BaseModel):
    """One mistake undone and fitted."""

    cause: str = Field(description=f"One of {_CAUSES}.")
    chi2: float | None = Field(description="Chi-square of the fit with it undone.")
    adequate: bool = Field(description="Whether that fit left no misfit.")


class DiagnosisOut(BaseModel):
    """The common mistake that explains why the model does not describe the data as given.

    The rest of the result is the fit of the data as given: nothing was changed silently.
    """

    cause: str = Field(description=f"The likely mistake: one of {_CAUSES}.")
    likely_cause: str = Field(description="The mistake in plain words.")
    fix: str = Field(description="The header, option or step that fixes it at the source.")
    statistics: FitSummaryOut = Field(description="The fit with the mistake undone.")
    as_given: FitSummaryOut = Field(description="The fit of the data as given.")
    parameters: dict[str, float | None] = Field(
        description="The top solution of the fit with the mistake undone."
    )
    found: dict[str, float | None] = Field(
        description="What undoing it measured: `delay_s` [s] for a time delay."
    )
    tried: list[MistakeTriedOut] = Field(description="Every mistake tried, in order.")
