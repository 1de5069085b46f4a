"""Request and response bodies of ``POST /v1/identify/load-cases``."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from fitting.load_cases import CONSTANT_BOUNDS
from fitting.options import MAX_SEED, option_specs
from model.physical import STANDARD_ATMOSPHERE_PA
from service.constant_schemas import ConstantName, SharingMode
from service.option_schemas import SERVICE_NOTES
from service.schema_types import Positive, StrictModel
from service.schemas import EstimateOut, MeasurementIn

__all__ = [
    "MAX_LOAD_CASES",
    "ConstantName",
    "LoadCaseIn",
    "LoadCaseOptions",
    "LoadCaseRowIn",
    "LoadCaseRowsIn",
    "LoadCasesRequest",
    "LoadCasesResponse",
    "LoadCasesSetup",
    "LoadIn",
]

#: Most load cases one request may hold.
MAX_LOAD_CASES = 20


class LoadIn(StrictModel):
    """One load of the air spring: mass and gauge pressure, and a name."""

    mass: Positive = Field(description="Body mass m carried at this load [kg].")
    gauge_pressure_pa: Positive = Field(description="Gauge pressure p_g of the bag [Pa].")
    label: str = Field(default="", max_length=200, description="A name: tare, half, laden.")


class LoadCaseIn(LoadIn):
    """One measurement of the air spring at one load."""

    measurement: MeasurementIn


class LoadCaseRowIn(LoadIn):
    """One row of the ``cases`` field of an upload: the file's name and its load."""

    file: str = Field(min_length=1, description="The name of an uploaded file part.")


class LoadCaseRowsIn(StrictModel):
    """The ``cases`` field of an upload given as JSON."""

    cases: list[LoadCaseRowIn] = Field(min_length=1, max_length=MAX_LOAD_CASES)


_BUDGET = option_specs()["time_budget_s"][0]


class LoadCaseOptions(StrictModel):
    """How to fit the constants."""

    weighting: bool = Field(default=True, description="Weight by sigma or coherence.")
    intervals: Literal["profile", "wald"] = Field(
        default="profile", description="95 % intervals from the profile likelihood or Wald."
    )
    priors: dict[ConstantName, tuple[Positive, Positive]] = Field(
        default_factory=dict,
        description="A Gaussian prior [mean, standard deviation] on a constant, in its unit "
        "(on c1_0 for a pressure-scaled orifice damping; on each case's value for a constant "
        "fitted per case), e.g. a rubber spring's stiffness from its data sheet.",
        examples=[{"rubber_stiffness_n_per_m": [4.8e6, 0.5e6]}],
    )
    max_starts: int = Field(default=512, ge=1, le=100_000, description="Sobol starts.")
    seed: int = Field(default=0, ge=0, le=MAX_SEED, description="Seed of the starts.")
    time_budget_s: float | None = Field(
        default=None,
        gt=_BUDGET.exclusive_minimum,
        le=_BUDGET.maximum,
        description=f"{_BUDGET.description} Past it the search converges no further start "
        f"and no further interval is profiled (left open). {SERVICE_NOTES['time_budget_s']}",
    )


def _example_case(mass: float, gauge_pa: float, label: str) -> dict[str, Any]:
    """A noise-free case of the nominal air spring (k = 1.2e6 N/m, m = 9600 kg at 4 bar)."""
    import numpy as np

    from service.load_case_example import case_arrays, nominal_constants

    f = np.round(np.geomspace(0.2, 5.0, 16), 4)
    measurement = case_arrays(nominal_constants(), mass, gauge_pa, f)
    return {"measurement": measurement, "mass": mass, "gauge_pressure_pa": gauge_pa,
            "label": label}  # fmt: skip


class LoadCasesSetup(StrictModel):
    """How to fit load cases: the ambient pressure, constants fixed, bounds, sharing, options."""

    ambient_pressure_pa: Positive = Field(
        default=STANDARD_ATMOSPHERE_PA, description="p_atm [Pa]: p = p_g + p_atm in the gas law."
    )
    bounds: dict[ConstantName, tuple[Positive, Positive]] = Field(
        default_factory=dict,
        description="Bounds [low, high] replacing the defaults for some constants: "
        + ", ".join(f"{k} {list(v)}" for k, v in CONSTANT_BOUNDS.items())
        + ".",
    )
    fixed: dict[ConstantName, Positive] = Field(
        default_factory=dict, description="Constants held at a value (their units)."
    )
    sharing: dict[ConstantName, SharingMode] = Field(
        default_factory=dict,
        description="How each constant varies over the cases: shared (default), per_case (a "
        "value in each case), or for orifice_damping_n_s_per_m proportional_to_pressure "
        "(c1 = c1_0 p / p_atm, c1_0 reported).",
    )
    options: LoadCaseOptions = Field(default_factory=LoadCaseOptions)


class LoadCasesRequest(LoadCasesSetup):
    """Load cases of one air spring at two gauge pressures or more, fitted together."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "cases": [
                        _example_case(9600.0, 4e5, "laden"),
                        _example_case(6000.0, 2.5e5, "tare"),
                    ],
                    "options": {"max_starts": 128},
                }
            ]
        },
    )

    cases: list[LoadCaseIn] = Field(min_length=1, max_length=MAX_LOAD_CASES)


class LoadCasesResponse(BaseModel):
    """The constants, each case at its load, and how well they fit (docs/load-cases.md)."""

    constants: dict[ConstantName, EstimateOut]
    effective_area_m2: dict[str, float] = Field(description="m g / p_g: mean, min and max.")
    cases: list[dict[str, Any]] = Field(
        description="label, mass, gauge_pressure_pa, stiffness (an estimate), parameters "
        "(the five, estimates), dimensional, statistics and residuals of each case."
    )
    alternatives: list[dict[str, Any]]
    statistics: dict[str, Any]
    correlation: dict[str, Any]
    warnings: list[str]
    converged: bool
    message: str
    nfev: int
    elapsed_s: float
    provenance: dict[str, Any]
