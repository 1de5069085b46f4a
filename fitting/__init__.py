"""Identification of the suspension parameters from measured transmissibility.

Knows :mod:`model`, not the web. Data in (:func:`read_measurement`,
:class:`Measurement`, :func:`estimate_transmissibility` from time records),
UFF 58 files in and out (:func:`read_uff`, :func:`write_uff`), estimates out
(:func:`identify`, :class:`FitResult`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING as _TYPE_CHECKING

from model._exports import lazy_exports as _lazy_exports

if _TYPE_CHECKING:  # at run time each name is loaded from its module when first used
    from fitting.csv_reader import ROLES, read_csv
    from fitting.identification import identify
    from fitting.load_cases import LoadCase, LoadCaseResult, identify_load_cases
    from fitting.measurement import DEFAULT_AVERAGES, MAX_POINTS, Measurement
    from fitting.options import DEFAULT_BOUNDS, FitOptions
    from fitting.reading import MAPPING_KEYS, MeasurementSource, read_measurement
    from fitting.result import FitResult, ParameterEstimate, Solution
    from fitting.spectral import estimate_transmissibility
    from fitting.uff_reader import UffSelection, read_uff
    from fitting.uff_writer import write_uff
    from model.errors import (
        AirspringError,
        IdentificationError,
        MeasurementError,
        NotIdentifiableError,
        OptionError,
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
    "LoadCase",
    "LoadCaseResult",
    "Measurement",
    "MeasurementError",
    "MeasurementSource",
    "NotIdentifiableError",
    "OptionError",
    "ParameterEstimate",
    "Solution",
    "UffSelection",
    "estimate_transmissibility",
    "identify",
    "identify_load_cases",
    "read_csv",
    "read_measurement",
    "read_uff",
    "write_uff",
]

if not _TYPE_CHECKING:
    __getattr__, __dir__ = _lazy_exports(
        globals(),
        (
            "model.errors",
            "fitting.csv_reader",
            "fitting.identification",
            "fitting.load_cases",
            "fitting.measurement",
            "fitting.options",
            "fitting.reading",
            "fitting.result",
            "fitting.spectral",
            "fitting.uff_reader",
            "fitting.uff_writer",
        ),
    )
