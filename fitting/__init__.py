"""Identification of the suspension parameters from measured transmissibility.

Knows :mod:`model`, not the web. Data in (:func:`read_measurement`,
:class:`Measurement`), estimates out (:func:`identify`, :class:`FitResult`).
"""

from __future__ import annotations

from fitting.csv_reader import ROLES, read_csv
from fitting.identify import identify
from fitting.measurement import DEFAULT_AVERAGES, MAX_POINTS, Measurement
from fitting.options import DEFAULT_BOUNDS, FitOptions
from fitting.reading import MAPPING_KEYS, MeasurementSource, read_measurement
from fitting.result import FitResult, ParameterEstimate, Solution
from model.errors import (
    AirspringError,
    IdentificationError,
    MeasurementError,
    NotIdentifiableError,
)

__all__ = [
    "DEFAULT_AVERAGES",
    "DEFAULT_BOUNDS",
    "MAPPING_KEYS",
    "MAX_POINTS",
    "ROLES",
    "AirspringError",
    "FitOptions",
    "FitResult",
    "IdentificationError",
    "Measurement",
    "MeasurementError",
    "MeasurementSource",
    "NotIdentifiableError",
    "ParameterEstimate",
    "Solution",
    "identify",
    "read_csv",
    "read_measurement",
]
