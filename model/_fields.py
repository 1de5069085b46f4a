"""Internal: read parameter fields as float arrays, whatever the container."""

from __future__ import annotations

from typing import Protocol

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]


class ParameterLike(Protocol):
    """Anything with the seven suspension fields (scalars or arrays)."""

    @property
    def alpha(self) -> float | FloatArray: ...
    @property
    def beta1(self) -> float | FloatArray: ...
    @property
    def beta2(self) -> float | FloatArray: ...
    @property
    def xi1(self) -> float | FloatArray: ...
    @property
    def xi2(self) -> float | FloatArray: ...
    @property
    def mass(self) -> float | FloatArray: ...
    @property
    def stiffness(self) -> float | FloatArray: ...


def arrays(
    p: ParameterLike,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The seven fields as float arrays, in declaration order."""
    return (
        np.asarray(p.alpha, dtype=np.float64),
        np.asarray(p.beta1, dtype=np.float64),
        np.asarray(p.beta2, dtype=np.float64),
        np.asarray(p.xi1, dtype=np.float64),
        np.asarray(p.xi2, dtype=np.float64),
        np.asarray(p.mass, dtype=np.float64),
        np.asarray(p.stiffness, dtype=np.float64),
    )


def frequency_ratio(p: ParameterLike, frequency_hz: npt.ArrayLike) -> FloatArray:
    """``lambda = omega / omega0`` with ``omega = 2 pi f`` and ``omega0 = sqrt(k/m)`` [-]."""
    f = np.asarray(frequency_hz, dtype=np.float64)
    omega0 = np.sqrt(np.asarray(p.stiffness, dtype=np.float64) / np.asarray(p.mass, np.float64))
    return np.asarray(2.0 * np.pi * f / omega0, dtype=np.float64)
