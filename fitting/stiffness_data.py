"""A measured dynamic stiffness as the transmissibility the same suspension gives a known mass.

A component rig measures the suspension alone, ``K = F / (z0 - z)`` [N/m]
(:func:`model.dynamic_stiffness`); with the body mass ``m`` on it the
transmissibility is

.. math::

    H = \\frac{K}{K - m \\omega^2},

exactly (checked against :func:`model.transmissibility` to 5e-16). The map is
one to one for a known ``m``, so a dynamic stiffness carries the information of
a transmissibility with the mass known: ``k`` stays tied to the five and the
twin stays (docs/fitting.md, "Dynamic stiffness"). :func:`as_transmissibility`
converts a measurement so that the identification fits it unchanged, with its
noise carried over to first order: ``d ln H = (1 - H) d ln K``, so the
standard deviations of ``ln|K|`` and of the loss angle become those of
``ln|H|`` and of the phase times ``|1 - H|``. Without given weights, ``ln K``
has one unknown noise level at every point: the converted measurement keeps
``|1 - H|`` as relative weights and the fit estimates the level.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fitting.measurement import Measurement
from fitting.points import unwrapped
from model.errors import MeasurementError

__all__ = ["as_transmissibility"]


def as_transmissibility(measurement: Measurement, mass: float) -> Measurement:
    """The transmissibility ``H = K / (K - m omega^2)`` of a measured dynamic stiffness.

    Parameters
    ----------
    measurement : Measurement
        A dynamic stiffness (``quantity == "dynamic_stiffness"``), with its loss angle.
    mass : float
        Body mass m [kg] the suspension carries.

    Returns
    -------
    Measurement
        The transmissibility, its weights carried over (see the module docstring).
    """
    if measurement.quantity != "dynamic_stiffness":
        return measurement
    if measurement.phase_rad is None:
        raise MeasurementError("a dynamic stiffness needs its loss angle", column="loss_angle_deg")
    omega2 = (2.0 * np.pi * measurement.frequency_hz) ** 2
    k = measurement.complex_values
    h = k / (k - mass * omega2)
    gain = np.maximum(np.abs(1.0 - h), 1e-12)  # 0 only at 0 Hz
    sigma = measurement.sigma_log_magnitude
    sigma_phase = measurement.sigma_phase
    note = (
        f"dynamic stiffness converted to the transmissibility H = K / (K - m omega^2) with "
        f"m = {mass:g} kg; its weights scaled by |1 - H|"
    )
    return replace(
        measurement,
        magnitude=np.abs(h),
        phase_rad=unwrapped(np.unwrap(np.angle(h))),
        phase_as_read=None,
        sigma_log_magnitude=None if sigma is None else sigma * gain,
        sigma_phase=None if sigma_phase is None else sigma_phase * gain,
        coherence=None,
        averages=None,
        relative_sigma=gain if sigma is None else None,
        quantity="transmissibility",
        notes=(*measurement.notes, note),
    )
