"""The air spring's six constants in request bodies (``model.load_constants``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from pydantic import Field

from model.load_constants import CONSTANT_NAMES, SHARING_MODES
from service.schema_types import Finite, Positive, StrictModel

__all__ = [
    "AtLoadSharing",
    "ConstantName",
    "ConstantsIn",
    "ConstantsUncertaintyIn",
    "CorrelationIn",
    "SharingMode",
]

if TYPE_CHECKING:
    ConstantName = str
    SharingMode = str
    AtLoadSharing = str
else:  # named once in model.load_constants
    ConstantName = Literal.__getitem__(CONSTANT_NAMES)
    SharingMode = Literal.__getitem__(tuple(SHARING_MODES))
    #: The modes that give a value at any load (per_case gives none)
    AtLoadSharing = Literal.__getitem__(tuple(m for m in SHARING_MODES if m != "per_case"))


class ConstantsIn(StrictModel):
    """The six constants of an air spring (a load-case fit's ``constants`` values)."""

    bag_stiffness_per_pa_m: Positive = Field(
        description="A_ef^2 n / V [m]: k = it * p (absolute pressure)."
    )
    reservoir_stiffness_per_pa_m: Positive = Field(
        description="A_ef^2 n / V_aux [m]: alpha = it / bag_stiffness_per_pa_m."
    )
    area_slope_m: Finite = Field(description="dA_ef/dz [m]: k1 = beta1 k = it * p_g (gauge).")
    orifice_damping_n_s_per_m: Positive = Field(description="c1 [N s/m].")
    rubber_stiffness_n_per_m: Positive = Field(description="k2 [N/m].")
    rubber_damping_n_s_per_m: Positive = Field(description="c2 [N s/m].")


class CorrelationIn(StrictModel):
    """A correlation matrix of the log-constants and the order of its rows."""

    names: list[ConstantName] = Field(
        min_length=1, max_length=6, description="The constants estimated (fixed ones are not)."
    )
    matrix: list[list[Finite]] = Field(min_length=1, max_length=6)


class ConstantsUncertaintyIn(StrictModel):
    """The constants' uncertainty as a load-case fit reports it: each ``stderr`` and
    the ``correlation`` block. With it, the answer carries the 95 % band."""

    stderr: dict[ConstantName, Positive] = Field(
        description="Standard error of each of the six constants (their units)."
    )
    correlation: CorrelationIn
