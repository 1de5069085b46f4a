"""The quarter-car air-spring suspension model: verified numerics, no I/O.

The model of Fig. 2: air-bag stiffness ``k`` in series with (reservoir
stiffness ``alpha k`` parallel to orifice damping ``c1``), that branch parallel
to the effective-area stiffness ``k1 = beta1 k``, all in series with the rubber
spring ``k2 = beta2 k`` parallel to ``c2``; the car body mass ``m`` on top.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError as _PackageNotFoundError
from importlib.metadata import version as _version
from typing import TYPE_CHECKING as _TYPE_CHECKING

from model._exports import lazy_exports as _lazy_exports

if _TYPE_CHECKING:  # at run time each name is loaded from its module when first used
    from model.errors import (
        AirspringError,
        IdentificationError,
        MeasurementError,
        NotIdentifiableError,
        OptionError,
        ParameterError,
        RequestFieldError,
    )
    from model.figures import (
        DerivedFigures,
        derived_figures,
        isolation_frequency,
        natural_frequency,
        peak_transmissibility,
        resonance_frequency,
    )
    from model.load_constants import (
        CONSTANT_NAMES,
        AirSpringConstants,
        constants_from_parameters,
        parameters_at_load,
    )
    from model.parameters import (
        DIMENSIONLESS_NAMES,
        DimensionalParameters,
        ParameterArrays,
        SuspensionParameters,
    )
    from model.physical import (
        STANDARD_ATMOSPHERE_PA,
        AirSpringData,
        AirSpringModel,
        air_spring_data_from_model,
        model_from_air_spring,
    )
    from model.sensitivity import SENSITIVITY_NAMES, log_transmissibility_gradient
    from model.stiffness import dynamic_stiffness, equivalent_stiffness, equivalent_stiffness_ratio
    from model.sweeps import (
        PAPER_FIGURES,
        StiffnessSweep,
        TransmissibilitySweep,
        stiffness_sweep,
        transmissibility_sweep,
    )
    from model.time_response import (
        StateSpace,
        TimeResponse,
        simulate,
        sine_response,
        state_space,
        step_response,
    )
    from model.transfer import (
        normalized_compliance,
        normalized_stiffness,
        normalized_transmissibility,
        transmissibility,
        transmissibility_eq8,
        transmissibility_modulus,
        unwrapped_phase,
    )
    from model.twins import TWIN_INVARIANT, element_separation, twin, twin_values

try:
    __version__ = _version("airspring-id")
except _PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = [
    "CONSTANT_NAMES",
    "DIMENSIONLESS_NAMES",
    "PAPER_FIGURES",
    "SENSITIVITY_NAMES",
    "STANDARD_ATMOSPHERE_PA",
    "TWIN_INVARIANT",
    "AirSpringConstants",
    "AirSpringData",
    "AirSpringModel",
    "AirspringError",
    "DerivedFigures",
    "DimensionalParameters",
    "IdentificationError",
    "MeasurementError",
    "NotIdentifiableError",
    "OptionError",
    "ParameterArrays",
    "ParameterError",
    "RequestFieldError",
    "StateSpace",
    "StiffnessSweep",
    "SuspensionParameters",
    "TimeResponse",
    "TransmissibilitySweep",
    "__version__",
    "air_spring_data_from_model",
    "constants_from_parameters",
    "derived_figures",
    "dynamic_stiffness",
    "element_separation",
    "equivalent_stiffness",
    "equivalent_stiffness_ratio",
    "isolation_frequency",
    "log_transmissibility_gradient",
    "model_from_air_spring",
    "natural_frequency",
    "normalized_compliance",
    "normalized_stiffness",
    "normalized_transmissibility",
    "parameters_at_load",
    "peak_transmissibility",
    "resonance_frequency",
    "simulate",
    "sine_response",
    "state_space",
    "step_response",
    "stiffness_sweep",
    "transmissibility",
    "transmissibility_eq8",
    "transmissibility_modulus",
    "transmissibility_sweep",
    "twin",
    "twin_values",
    "unwrapped_phase",
]

if not _TYPE_CHECKING:
    __getattr__, __dir__ = _lazy_exports(
        globals(),
        (
            "model.errors",
            "model.figures",
            "model.load_constants",
            "model.parameters",
            "model.physical",
            "model.sensitivity",
            "model.time_response",
            "model.stiffness",
            "model.sweeps",
            "model.transfer",
            "model.twins",
        ),
    )
