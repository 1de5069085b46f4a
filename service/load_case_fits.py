"""What ``POST /v1/identify/load-cases`` computes, in a worker process.

:func:`answer` reads each case's arrays (an error names the case's field:
``cases.1.measurement.magnitude``), fits the constants with
:func:`fitting.identify_load_cases` and encodes the JSON body.
"""

from __future__ import annotations

import json
from typing import Any

from fitting import LoadCase, identify_load_cases
from service.errors import BodyMeasurementError
from service.fits import read_body_measurement

__all__ = ["answer"]


def _cases(request: dict[str, Any], max_points: int) -> list[LoadCase]:
    cases, total = [], 0
    for i, case in enumerate(request["cases"]):
        field = f"cases.{i}.measurement"
        measurement = read_body_measurement(case["measurement"], field=field, max_points=max_points)
        total += measurement.n_points
        if total > max_points:
            raise BodyMeasurementError(
                f"the cases up to this one hold {total} points together; at most {max_points} "
                "are accepted (AIRSPRING_MAX_POINTS)",
                field=f"{field}.frequency_hz",
            )
        cases.append(LoadCase(measurement, case["mass"], case["gauge_pressure_pa"], case["label"]))
    return cases


def answer(request: dict[str, Any], max_points: int) -> bytes:
    """Run in a worker: the JSON body of a load-case fit of ``request`` (the validated body).

    ``max_points`` caps the points of all cases together (AIRSPRING_MAX_POINTS).
    """
    options = request["options"]
    result = identify_load_cases(
        _cases(request, max_points),
        ambient_pressure_pa=request["ambient_pressure_pa"],
        bounds={k: tuple(v) for k, v in request["bounds"].items()},
        weighting=options["weighting"],
        intervals=options["intervals"],
        max_starts=options["max_starts"],
        seed=options["seed"],
    )
    return json.dumps(result.to_dict(), allow_nan=False).encode()
