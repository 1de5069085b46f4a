"""The value types and base model that every request and response schema builds on."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Finite", "Frequency", "Positive", "StrictModel"]

#: A finite number (no NaN, no infinity).
Finite = Annotated[float, Field(allow_inf_nan=False)]
#: A frequency [Hz], finite and not negative.
Frequency = Annotated[float, Field(ge=0, allow_inf_nan=False)]
#: A finite positive number.
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class StrictModel(BaseModel):
    """A request body or part of one: an unknown field is refused, not ignored."""

    model_config = ConfigDict(extra="forbid")
