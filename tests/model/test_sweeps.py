"""Parameter sweeps."""

from __future__ import annotations

import numpy as np
import pytest

from model import (
    PAPER_FIGURES,
    ParameterError,
    SuspensionParameters,
    equivalent_stiffness_ratio,
    stiffness_sweep,
    transmissibility,
    transmissibility_sweep,
)


def test_stiffness_sweep_equals_pointwise_evaluation() -> None:
    values = [0.2, 0.6, 1.5]
    sweep = stiffness_sweep("alpha", values)
    expected = [equivalent_stiffness_ratio(SuspensionParameters(alpha=v)) for v in values]
    np.testing.assert_allclose(sweep.stiffness_ratio, expected, rtol=1e-14)


def test_transmissibility_sweep_equals_pointwise_evaluation() -> None:
    f = np.geomspace(0.1, 10, 30)
    base = SuspensionParameters(xi1=0.35)
    sweep = transmissibility_sweep("beta2", [2.0, 8.0], f, base)
    np.testing.assert_allclose(
        sweep.transmissibility[1], transmissibility(base.with_values(beta2=8.0), f)
    )


def test_unknown_parameter_and_bad_values_are_refused() -> None:
    with pytest.raises(ParameterError, match="'mass' cannot be swept"):
        stiffness_sweep("mass", [1.0])
    with pytest.raises(ParameterError, match="non-empty"):
        stiffness_sweep("alpha", [])
    with pytest.raises(ParameterError, match="alpha: must be positive"):
        stiffness_sweep("alpha", [-1.0, 1.0])


def test_paper_figures_cover_figs_3_to_8() -> None:
    assert [fig for fig, *_ in PAPER_FIGURES] == [3, 4, 5, 6, 7, 8]
