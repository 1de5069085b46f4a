"""A synthetic load campaign of the nominal air spring: three cases, a manifest, the truth."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from model import SuspensionParameters, transmissibility
from model.load_constants import AirSpringConstants, constants_from_parameters, parameters_at_load

__all__ = ["CAMPAIGN", "case_arrays", "nominal_constants", "write_campaign"]

#: label -> (mass [kg], gauge pressure [Pa]): one effective area (m g / p_g = 0.235 m^2).
CAMPAIGN = {"tare": (6000.0, 2.5e5), "half": (7800.0, 3.25e5), "laden": (9600.0, 4.0e5)}


def nominal_constants() -> AirSpringConstants:
    """The paper's nominal suspension as an air spring: k = 1.2e6 N/m, m = 9600 kg at 4 bar."""
    nominal = SuspensionParameters(mass=9600.0, stiffness=1.2e6)
    return constants_from_parameters(nominal, gauge_pressure_pa=4e5)


def case_arrays(
    constants: AirSpringConstants, mass: float, gauge_pa: float, f: npt.NDArray[np.float64]
) -> dict[str, Any]:
    """The noise-free measurement of one load as the arrays of a JSON body."""
    h = transmissibility(parameters_at_load(constants, mass=mass, gauge_pressure_pa=gauge_pa), f)
    return {
        "frequency_hz": f.tolist(),
        "magnitude": np.round(np.abs(h), 6).tolist(),
        "phase_deg": np.round(np.degrees(np.angle(h)), 4).tolist(),
    }


def write_campaign(folder: Path, *, noise: float = 0.01, seed: int = 0) -> Path:
    """Write ``tare.csv``, ``half.csv``, ``laden.csv``, ``manifest.csv`` and ``truth.json``.

    The air spring is the paper's nominal suspension at 4 bar (k = 1.2e6 N/m,
    m = 9600 kg); 200 log-spaced points 0.1-10 Hz; ``noise`` on ln|H| and
    ``noise`` rad (0.57 deg per 0.01) on the phase. Returns the manifest's path.
    """
    from service.formats import csv_text

    folder.mkdir(parents=True, exist_ok=True)
    truth = nominal_constants()
    rng = np.random.default_rng(seed)
    f = np.geomspace(0.1, 10.0, 200)
    rows = ["file,mass,gauge_pressure_pa,label"]
    for label, (mass, pressure) in CAMPAIGN.items():
        h = transmissibility(parameters_at_load(truth, mass=mass, gauge_pressure_pa=pressure), f)
        magnitude = np.abs(h) * np.exp(rng.normal(0.0, noise, f.size))
        phase = np.degrees(np.unwrap(np.angle(h)) + rng.normal(0.0, noise, f.size))
        comments = [f"synthetic load case {label}: m = {mass:g} kg, p_g = {pressure:g} Pa"]
        columns = {
            "Frequency (Hz)": [f"{v:.7g}" for v in f],
            "Magnitude [-]": [f"{v:.7g}" for v in magnitude],
            "Phase (deg)": [f"{v:.7g}" for v in phase],
        }
        (folder / f"{label}.csv").write_text(csv_text(comments, columns))
        rows.append(f"{label}.csv,{mass:g},{pressure:g},{label}")
    (folder / "manifest.csv").write_text("\n".join(rows) + "\n")
    (folder / "truth.json").write_text(json.dumps(truth.as_dict(), indent=2) + "\n")
    return folder / "manifest.csv"
