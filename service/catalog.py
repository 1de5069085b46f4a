"""What ``GET /v1/model`` tells: the parameters, their units and bounds, and the equations.

The equations are those of ``docs/model.md`` as :mod:`model` evaluates them.
The default bounds are the search bounds of the identification.
"""

from __future__ import annotations

from fitting import DEFAULT_BOUNDS
from model import SuspensionParameters
from service.schemas import Equation, ModelInfo, ParameterInfo

__all__ = ["model_info"]


_DESCRIPTIONS: tuple[tuple[str, str, str, str], ...] = (
    (
        "alpha",
        "α",
        "bag over reservoir volume V/V_aux, eq. (3); reservoir stiffness alpha k, eq. (4)",
        "-",
    ),
    ("beta1", "β1", "effective-area stiffness over air-spring stiffness, k1/k", "-"),
    ("beta2", "β2", "rubber (safety) spring stiffness over air-spring stiffness, k2/k", "-"),
    ("xi1", "ξ1", "orifice damping ratio, c1/(2 sqrt(k m))", "-"),
    ("xi2", "ξ2", "rubber spring damping ratio, c2/(2 sqrt(k m))", "-"),
    ("mass", "m", "quarter-car body mass", "kg"),
    ("stiffness", "k", "air-spring stiffness from the bag volume, A_ef^2 p n / V, eq. (2)", "N/m"),
)

_EQUATIONS: tuple[tuple[str, str, str], ...] = (
    (
        "frequency ratio",
        "definitions",
        "omega0 = sqrt(k/m), lambda = omega/omega0 with omega = 2 pi f, s = j lambda",
    ),
    (
        "dynamic stiffness in units of k",
        "eq. (6)/(8), rewritten exactly as series elements",
        "1/K = 1/c + 1/(c a0 + 2 c^2 xi1 s) + 1/(beta2 + 2 xi2 s), "
        "c = 1 + beta1, a0 = c (1 + alpha) - 1",
    ),
    ("transmissibility", "eq. (6)", "H_z = z/z0 = K/(K + s^2) = 1/(1 - lambda^2/K)"),
    ("dynamic stiffness", "docs/model.md", "F/(z0 - z) = k K(j lambda) [N/m]"),
    (
        "equivalent stiffness",
        "eq. (11)",
        "k_e = k beta2 (beta1 + alpha/(1+alpha)) / (beta1 + beta2 + alpha/(1+alpha))",
    ),
    ("natural frequency", "derived", "f_n = sqrt(k_e/m) / (2 pi)"),
    (
        "physical mapping",
        "eq. (1)-(4)",
        "k = A_ef^2 (p_g + p_atm) n / V, alpha = V/V_aux, k1 = beta1 k = p_g dA_ef/dz, "
        "k2 = beta2 k",
    ),
)

_CONVENTIONS = (
    "time dependence exp(j omega t): a phase lag is negative",
    "H_z is the car body displacement over the bogie displacement",
    "the effective-area term uses the gauge pressure, the gas-law term the absolute pressure",
)


def model_info() -> ModelInfo:
    """The description served by ``GET /v1/model``."""
    nominal = SuspensionParameters().as_dict()
    return ModelInfo(
        parameters=[
            ParameterInfo(
                name=name,
                symbol=symbol,
                meaning=meaning,
                unit=unit,
                default=nominal[name],
                bounds=DEFAULT_BOUNDS.get(name),
            )
            for name, symbol, meaning, unit in _DESCRIPTIONS
        ],
        equations=[Equation(name=n, reference=r, text=t) for n, r, t in _EQUATIONS],
        conventions=list(_CONVENTIONS),
    )
